#include "image/reference_error.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "base/errors.h"

namespace pbrtfilm {

static void CheckSize(const std::string& path, int w, int h, Point2i full) {
  if (w != full.x || h != full.y)
    throw CannotJudgeError(path + ": the reference is " + std::to_string(w) + " x " + std::to_string(h) + ", the film " +
                     std::to_string(full.x) + " x " + std::to_string(full.y));
}

static Image ReadPfm(const std::string& path, Point2i full, const Bounds2i* crop) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CannotJudgeError(path + ": cannot open the reference image: " + std::strerror(errno));
  std::string magic;
  int w = 0, h = 0;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  const int sep = in.get();  // the one whitespace byte before the data
  if (!in || magic != "PF" || w <= 0 || h <= 0 || w > (1 << 20) || h > (1 << 20) || scale == 0 || !std::isfinite(scale))
    throw CannotJudgeError(path + ": not a colour PFM (expected \"PF\", width, height, scale)");
  if (sep != '\n' && sep != ' ' && sep != '\t')
    throw CannotJudgeError(path + ": PFM: expected one whitespace byte (a newline) after the scale");
  Image img;
  img.fullResolution = {w, h};
  img.dataWindow = {{0, 0}, {w, h}};
  // A PFM has no windows: one of the crop's size is the crop (pbrt-v3
  // writes a cropped render so).
  if (crop && (w != full.x || h != full.y) && w == crop->Width() && h == crop->Height()) {
    img.fullResolution = full;
    img.dataWindow = *crop;
  } else {
    CheckSize(path, w, h, full);
  }
  img.rgb.resize(size_t(w) * size_t(h) * 3);
  const bool little = scale < 0;
  uint32_t probe = 1;
  const bool hostLittle = *reinterpret_cast<uint8_t*>(&probe) == 1;
  for (int y = h - 1; y >= 0; --y) {  // rows bottom to top
    float* row = img.rgb.data() + size_t(y) * size_t(w) * 3;
    if (!in.read(reinterpret_cast<char*>(row), std::streamsize(sizeof(float) * size_t(w) * 3)))
      throw CannotJudgeError(path + ": PFM data ends early (row " + std::to_string(h - 1 - y) + " of " + std::to_string(h) + ")");
    if (little != hostLittle)
      for (size_t i = 0; i < size_t(w) * 3; ++i) {
        uint32_t v;
        std::memcpy(&v, row + i, 4);
        v = __builtin_bswap32(v);
        std::memcpy(row + i, &v, 4);
      }
  }
  if (in.peek() != std::char_traits<char>::eof())
    throw CannotJudgeError(path + ": PFM: bytes after the " + std::to_string(w) + " x " + std::to_string(h) +
                     " pixels (a header that is not what it says?)");
  return img;
}

static Image ReadExr(const std::string& path, Point2i full) {
  try {
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dispw = in.header().displayWindow(), dataw = in.header().dataWindow();
    if (dispw.min.x != 0 || dispw.min.y != 0) throw CannotJudgeError(path + ": the display window does not start at (0, 0)");
    CheckSize(path, dispw.max.x + 1, dispw.max.y + 1, full);
    if (dataw.min.x < 0 || dataw.min.y < 0 || dataw.max.x > dispw.max.x || dataw.max.y > dispw.max.y ||
        dataw.min.x > dataw.max.x || dataw.min.y > dataw.max.y)
      throw CannotJudgeError(path + ": the data window is empty or not inside the display window");
    for (const char* c : {"R", "G", "B"})
      if (!in.header().channels().findChannel(c))
        throw CannotJudgeError(path + ": the reference has no " + c + " channel");
    Image img;
    img.fullResolution = {dispw.max.x + 1, dispw.max.y + 1};
    img.dataWindow = {{dataw.min.x, dataw.min.y}, {dataw.max.x + 1, dataw.max.y + 1}};
    const int w = img.dataWindow.Width(), h = img.dataWindow.Height();
    img.rgb.resize(size_t(w) * size_t(h) * 3);
    const size_t xs = 3 * sizeof(float), ys = xs * size_t(w);
    char* base = reinterpret_cast<char*>(img.rgb.data()) - ptrdiff_t(dataw.min.x) * ptrdiff_t(xs) -
                 ptrdiff_t(dataw.min.y) * ptrdiff_t(ys);
    Imf::FrameBuffer fb;
    for (int c = 0; c < 3; ++c)
      fb.insert(c == 0 ? "R" : c == 1 ? "G" : "B", Imf::Slice(Imf::FLOAT, base + size_t(c) * sizeof(float), xs, ys));
    in.setFrameBuffer(fb);
    in.readPixels(dataw.min.y, dataw.max.y);
    return img;
  } catch (const CannotJudgeError&) {
    throw;
  } catch (const std::exception& e) {
    throw CannotJudgeError(path + ": cannot read the reference image: " + e.what());
  }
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
  if (ext == "pfm") return ReadPfm(path, full, crop);
  return ReadExr(path, full);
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
