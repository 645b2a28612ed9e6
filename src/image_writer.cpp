#include "image_writer.h"

#include <unistd.h>
#include <sys/stat.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "color.h"
#include "errors.h"

namespace pbrtfilm {

namespace OIIO = OIIO_NAMESPACE;

ImageFormat FormatFromPath(const std::string& path) {
  auto dot = path.find_last_of('.');
  auto slash = path.find_last_of('/');
  std::string ext = dot == std::string::npos || (slash != std::string::npos && dot < slash) ? "" : path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == "exr") return ImageFormat::EXR;
  if (ext == "png") return ImageFormat::PNG;
  if (ext == "pfm") return ImageFormat::PFM;
  if (ext == "tif" || ext == "tiff") return ImageFormat::TIFF;
  if (ext == "hdr") return ImageFormat::HDR;
  throw UsageError("output " + path + ": unknown image extension \"" + ext +
                   "\", expected .exr, .png, .pfm, .tif/.tiff or .hdr");
}

const char* FormatName(ImageFormat f) {
  switch (f) {
    case ImageFormat::EXR: return "openexr";
    case ImageFormat::PNG: return "png";
    case ImageFormat::PFM: return "pfm";
    case ImageFormat::TIFF: return "tiff";
    case ImageFormat::HDR: return "hdr";
  }
  return "?";
}

static std::string DirOf(const std::string& path) {
  auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

void CheckOutputPath(const std::string& path) {
  FormatFromPath(path);
  struct stat st {};
  if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError("output " + path + ": is a directory");
  const std::string dir = DirOf(path);
  if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw InputError("output " + path + ": folder " + dir + " does not exist");
  if (access(dir.c_str(), W_OK) != 0)
    throw InputError("output " + path + ": folder " + dir + " is not writable: " + std::strerror(errno));
}

namespace {

// Removes the temporary file unless committed.
struct TempFile {
  std::string path;
  bool committed = false;
  explicit TempFile(const std::string& target)
      : path(DirOf(target) + "/." + target.substr(target.find_last_of('/') + 1) + ".tmp" +
             std::to_string(getpid())) {}
  ~TempFile() {
    if (!committed) std::remove(path.c_str());
  }
  void Commit(const std::string& target) {
    if (std::rename(path.c_str(), target.c_str()) != 0)
      throw InputError("output " + target + ": cannot rename the finished image into place: " +
                       std::strerror(errno));
    committed = true;
  }
};

void WritePFM(const std::string& file, const std::string& target, const Image& img) {
  // pbrt-v3 WriteImagePFM (imageio.cpp 437-480): "PF", size, -1 (little endian),
  // rows bottom to top, crop region only.
  FILE* f = std::fopen(file.c_str(), "wb");
  if (!f) throw InputError("output " + target + ": cannot create: " + std::strerror(errno));
  const int w = img.Width(), h = img.Height();
  bool ok = std::fprintf(f, "PF\n%d %d\n%f\n", w, h, -1.0) > 0;
  for (int y = h - 1; ok && y >= 0; --y)
    ok = std::fwrite(img.rgb.data() + size_t(y) * size_t(w) * 3, sizeof(float), size_t(w) * 3, f) == size_t(w) * 3;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) throw InputError("output " + target + ": write failed: " + std::strerror(errno));
}

}  // namespace

WriteStats WriteImage(const std::string& path, const Image& img, const WriteOptions& opts, const Metadata& md,
                      const std::vector<std::pair<std::string, std::vector<float>>>& extra) {
  const ImageFormat fmt = FormatFromPath(path);
  WriteStats st;
  TempFile tmp(path);
  if (fmt == ImageFormat::PFM) {
    WritePFM(tmp.path, path, img);
    tmp.Commit(path);
    return st;
  }
  const int w = img.Width(), h = img.Height();
  const bool eightBit = fmt == ImageFormat::PNG;
  const bool extraOk = fmt == ImageFormat::EXR || fmt == ImageFormat::TIFF;
  const int nch = 3 + (extraOk ? int(extra.size()) : 0);
  OIIO::TypeDesc type = eightBit ? OIIO::TypeDesc::UINT8
                        : (fmt == ImageFormat::EXR && opts.half) ? OIIO::TypeDesc::HALF
                                                                  : OIIO::TypeDesc::FLOAT;
  OIIO::ImageSpec spec(w, h, nch, type);
  spec.x = img.dataWindow.pMin.x;
  spec.y = img.dataWindow.pMin.y;
  spec.full_x = 0;
  spec.full_y = 0;
  spec.full_width = img.fullResolution.x;
  spec.full_height = img.fullResolution.y;
  std::vector<std::string> names = {"R", "G", "B"};
  if (extraOk)
    for (auto& e : extra) names.push_back(e.first);
  spec.channelnames = names;
  for (auto& kv : md.strings) spec.attribute("pbrtfilm:" + kv.first, kv.second);
  for (auto& kv : md.floats) spec.attribute("pbrtfilm:" + kv.first, kv.second);
  for (auto& kv : md.ints) spec.attribute("pbrtfilm:" + kv.first, kv.second);
  if (fmt == ImageFormat::EXR) spec.attribute("compression", "zip");

  const size_t npix = size_t(w) * size_t(h);
  std::vector<float> fbuf;
  std::vector<uint8_t> bbuf;
  if (eightBit) {
    bbuf.resize(npix * 3);
    for (size_t i = 0; i < npix * 3; ++i) {
      st.nanWritten += std::isnan(img.rgb[i]);
      bbuf[i] = ToSRGB8(img.rgb[i]);
    }
  } else {
    fbuf.resize(npix * size_t(nch));
    for (size_t p = 0; p < npix; ++p) {
      for (int c = 0; c < 3; ++c) fbuf[p * size_t(nch) + size_t(c)] = img.rgb[p * 3 + size_t(c)];
      for (int e = 3; e < nch; ++e) fbuf[p * size_t(nch) + size_t(e)] = extra[size_t(e - 3)].second[p];
    }
    if (type == OIIO::TypeDesc::HALF)
      for (float& v : fbuf)
        if (std::abs(v) > 65504.f) {  // inf stays inf; finite overflow is clamped
          if (std::isfinite(v)) {
            v = std::copysign(65504.f, v);
            ++st.halfOverflow;
          }
        }
  }

  auto out = OIIO::ImageOutput::create(FormatName(fmt));
  if (!out) throw InputError("output " + path + ": OpenImageIO has no " + FormatName(fmt) + " writer");
  if (!out->open(tmp.path, spec))
    throw InputError("output " + path + ": cannot create: " + out->geterror());
  bool ok = eightBit ? out->write_image(OIIO::TypeDesc::UINT8, bbuf.data())
                     : out->write_image(OIIO::TypeDesc::FLOAT, fbuf.data());
  ok = out->close() && ok;
  if (!ok) throw InputError("output " + path + ": write failed: " + out->geterror());
  tmp.Commit(path);
  return st;
}

}  // namespace pbrtfilm
