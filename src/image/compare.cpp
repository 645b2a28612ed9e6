#include "image/compare.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include "base/errors.h"
#include "image/image_writer.h"
#include "base/memory_budget.h"
#include "image/oiio_module.h"
#include "image/read_image.h"

namespace pbrtfilm {

std::string InputName(const std::string& path) { return path == "-" ? "stdin" : path; }

std::string SniffImageFormat(const std::string& s) {
  FloatImageFormat f;
  if (SniffFloatImage(s.data(), s.size(), &f)) return f == FloatImageFormat::Exr ? "exr" : "pfm";
  auto starts = [&](const char* m, size_t n) { return s.size() >= n && std::memcmp(s.data(), m, n) == 0; };
  if (starts("\x89PNG", 4)) return "png";
  if (starts("II*\0", 4) || starts("MM\0*", 4)) return "tif";
  if (starts("#?", 2)) return "hdr";
  if (starts("\xff\xd8\xff", 3)) return "jpg";
  return "";
}

namespace {

// A stream ("-", a pipe, a FIFO, a device) read whole; regular files are read
// by OpenImageIO itself. Throws CannotJudgeError naming it.
bool ReadStream(const std::string& path, std::string& bytes) {
  struct stat st {};
  if (path != "-" && (::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode))) return false;
  const int fd = path == "-" ? 0 : ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw CannotJudgeError(InputName(path) + ": cannot open: " + std::strerror(errno));
  char buf[1 << 16];
  for (;;) {
    const ssize_t k = ::read(fd, buf, sizeof buf);
    if (k == 0) break;
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) {
      const int e = errno;
      if (fd != 0) ::close(fd);
      throw CannotJudgeError(InputName(path) + ": read failed: " + std::strerror(e));
    }
    bytes.append(buf, size_t(k));
  }
  if (fd != 0) ::close(fd);
  if (bytes.empty()) throw CannotJudgeError(InputName(path) + ": empty (no image on the stream)");
  return true;
}

struct Input {
  std::string name, path, bytes;
  bool stream = false;
  PbrtfilmOiioInput c{};
};

void Prepare(const std::string& path, Input& in) {
  in.name = InputName(path);
  in.path = path;
  in.stream = ReadStream(path, in.bytes);
  if (in.stream) {
    const std::string ext = SniffImageFormat(in.bytes);
    in.path = in.name == "stdin" ? "stdin" : "stream";
    if (!ext.empty()) in.path += "." + ext;
  }
  in.c = {in.name.c_str(), in.path.c_str(), in.stream ? in.bytes.data() : nullptr,
          (unsigned long long)in.bytes.size()};
}

}  // namespace

namespace {

// The pair as OpenImageIO reads it (oiio_module.cpp): any format it knows.
void ReadPairOiio(const Input& a, const Input& b, uint64_t maxBytes, CompareResult& r, PbrtfilmOiioPair& p) {
  auto fn = reinterpret_cast<PbrtfilmOiioReadPairFn>(OiioSymbol("pbrtfilm_oiio_read_pair", "compare"));
  PbrtfilmOiioPairRequest req{maxBytes, &r.a, &r.b};
  char err[1024] = "";
  const int rc = fn(&a.c, &b.c, &req, &p, err, sizeof err);
  if (rc == 2) throw UsageError(std::string("compare: ") + err);
  if (rc != 0) throw CannotJudgeError(err);
}

// The pair read by pbrtfilm itself when both are EXR or PFM (read_image.h),
// to the same result as OpenImageIO's reading: the same R, G, B over the
// union of the data windows, the same windows and channel counts. It
// declines (false) what it cannot vouch for: another format, an EXR without
// R, G, B as half or float, a PFM scale other than -1 or 1 (OpenImageIO
// multiplies by it), bytes after a PFM's pixels, and every refusal or error
// (a partial film, the memory limit, other display windows, a damaged file).
// OpenImageIO then reads both and gives its own verdict and message.
bool ReadPairNative(const Input& a, const Input& b, uint64_t maxBytes, CompareResult& r, PbrtfilmOiioPair& p) {
  try {
    FloatImageFile A(a.name, a.path, a.stream ? &a.bytes : nullptr);
    FloatImageFile B(b.name, b.path, b.stream ? &b.bytes : nullptr);
    const Bounds2i u = Union(A.dataWindow(), B.dataWindow());
    const double need = 4.0 * (double(A.dataWindow().Area()) * double(A.channels()) +
                               double(B.dataWindow().Area()) * double(B.channels()) + 12.0 * double(u.Area()));
    for (const FloatImageFile* f : {&A, &B})
      if (!f->HasRgb() || !f->StringAttribute("pbrtfilm:partial").empty() ||
          (f->format() == FloatImageFormat::Pfm && std::abs(f->pfmScale()) != 1))
        return false;
    if (need > double(maxBytes) || A.fullResolution().x != B.fullResolution().x ||
        A.fullResolution().y != B.fullResolution().y || A.displayOrigin().x != B.displayOrigin().x ||
        A.displayOrigin().y != B.displayOrigin().y)
      return false;
    const Image ia = A.ReadRgb(), ib = B.ReadRgb();
    const int w = u.Width(), h = u.Height();
    for (const Image* im : {&ia, &ib}) {
      std::vector<float>& out = im == &ia ? r.a : r.b;
      out.assign(size_t(w) * size_t(h) * 3, 0.f);
      const Bounds2i d = im->dataWindow;
      for (int y = d.pMin.y; y < d.pMax.y; ++y)
        std::copy_n(im->rgb.data() + (size_t(y - d.pMin.y) * size_t(d.Width())) * 3, size_t(d.Width()) * 3,
                    out.data() + (size_t(y - u.pMin.y) * size_t(w) + size_t(d.pMin.x - u.pMin.x)) * 3);
    }
    p.fullWidth = A.fullResolution().x;
    p.fullHeight = A.fullResolution().y;
    p.channelsA = A.channels();
    p.channelsB = B.channels();
    p.sameDataWindow = A.dataWindow() == B.dataWindow();
    p.roiX = u.pMin.x;
    p.roiY = u.pMin.y;
    p.roiW = w;
    p.roiH = h;
    return true;
  } catch (const InputError&) {  // not EXR or PFM, or unreadable: OpenImageIO's turn
    return false;
  }
}

}  // namespace

