#include "image/reference_error.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>

#include "base/errors.h"
#include "image/read_image.h"

namespace pbrtfilm {

static void CheckSize(const std::string& path, int w, int h, Point2i full) {
  if (w != full.x || h != full.y)
    throw CannotJudgeError(path + ": the reference is " + std::to_string(w) + " x " + std::to_string(h) + ", the film " +
                     std::to_string(full.x) + " x " + std::to_string(full.y));
}

// A PFM has no windows: one of the crop's size is the crop (pbrt-v3 writes a
// cropped render so); returns whether it is. An EXR's display window must
// start at (0, 0) and hold its data window.
static bool CheckWindows(const std::string& path, const FloatImageFile& f, Point2i full, const Bounds2i* crop) {
  const Point2i size = f.fullResolution();
  if (f.format() == FloatImageFormat::Pfm) {
    if (!f.HasRgb()) throw CannotJudgeError(path + ": not a colour PFM (expected \"PF\", width, height, scale)");
    if (crop && (size.x != full.x || size.y != full.y) && size.x == crop->Width() && size.y == crop->Height())
      return true;
    CheckSize(path, size.x, size.y, full);
    return false;
  }
  if (f.displayOrigin().x != 0 || f.displayOrigin().y != 0)
    throw CannotJudgeError(path + ": the display window does not start at (0, 0)");
  CheckSize(path, size.x, size.y, full);
  const Bounds2i dw = f.dataWindow();
  if (dw.pMin.x < 0 || dw.pMin.y < 0 || dw.pMax.x > size.x || dw.pMax.y > size.y || dw.pMin.x >= dw.pMax.x ||
      dw.pMin.y >= dw.pMax.y)
    throw CannotJudgeError(path + ": the data window is empty or not inside the display window");
  if (!f.HasRgb()) throw CannotJudgeError(path + ": the reference has no R, G, B channels (half or float)");
  return false;
}

static std::string Extension(const std::string& path) {
  const size_t dot = path.find_last_of('.'), slash = path.find_last_of('/');
  std::string ext = dot == std::string::npos || (slash != std::string::npos && dot < slash) ? "" : path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void CheckReferenceName(const std::string& path) {
  const std::string ext = Extension(path);
  if (ext != "exr" && ext != "pfm")
    throw UsageError("--reference " + path + ": expected an EXR or PFM image (float values)");
}

Image ReadReferenceImage(const std::string& path, Point2i full, const Bounds2i* crop) {
  CheckReferenceName(path);
  const std::string ext = Extension(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw CannotJudgeError(path + ": the reference must be a regular file (it is read before the work)");
  FloatImageFile f(path, path, nullptr, "reference image");
  if (f.format() != (ext == "pfm" ? FloatImageFormat::Pfm : FloatImageFormat::Exr))
    throw CannotJudgeError(path + ": its bytes are not the ." + ext + " its name says");
  const bool asCrop = CheckWindows(path, f, full, crop);
  Image img = f.ReadRgb();
  if (asCrop) {
    img.fullResolution = full;
    img.dataWindow = *crop;
  }
  return img;
}

ErrorAccumulator::ErrorAccumulator(const Image& reference, const std::string& path, Point2i full, const Bounds2i& dw,
                                   const PixelRules& rules)
    : ref_(reference), path_(path), dw_(dw), acc_(rules, 1e-2) {
  CheckSize(path, reference.fullResolution.x, reference.fullResolution.y, full);
  const Bounds2i& r = reference.dataWindow;
  if (dw.pMin.x < r.pMin.x || dw.pMin.y < r.pMin.y || dw.pMax.x > r.pMax.x || dw.pMax.y > r.pMax.y)
    throw CannotJudgeError(path + ": the reference's pixels (x [" + std::to_string(r.pMin.x) + ", " +
                           std::to_string(r.pMax.x) + ") y [" + std::to_string(r.pMin.y) + ", " +
                           std::to_string(r.pMax.y) + ")) do not cover the film's (x [" + std::to_string(dw.pMin.x) +
                           ", " + std::to_string(dw.pMax.x) + ") y [" + std::to_string(dw.pMin.y) + ", " +
                           std::to_string(dw.pMax.y) + "))");
}

void ErrorAccumulator::AddRows(int y0, int y1, const float* rgb) {
  const int w = dw_.Width();
  const Bounds2i& r = ref_.dataWindow;
  for (int y = y0; y < y1; ++y) {
    const float* a = rgb + size_t(y - y0) * size_t(w) * 3;
    const float* b = ref_.rgb.data() + (size_t(y - r.pMin.y) * size_t(r.Width()) + size_t(dw_.pMin.x - r.pMin.x)) * 3;
    for (int x = 0; x < w; ++x) acc_.AddPixel(a + 3 * x, b + 3 * x, 3, dw_.pMin.x + x, y);
  }
}

ErrorStats ImageError(const Image& img, const Image& reference, const std::string& path, const PixelRules& rules) {
  ErrorAccumulator acc(reference, path, img.fullResolution, img.dataWindow, rules);
  acc.AddRows(img.dataWindow.pMin.y, img.dataWindow.pMax.y, img.rgb.data());
  return acc.Finish();
}

ErrorStats ErrorAccumulator::Finish() const {
  ErrorStats s;
  s.have = true;
  s.reference = path_;
  s.diff = acc_.Finish();
  s.rmse = s.diff.rmse;
  s.relMse = s.diff.relMse;
  s.maxAbs = s.diff.maxAbs;
  s.maxX = s.diff.maxX;
  s.maxY = s.diff.maxY;
  s.values = s.diff.values;
  s.nonfinite = 3 * s.diff.pixels - s.diff.values;
  return s;
}

}  // namespace pbrtfilm
