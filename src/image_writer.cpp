#include "image_writer.h"

#include <unistd.h>
#include <sys/stat.h>

#include <dlfcn.h>
#include <fcntl.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <memory>
#include <mutex>

#include "color.h"
#include "errors.h"
#include "oiio_module.h"

namespace pbrtfilm {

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

bool SameFile(const std::string& a, const std::string& b) {
  struct stat sa {}, sb {};
  if (stat(a.c_str(), &sa) != 0 || stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

void CheckOutputPath(const std::string& path) {
  FormatFromPath(path);
  struct stat st {};
  if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError("output " + path + ": is a directory");
  const std::string dir = DirOf(path);
  if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw InputError("output " + path + ": folder " + dir + " does not exist");
  // Create (and remove) a file there now, so an unwritable place fails before
  // the work, not after it; access() alone says yes to root everywhere.
  const std::string probe = dir + "/.pbrtfilm-probe" + std::to_string(getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError("output " + path + ": folder " + dir + " is not writable: " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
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

std::string OiioModulePath() {
  if (const char* e = std::getenv("PBRTFILM_OIIO_MODULE")) return e;
  char exe[4096];
  ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = 0;
    std::string dir = DirOf(exe);
    std::string p = dir + "/libpbrtfilm_oiio.so";
    struct stat st {};
    if (stat(p.c_str(), &st) == 0) return p;
    p = dir + "/../libpbrtfilm_oiio.so";  // tests live one folder down
    if (stat(p.c_str(), &st) == 0) return p;
    p = dir + "/../lib/pbrtfilm/libpbrtfilm_oiio.so";  // installed layout
    if (stat(p.c_str(), &st) == 0) return p;
  }
  return "libpbrtfilm_oiio.so";
}

namespace {

// Loads libpbrtfilm_oiio.so once and returns one of its functions.
void* OiioSymbol(const char* name, const std::string& what) {
  static std::mutex m;
  static void* handle = nullptr;
  std::lock_guard<std::mutex> lk(m);
  if (!handle) {
    const std::string path = OiioModulePath();
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) throw InputError(what + ": cannot load the OpenImageIO module " + path + ": " + dlerror());
  }
  void* f = dlsym(handle, name);
  if (!f) throw InputError(what + ": the OpenImageIO module has no " + name);
  return f;
}

PbrtfilmOiioWriteFn LoadOiioWriter(const std::string& target) {
  return reinterpret_cast<PbrtfilmOiioWriteFn>(OiioSymbol("pbrtfilm_oiio_write", "output " + target));
}

Imf::Compression ParseCompression(const std::string& c) {
  static const std::pair<const char*, Imf::Compression> kinds[] = {
      {"none", Imf::NO_COMPRESSION}, {"rle", Imf::RLE_COMPRESSION},     {"zips", Imf::ZIPS_COMPRESSION},
      {"zip", Imf::ZIP_COMPRESSION}, {"piz", Imf::PIZ_COMPRESSION},     {"pxr24", Imf::PXR24_COMPRESSION},
      {"b44", Imf::B44_COMPRESSION}, {"b44a", Imf::B44A_COMPRESSION},   {"dwaa", Imf::DWAA_COMPRESSION},
      {"dwab", Imf::DWAB_COMPRESSION}};
  for (auto& k : kinds)
    if (c == k.first) return k.second;
  throw UsageError("unknown EXR compression \"" + c + "\", expected none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa or dwab");
}

void WriteEXR(const std::string& file, const std::string& target, const Image& img, const WriteOptions& opts,
              const Metadata& md, const std::vector<std::string>& names, const float* buf, int nch) {
  const bool half = opts.half;
  const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(img.fullResolution.x - 1, img.fullResolution.y - 1));
  const Imath::Box2i data(Imath::V2i(img.dataWindow.pMin.x, img.dataWindow.pMin.y),
                          Imath::V2i(img.dataWindow.pMax.x - 1, img.dataWindow.pMax.y - 1));
  Imf::Header header(display, data, 1.f, Imath::V2f(0, 0), 1.f, Imf::INCREASING_Y,
                     ParseCompression(opts.exrCompression));
  for (auto& n : names) header.channels().insert(n, Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
  for (auto& kv : md.strings) header.insert("pbrtfilm:" + kv.first, Imf::StringAttribute(kv.second));
  for (auto& kv : md.floats) header.insert("pbrtfilm:" + kv.first, Imf::FloatAttribute(kv.second));
  const size_t w = size_t(img.Width());
  std::vector<Imath::half> hbuf;
  if (half) hbuf.assign(buf, buf + w * size_t(img.Height()) * size_t(nch));
  const size_t es = half ? sizeof(Imath::half) : sizeof(float);
  const size_t xs = es * size_t(nch), ys = xs * w;
  // The frame buffer is addressed by absolute pixel coordinates of the data window.
  const char* data0 = half ? reinterpret_cast<const char*>(hbuf.data()) : reinterpret_cast<const char*>(buf);
  const char* base = data0 - ptrdiff_t(img.dataWindow.pMin.x) * ptrdiff_t(xs) -
                     ptrdiff_t(img.dataWindow.pMin.y) * ptrdiff_t(ys);
  Imf::FrameBuffer fb;
  for (int c = 0; c < nch; ++c)
    fb.insert(names[size_t(c)],
              Imf::Slice(half ? Imf::HALF : Imf::FLOAT, const_cast<char*>(base) + size_t(c) * es, xs, ys));
  try {
    // Uncompressed lines are copied, not encoded: OpenEXR's worker threads
    // would only add a hand-off per line (a futex round trip each, ~2000 per
    // 1080p image; the write took 0.044 s with them, 0.037 s without).
    const int nt = header.compression() == Imf::NO_COMPRESSION ? 0 : std::max(1, opts.threads);
    if (nt > 1 && Imf::globalThreadCount() < nt) Imf::setGlobalThreadCount(nt);
    Imf::OutputFile out(file.c_str(), header, nt);
    out.setFrameBuffer(fb);
    out.writePixels(img.Height());
  } catch (const std::exception& e) {
    throw InputError("output " + target + ": " + e.what());
  }
}

}  // namespace

WriteStats WriteImage(const std::string& path, const Image& img, const WriteOptions& opts, const Metadata& md,
                      const std::vector<std::pair<std::string, std::vector<float>>>& extra) {
  const ImageFormat fmt = FormatFromPath(path);
  if (fmt == ImageFormat::EXR) ParseCompression(opts.exrCompression);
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
  std::vector<std::string> names = {"R", "G", "B"};
  if (extraOk)
    for (auto& e : extra) names.push_back(e.first);

  const size_t npix = size_t(w) * size_t(h);
  std::vector<float, DefaultInitAllocator<float>> fbuf;
  std::vector<uint8_t> bbuf;
  // a plain float RGB EXR is written straight from the image
  const bool direct = fmt == ImageFormat::EXR && nch == 3 && !opts.half;
  if (direct) {
  } else if (eightBit) {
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
    if (fmt == ImageFormat::EXR && opts.half)
      for (float& v : fbuf)
        if (std::isfinite(v) && std::abs(v) > 65504.f) {  // inf stays inf; finite overflow is clamped
          v = std::copysign(65504.f, v);
          ++st.halfOverflow;
        }
  }

  if (fmt == ImageFormat::EXR) {
    WriteEXR(tmp.path, path, img, opts, md, names, direct ? img.rgb.data() : fbuf.data(), nch);
    tmp.Commit(path);
    return st;
  }

  std::vector<std::string> keys;
  std::vector<const char*> names_c, skeys, svals, fkeys;
  std::vector<float> fvals;
  for (auto& n : names) names_c.push_back(n.c_str());
  for (auto& kv : md.strings) keys.push_back("pbrtfilm:" + kv.first);
  for (auto& kv : md.floats) keys.push_back("pbrtfilm:" + kv.first);
  for (size_t i = 0; i < md.strings.size(); ++i) {
    skeys.push_back(keys[i].c_str());
    svals.push_back(md.strings[i].second.c_str());
  }
  for (size_t i = 0; i < md.floats.size(); ++i) {
    fkeys.push_back(keys[md.strings.size() + i].c_str());
    fvals.push_back(md.floats[i].second);
  }
  PbrtfilmOiioImage oi{};
  oi.width = w;
  oi.height = h;
  oi.x = img.dataWindow.pMin.x;
  oi.y = img.dataWindow.pMin.y;
  oi.fullWidth = img.fullResolution.x;
  oi.fullHeight = img.fullResolution.y;
  oi.channels = eightBit ? 3 : nch;
  oi.channelNames = names_c.data();
  oi.isUint8 = eightBit;
  oi.data = eightBit ? static_cast<const void*>(bbuf.data()) : static_cast<const void*>(fbuf.data());
  oi.nStrings = int(skeys.size());
  oi.stringKeys = skeys.data();
  oi.stringValues = svals.data();
  oi.nFloats = int(fkeys.size());
  oi.floatKeys = fkeys.data();
  oi.floatValues = fvals.data();
  char err[1024] = "";
  if (LoadOiioWriter(path)(FormatName(fmt), tmp.path.c_str(), &oi, err, sizeof err) != 0)
    throw InputError("output " + path + ": " + err);
  tmp.Commit(path);
  return st;
}

CompareResult CompareImages(const std::string& a, const std::string& b, double relEps) {
  auto fn = reinterpret_cast<PbrtfilmOiioCompareFn>(OiioSymbol("pbrtfilm_oiio_compare", "compare"));
  PbrtfilmOiioCompare r{};
  char err[1024] = "";
  if (fn(a.c_str(), b.c_str(), relEps, &r, err, sizeof err) != 0) throw InputError(std::string("compare: ") + err);
  CompareResult c;
  c.meanAbs = r.meanAbs;
  c.rmse = r.rmse;
  c.psnr = r.psnr;
  c.maxAbs = r.maxAbs;
  c.relMse = r.relMse;
  c.maxX = r.maxX;
  c.maxY = r.maxY;
  c.maxC = r.maxC;
  c.values = uint64_t(r.values);
  c.sameDataWindow = r.sameDataWindow != 0;
  return c;
}

}  // namespace pbrtfilm
