#include "image/image_writer.h"

#include <dlfcn.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "base/errors.h"
#include "image/format_writers.h"

namespace pbrtfilm {

const std::vector<FormatSpec>& AllFormats() {
  // EXR and PFM have pbrtfilm's own writers; the others go through OpenImageIO.
  using A = Attributes;
  //                                               8-bit  half   extra  attributes reads image
  static const std::vector<FormatSpec> kFormats = {
      {ImageFormat::EXR, "EXR", "openexr", {"exr"}, false, true, true, A::Typed, true, WriteExrImage, WriteExrBands},
      {ImageFormat::PNG, "PNG", "png", {"png"}, true, false, false, A::Text, false, WriteOiioImage, nullptr},
      {ImageFormat::PFM, "PFM", "pfm", {"pfm"}, false, false, false, A::None, true, WritePfmImage, WritePfmBands},
      {ImageFormat::TIFF, "TIFF", "tiff", {"tif", "tiff"}, false, false, true, A::Typed, false, WriteOiioImage, nullptr},
      {ImageFormat::HDR, "HDR", "hdr", {"hdr"}, false, false, false, A::None, false, WriteOiioImage, nullptr},
  };
  return kFormats;
}

const FormatSpec& SpecOf(ImageFormat f) {
  for (const FormatSpec& s : AllFormats())
    if (s.format == f) return s;
  throw std::logic_error("image format without a spec");
}

static std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ".exr, .pfm, .png, .tif/.tiff or .hdr" (every extension), "exr|pfm|png|tif|hdr" (the first of each)
static std::string FormatList(const char* dot, bool every, const char* sep = ", ", const char* last = " or ") {
  std::string out;
  const auto& all = AllFormats();
  for (size_t i = 0; i < all.size(); ++i) {
    out += i == 0 ? "" : i + 1 == all.size() ? last : sep;
    for (size_t k = 0; k < (every ? all[i].names.size() : 1); ++k) out += std::string(k ? "/" : "") + dot + all[i].names[k];
  }
  return out;
}

ImageFormat FormatFromPath(const std::string& path) {
  auto dot = path.find_last_of('.');
  auto slash = path.find_last_of('/');
  const std::string ext =
      Lower(dot == std::string::npos || (slash != std::string::npos && dot < slash) ? "" : path.substr(dot + 1));
  for (const FormatSpec& s : AllFormats())
    for (const char* n : s.names)
      if (ext == n) return s.format;
  throw UsageError("output " + path + ": unknown image extension \"" + ext + "\", expected " + FormatList(".", true));
}

ImageFormat ParseImageFormat(const std::string& name) {
  const std::string n = Lower(name);
  for (const FormatSpec& s : AllFormats()) {
    if (n == s.writer) return s.format;  // "openexr"
    for (const char* e : s.names)
      if (n == e) return s.format;
  }
  throw UsageError("--format: unknown image format \"" + name + "\", expected " + FormatList("", false));
}

ImageFormat OutputFormat(const std::string& path, const std::string& format) {
  if (!format.empty()) return ParseImageFormat(format);
  if (path == "-") throw UsageError("-o - (standard output) needs --format " + FormatList("", false, "|", "|"));
  return FormatFromPath(path);
}

const char* FormatName(ImageFormat f) { return SpecOf(f).writer; }

static std::string DirOf(const std::string& path) {
  auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

namespace {

// The metadata with --exposure / --tonemap recorded (when given; the tone
// curve only where it applies).
Metadata WithDisplay(const Metadata& md, ImageFormat fmt, const DisplayTransform& d) {
  Metadata m = md;
  if (d.Given()) {  // a string: PNG keeps only text attributes
    char stops[32];
    std::snprintf(stops, sizeof stops, "%.9g", double(d.exposure));
    m.strings.push_back({"exposure", stops});
  }
  if (d.Given() && SpecOf(fmt).eightBit) m.strings.push_back({"tonemap", TonemapName(d.tonemap)});
  return m;
}

}  // namespace

std::string OiioModulePath() {
  if (const char* e = std::getenv("PBRTFILM_OIIO_MODULE")) return e;
  // Inside libpbrtfilm.so (a renderer using the public API): beside the library.
  Dl_info info {};
  if (dladdr(reinterpret_cast<void*>(&OiioModulePath), &info) && info.dli_fname) {
    const std::string self = info.dli_fname;
    if (self.find("libpbrtfilm.so") != std::string::npos) {
      const std::string dir = DirOf(self);
      struct stat st {};
      for (const std::string& p : {dir + "/pbrtfilm/libpbrtfilm_oiio.so", dir + "/libpbrtfilm_oiio.so"})
        if (stat(p.c_str(), &st) == 0) return p;
    }
  }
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
#ifdef PBRTFILM_MODULE_FROM_BINDIR
    p = dir + "/" PBRTFILM_MODULE_FROM_BINDIR "/libpbrtfilm_oiio.so";  // installed layout
    if (stat(p.c_str(), &st) == 0) return p;
#endif
    p = dir + "/../lib/pbrtfilm/libpbrtfilm_oiio.so";
    if (stat(p.c_str(), &st) == 0) return p;
  }
  return "libpbrtfilm_oiio.so";
}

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

void* OiioModuleFunction(const char* name, const std::string& what) { return OiioSymbol(name, what); }

WriteStats WriteImageRows(OutputFile& out, ImageFormat fmt, Point2i fullResolution, const Bounds2i& dw,
                          const RowSource& sourceRows, const WriteOptions& opts, const Metadata& md) {
  const FormatSpec& spec = SpecOf(fmt);
  WriteStats st;
  if (!spec.banded()) {  // through a whole image, which WriteImage scales by --exposure
    Image img;
    img.fullResolution = fullResolution;
    img.dataWindow = dw;
    img.rgb.resize(size_t(dw.Area()) * 3);
    const int bandRows = BandRows(dw.Width(), dw.Height());
    const size_t rowFloats = size_t(dw.Width()) * 3;
    for (int y0 = dw.pMin.y; y0 < dw.pMax.y; y0 += bandRows)
      sourceRows(y0, std::min(dw.pMax.y, y0 + bandRows), img.rgb.data() + size_t(y0 - dw.pMin.y) * rowFloats);
    return WriteImage(out, fmt, img, opts, md);
  }
  // --exposure scales each band as it is produced; the metadata records it
  const float factor = opts.display.Factor();
  const RowSource rows = [&](int y0, int y1, float* rgb) {
    sourceRows(y0, y1, rgb);
    ScaleValues(rgb, size_t(y1 - y0) * size_t(dw.Width()) * 3, factor);
  };
  spec.writeBands(out, fullResolution, dw, rows, opts, WithDisplay(md, fmt, opts.display), st);
  return st;
}

WriteStats WriteImage(const std::string& path, const Image& img, const WriteOptions& opts, const Metadata& md,
                      const ExtraChannels& extra) {
  const ImageFormat fmt = FormatFromPath(path);
  ValidateWriteOptions(fmt, opts, extra.size());
  OutputFile out(path, opts.output);
  WriteStats st = WriteImage(out, fmt, img, opts, md, extra);
  out.Commit();
  return st;
}

WriteStats WriteImage(OutputFile& out, ImageFormat fmt, const Image& source, const WriteOptions& opts,
                      const Metadata& md, const ExtraChannels& extra) {
  // --exposure: the image scaled (a copy: the caller's stays as developed)
  const float factor = opts.display.Factor();
  Image scaled;
  if (factor != 1.f) {
    scaled = source;
    ScaleValues(scaled.rgb.data(), scaled.rgb.size(), factor);
  }
  WriteStats st;
  SpecOf(fmt).write(out, fmt, factor != 1.f ? scaled : source, opts, WithDisplay(md, fmt, opts.display), extra, st);
  return st;
}

std::vector<float, DefaultInitAllocator<float>> InterleaveChannels(const Image& img, const ExtraChannels& extra) {
  const size_t npix = size_t(img.Width()) * size_t(img.Height()), nch = 3 + extra.size();
  std::vector<float, DefaultInitAllocator<float>> out(npix * nch);
  for (size_t p = 0; p < npix; ++p) {
    for (size_t c = 0; c < 3; ++c) out[p * nch + c] = img.rgb[p * 3 + c];
    for (size_t e = 0; e < extra.size(); ++e) out[p * nch + 3 + e] = extra[e].second[p];
  }
  return out;
}

void ValidateWriteOptions(ImageFormat fmt, const WriteOptions& opts, size_t extraChannels) {
  const FormatSpec& spec = SpecOf(fmt);
  const std::string name = spec.label;
  if (!spec.halfAndCompression) {
    if (opts.half) throw UsageError("--half applies to EXR output only, not " + name);
    if (!opts.exrCompression.empty())
      throw UsageError("--exr-compression applies to EXR output only, not " + name);
  } else if (!opts.exrCompression.empty()) {
    CheckExrCompression(opts.exrCompression);
  }
  if (extraChannels && !spec.extraChannels)
    throw UsageError("--aov channels need EXR or TIFF output; " + name + " has only R, G, B");
  if (!std::isfinite(opts.display.exposure) || std::abs(opts.display.exposure) > 64)
    throw UsageError("--exposure must be a finite number of stops in [-64, 64]");
  if (opts.display.tonemapGiven && !spec.eightBit)
    throw UsageError("--tonemap applies to display-referred (8-bit) output such as PNG, not " + name +
                     " (float values are kept as they are; --exposure applies to every format)");
}

}  // namespace pbrtfilm
