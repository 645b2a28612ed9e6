#include "image/image_writer.h"

#include <unistd.h>
#include <sys/stat.h>

#include <dlfcn.h>
#include <fcntl.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>
#include <Iex.h>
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

#include "base/color.h"
#include "base/errors.h"
#include "image/exr_output.h"
#include "base/memory_budget.h"
#include "image/oiio_module.h"

namespace pbrtfilm {

const std::vector<FormatSpec>& AllFormats() {
  // EXR and PFM have pbrtfilm's own writers; the others go through OpenImageIO.
  //                                              8-bit  half   extra  banded reads image
  static const std::vector<FormatSpec> kFormats = {
      {ImageFormat::EXR, "EXR", "openexr", {"exr"}, false, true, true, true, true},
      {ImageFormat::PNG, "PNG", "png", {"png"}, true, false, false, false, false},
      {ImageFormat::PFM, "PFM", "pfm", {"pfm"}, false, false, false, true, true},
      {ImageFormat::TIFF, "TIFF", "tiff", {"tif", "tiff"}, false, false, true, false, false},
      {ImageFormat::HDR, "HDR", "hdr", {"hdr"}, false, false, false, false, false},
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

void WritePFM(OutputFile& out, const Image& img) {
  // pbrt-v3 WriteImagePFM (imageio.cpp 437-480): "PF", size, -1 (little endian),
  // rows bottom to top, crop region only.
  const int w = img.Width(), h = img.Height();
  char head[64];
  const int n = std::snprintf(head, sizeof head, "PF\n%d %d\n%f\n", w, h, -1.0);
  out.Write(head, size_t(n));
  for (int y = h - 1; y >= 0; --y) out.Write(img.rgb.data() + size_t(y) * size_t(w) * 3, sizeof(float) * size_t(w) * 3);
}

// OpenEXR's output stream over an OutputFile.
class ExrStream final : public Imf::OStream {
 public:
  explicit ExrStream(OutputFile& out) : Imf::OStream(out.Target().c_str()), out_(out) {}
  void write(const char c[], int n) override {
    try {
      out_.WriteAt(c, size_t(n), pos_);
    } catch (const std::exception& e) {
      throw Iex::IoExc(e.what());  // OpenEXR's own exception type; the OutputFile keeps the failure
    }
    pos_ += uint64_t(n);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }

 private:
  OutputFile& out_;
  uint64_t pos_ = 0;
};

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

namespace {

// The OpenImageIO module's writes, into the OutputFile (which records a failure).
int SinkWrite(void* ctx, const void* data, size_t n, unsigned long long offset) {
  auto& out = *static_cast<OutputFile*>(ctx);
  try {
    out.WriteAt(data, n, offset);
    return 0;
  } catch (const std::exception&) {
    return 1;
  }
}

}  // namespace

void* OiioModuleFunction(const char* name, const std::string& what) { return OiioSymbol(name, what); }

namespace {

PbrtfilmOiioWriteFn LoadOiioWriter(const std::string& target) {
  return reinterpret_cast<PbrtfilmOiioWriteFn>(OiioSymbol("pbrtfilm_oiio_write", "output " + target));
}

Imf::Compression ParseCompression(const std::string& c) {
  if (c.empty()) return Imf::NO_COMPRESSION;
  static const std::pair<const char*, Imf::Compression> kinds[] = {
      {"none", Imf::NO_COMPRESSION}, {"rle", Imf::RLE_COMPRESSION},     {"zips", Imf::ZIPS_COMPRESSION},
      {"zip", Imf::ZIP_COMPRESSION}, {"piz", Imf::PIZ_COMPRESSION},     {"pxr24", Imf::PXR24_COMPRESSION},
      {"b44", Imf::B44_COMPRESSION}, {"b44a", Imf::B44A_COMPRESSION},   {"dwaa", Imf::DWAA_COMPRESSION},
      {"dwab", Imf::DWAB_COMPRESSION}};
  for (auto& k : kinds)
    if (c == k.first) return k.second;
  throw UsageError("unknown EXR compression \"" + c + "\", expected none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa or dwab");
}

void WriteImageEXR(OutputFile& file, const Image& img, const WriteOptions& opts, const Metadata& md,
                   const std::vector<std::string>& names, const float* buf, int nch) {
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
  // Uncompressed lines are copied, not encoded: OpenEXR's worker threads
  // would only add a hand-off per line (a futex round trip each; measured in
  // bench/NOTES.md, "EXR: no OpenEXR worker threads when uncompressed").
  WriteExr(file, header, fb, header.compression() == Imf::NO_COMPRESSION ? 0 : std::max(1, opts.threads));
}

}  // namespace

void WriteExr(OutputFile& out, const Imf::Header& header, const Imf::FrameBuffer& fb, int threads) {
  try {
    if (threads > 1 && Imf::globalThreadCount() < threads) Imf::setGlobalThreadCount(threads);
    ExrStream stream(out);
    Imf::OutputFile exr(stream, header, threads);
    exr.setFrameBuffer(fb);
    exr.writePixels(header.dataWindow().max.y - header.dataWindow().min.y + 1);
    // the destructor writes the line offset table (its errors stay in `out`)
  } catch (const std::exception& e) {
    out.ThrowIfFailed();  // the OS reason, when the write failed
    throw InputError("output " + out.Target() + ": " + e.what());
  }
  out.ThrowIfFailed();
}

WriteStats WriteImageRows(OutputFile& out, ImageFormat fmt, Point2i fullResolution, const Bounds2i& dw,
                          const RowSource& sourceRows, const WriteOptions& opts, const Metadata& sourceMd) {
  WriteStats st;
  // --exposure scales each band as it is produced; the metadata records it
  const float factor = opts.display.Factor();
  const RowSource rows = [&](int y0, int y1, float* rgb) {
    sourceRows(y0, y1, rgb);
    ScaleValues(rgb, size_t(y1 - y0) * size_t(dw.Width()) * 3, factor);
  };
  const Metadata md = WithDisplay(sourceMd, fmt, opts.display);
  const int w = dw.Width(), h = dw.Height();
  const size_t rowFloats = size_t(w) * 3;
  const int bandRows = BandRows(w, h);
  std::vector<float> band(rowFloats * size_t(bandRows));
  if (fmt == ImageFormat::PFM) {
    // pbrt-v3's layout: rows bottom to top
    char head[64];
    const int n = std::snprintf(head, sizeof head, "PF\n%d %d\n%f\n", w, h, -1.0);
    out.Write(head, size_t(n));
    for (int y1 = dw.pMax.y; y1 > dw.pMin.y;) {
      const int y0 = std::max(dw.pMin.y, y1 - bandRows);
      rows(y0, y1, band.data());
      for (int y = y1 - 1; y >= y0; --y) out.Write(band.data() + size_t(y - y0) * rowFloats, sizeof(float) * rowFloats);
      y1 = y0;
    }
    return st;
  }
  if (!SpecOf(fmt).banded) {
    Image img;
    img.fullResolution = fullResolution;
    img.dataWindow = dw;
    img.rgb.resize(size_t(dw.Area()) * 3);
    for (int y0 = dw.pMin.y; y0 < dw.pMax.y; y0 += bandRows)
      sourceRows(y0, std::min(dw.pMax.y, y0 + bandRows), img.rgb.data() + size_t(y0 - dw.pMin.y) * rowFloats);
    return WriteImage(out, fmt, img, opts, sourceMd);  // which applies the display transform
  }
  const bool half = opts.half;
  const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(fullResolution.x - 1, fullResolution.y - 1));
  const Imath::Box2i data(Imath::V2i(dw.pMin.x, dw.pMin.y), Imath::V2i(dw.pMax.x - 1, dw.pMax.y - 1));
  Imf::Header header(display, data, 1.f, Imath::V2f(0, 0), 1.f, Imf::INCREASING_Y, ParseCompression(opts.exrCompression));
  for (const char* n : {"R", "G", "B"}) header.channels().insert(n, Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
  for (auto& kv : md.strings) header.insert("pbrtfilm:" + kv.first, Imf::StringAttribute(kv.second));
  for (auto& kv : md.floats) header.insert("pbrtfilm:" + kv.first, Imf::FloatAttribute(kv.second));
  const int threads = header.compression() == Imf::NO_COMPRESSION ? 0 : std::max(1, opts.threads);
  std::vector<Imath::half> hband(half ? band.size() : 0);
  const size_t es = half ? sizeof(Imath::half) : sizeof(float), xs = es * 3, ys = xs * size_t(w);
  try {
    if (threads > 1 && Imf::globalThreadCount() < threads) Imf::setGlobalThreadCount(threads);
    ExrStream stream(out);
    Imf::OutputFile exr(stream, header, threads);
    for (int y0 = dw.pMin.y; y0 < dw.pMax.y; y0 += bandRows) {
      const int y1 = std::min(dw.pMax.y, y0 + bandRows);
      rows(y0, y1, band.data());
      const size_t nv = size_t(y1 - y0) * rowFloats;
      if (half)
        for (size_t i = 0; i < nv; ++i) {
          float v = band[i];
          if (std::isfinite(v) && std::abs(v) > 65504.f) {  // inf stays inf; finite overflow is clamped
            v = std::copysign(65504.f, v);
            ++st.halfOverflow;
          }
          hband[i] = Imath::half(v);
        }
      // the band's frame buffer, addressed by absolute pixel coordinates
      const char* data0 = half ? reinterpret_cast<const char*>(hband.data()) : reinterpret_cast<const char*>(band.data());
      const char* base = data0 - ptrdiff_t(dw.pMin.x) * ptrdiff_t(xs) - ptrdiff_t(y0) * ptrdiff_t(ys);
      Imf::FrameBuffer fb;
      for (int c = 0; c < 3; ++c)
        fb.insert(c == 0 ? "R" : c == 1 ? "G" : "B",
                  Imf::Slice(half ? Imf::HALF : Imf::FLOAT, const_cast<char*>(base) + size_t(c) * es, xs, ys));
      exr.setFrameBuffer(fb);
      exr.writePixels(y1 - y0);
    }
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const InputError&) {
    throw;  // from the rows (a policy), or the output's own failure
  } catch (const std::exception& e) {
    out.ThrowIfFailed();
    throw InputError("output " + out.Target() + ": " + e.what());
  }
  out.ThrowIfFailed();
  return st;
}

WriteStats WriteImage(const std::string& path, const Image& img, const WriteOptions& opts, const Metadata& md,
                      const std::vector<std::pair<std::string, std::vector<float>>>& extra) {
  const ImageFormat fmt = FormatFromPath(path);
  ValidateWriteOptions(fmt, opts, extra.size());
  OutputFile out(path, opts.output);
  WriteStats st = WriteImage(out, fmt, img, opts, md, extra);
  out.Commit();
  return st;
}

WriteStats WriteImage(OutputFile& out, ImageFormat fmt, const Image& source, const WriteOptions& opts,
                      const Metadata& sourceMd, const std::vector<std::pair<std::string, std::vector<float>>>& extra) {
  // --exposure: the image scaled (a copy: the caller's stays as developed)
  const float factor = opts.display.Factor();
  Image scaled;
  if (factor != 1.f) {
    scaled = source;
    ScaleValues(scaled.rgb.data(), scaled.rgb.size(), factor);
  }
  const Image& img = factor != 1.f ? scaled : source;
  const Metadata md = WithDisplay(sourceMd, fmt, opts.display);
  const Tonemap curve = opts.display.tonemap;
  WriteStats st;
  if (fmt == ImageFormat::PFM) {
    WritePFM(out, img);
    return st;
  }
  const int w = img.Width(), h = img.Height();
  const FormatSpec& spec = SpecOf(fmt);
  const bool eightBit = spec.eightBit;
  const bool extraOk = spec.extraChannels;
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
      bbuf[i] = ToSRGB8(ApplyTonemap(curve, img.rgb[i]));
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
    WriteImageEXR(out, img, opts, md, names, direct ? img.rgb.data() : fbuf.data(), nch);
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
  PbrtfilmOiioSink sink{&out, &SinkWrite, out.Target().c_str()};
  char err[1024] = "";
  const int rc = LoadOiioWriter(out.Target())(FormatName(fmt), &sink, &oi, err, sizeof err);
  out.ThrowIfFailed();  // a failed write, with its OS reason
  if (rc != 0) throw InputError("output " + out.Target() + ": " + err);
  return st;
}

void ValidateWriteOptions(ImageFormat fmt, const WriteOptions& opts, size_t extraChannels) {
  const FormatSpec& spec = SpecOf(fmt);
  const std::string name = spec.label;
  if (!spec.halfAndCompression) {
    if (opts.half) throw UsageError("--half applies to EXR output only, not " + name);
    if (!opts.exrCompression.empty())
      throw UsageError("--exr-compression applies to EXR output only, not " + name);
  } else if (!opts.exrCompression.empty()) {
    ParseCompression(opts.exrCompression);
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