CompareResult CompareImages(const std::string& a, const std::string& b, const CompareOptions& opts) {
  if (a == "-" && b == "-") throw UsageError("compare: A and B cannot both be stdin (-)");
  Input ia, ib;
  Prepare(a, ia);
  Prepare(b, ib);
  const MemoryLimit lim = ProcessMemoryLimit();
  const uint64_t rss = CurrentRssBytes();
  const uint64_t maxBytes = lim.bytes > rss ? lim.bytes - rss : 0;
  CompareResult r;
  PbrtfilmOiioPair p{};
  r.readNatively = opts.reader == CompareReader::Auto && ReadPairNative(ia, ib, maxBytes, r, p);
  if (!r.readNatively) ReadPairOiio(ia, ib, maxBytes, r, p);
  r.channelsA = p.channelsA;
  r.channelsB = p.channelsB;
  r.sameDataWindow = p.sameDataWindow != 0;
  r.fullResolution = {p.fullWidth, p.fullHeight};
  r.window = {{p.roiX, p.roiY}, {p.roiX + p.roiW, p.roiY + p.roiH}};
  DiffAccumulator acc(opts.rules, opts.relEps);
  for (int y = 0; y < p.roiH; ++y)
    for (int x = 0; x < p.roiW; ++x) {
      const size_t i = (size_t(y) * size_t(p.roiW) + size_t(x)) * 3;
      acc.AddPixel(&r.a[i], &r.b[i], 3, p.roiX + x, p.roiY + y);
    }
  r.stats = acc.Finish();
  if (!opts.keepPixels) {
    r.a = {};
    r.b = {};
  }
  return r;
}

namespace {

Image Blank(const CompareResult& r) {
  Image img;
  img.fullResolution = r.fullResolution;
  img.dataWindow = r.window;
  img.rgb.resize(r.a.size());
  return img;
}

bool SameClass(float x, float y) { return (std::isnan(x) && std::isnan(y)) || (std::isinf(x) && x == y); }

}  // namespace

Image AbsDiffImage(const CompareResult& r, double scale) {
  Image img = Blank(r);
  for (size_t i = 0; i < r.a.size(); ++i) {
    const float x = r.a[i], y = r.b[i];
    img.rgb[i] = std::isfinite(x) && std::isfinite(y) ? float(std::abs(double(x) - double(y)) * scale)
                 : SameClass(x, y)                    ? 0.f
                                                      : std::numeric_limits<float>::infinity();
  }
  return img;
}

Image SignedDiffImage(const CompareResult& r, double scale) {
  Image img = Blank(r);
  for (size_t i = 0; i < r.a.size(); ++i) {
    const float x = r.a[i], y = r.b[i];
    img.rgb[i] = SameClass(x, y) ? 0.f : float((double(x) - double(y)) * scale);
  }
  return img;
}

void Viridis(double t, float rgb[3]) {
  // viridis at 0, 1/8, ..., 1 (sRGB, 8-bit), interpolated in between
  static const unsigned char kAnchors[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                                {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                                {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
  t = std::isnan(t) ? 0 : std::min(1.0, std::max(0.0, t));
  const double f = t * 8;
  const int i = std::min(7, int(f));
  const double w = f - i;
  for (int c = 0; c < 3; ++c) {
    const double s = ((1 - w) * kAnchors[i][c] + w * kAnchors[i + 1][c]) / 255.0;  // sRGB encoded
    rgb[c] = float(s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4));
  }
}

Heatmap HeatmapImage(const CompareResult& r, double top, bool log) {
  Heatmap h;
  h.image = Blank(r);
  h.log = log;
  h.top = top > 0 ? top : r.stats.maxAbs;
  h.bottom = log ? h.top * 1e-6 : 0;
  const double span = log ? std::log10(h.top) - std::log10(h.bottom) : h.top;
  for (size_t p = 0; p < r.a.size() / 3; ++p) {
    double m = 0;
    bool mismatch = false;
    for (int c = 0; c < 3; ++c) {
      const float x = r.a[3 * p + c], y = r.b[3 * p + c];
      if (std::isfinite(x) && std::isfinite(y))
        m = std::max(m, std::abs(double(x) - double(y)));
      else
        mismatch |= !SameClass(x, y);
    }
    float* out = &h.image.rgb[3 * p];
    if (mismatch) {
      out[0] = 1, out[1] = 0, out[2] = 1;
      continue;
    }
    double t = 0;
    if (h.top > 0) t = log ? (m > h.bottom ? (std::log10(m) - std::log10(h.bottom)) / span : 0) : m / span;
    Viridis(t, out);
  }
  return h;
}

}  // namespace pbrtfilm
