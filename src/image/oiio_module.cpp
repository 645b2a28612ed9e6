#include "image/oiio_module.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <memory>
#include <unistd.h>
#include <ctime>
#include <string>
#include <vector>

namespace {

// OpenImageIO's output goes through pbrtfilm's checked OutputFile: a proxy
// that forwards every byte to the sink and remembers whether one failed.
class SinkProxy final : public OIIO_NAMESPACE::Filesystem::IOProxy {
 public:
  explicit SinkProxy(const PbrtfilmOiioSink& s) : IOProxy(s.name, Write), sink_(s) {}
  const char* proxytype() const override { return "pbrtfilm"; }
  size_t write(const void* buf, size_t n) override {
    const size_t k = pwrite(buf, n, m_pos);
    m_pos += int64_t(k);
    return k;
  }
  size_t pwrite(const void* buf, size_t n, int64_t offset) override {
    if (failed_ || offset < 0) return 0;
    if (n == 0) return 0;
    if (sink_.write(sink_.ctx, buf, n, (unsigned long long)offset) != 0) {
      failed_ = true;
      return 0;
    }
    end_ = std::max(end_, size_t(offset) + n);
    return n;
  }
  size_t size() const override { return end_; }
  bool Failed() const { return failed_; }

 private:
  PbrtfilmOiioSink sink_;
  bool failed_ = false;
  size_t end_ = 0;
};

}  // namespace

extern "C" __attribute__((visibility("default"))) int pbrtfilm_oiio_write(const char* format,
                                                                          const PbrtfilmOiioSink* sink,
                                                                          const PbrtfilmOiioImage* img, char* err,
                                                                          size_t errLen) {
  namespace OIIO = OIIO_NAMESPACE;
  auto fail = [&](const std::string& m) {
    std::snprintf(err, errLen, "%s", m.c_str());
    return 1;
  };
  const OIIO::TypeDesc type = img->isUint8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
  OIIO::ImageSpec spec(img->width, img->height, img->channels, type);
  spec.x = img->x;
  spec.y = img->y;
  spec.full_x = 0;
  spec.full_y = 0;
  spec.full_width = img->fullWidth;
  spec.full_height = img->fullHeight;
  spec.channelnames.clear();
  for (int c = 0; c < img->channels; ++c) spec.channelnames.push_back(img->channelNames[c]);
  spec.alpha_channel = -1;  // extra channels are data (weight, count, variance), not alpha
  for (int i = 0; i < img->nStrings; ++i) spec.attribute(img->stringKeys[i], img->stringValues[i]);
  // Reproducible bytes: TIFF records a DateTime (the current second unless
  // told otherwise); SOURCE_DATE_EPOCH fixes it, as for reproducible builds.
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH")) {
    const std::time_t t = std::time_t(std::strtoll(epoch, nullptr, 10));
    std::tm tm {};
    char when[32];
    if (gmtime_r(&t, &tm) && std::strftime(when, sizeof when, "%Y:%m:%d %H:%M:%S", &tm))
      spec.attribute("DateTime", when);
  }
  for (int i = 0; i < img->nFloats; ++i) spec.attribute(img->floatKeys[i], img->floatValues[i]);
  if (std::strcmp(format, "tiff") == 0) {
    // TIFF has no tag for channel names or for arbitrary key/value metadata
    // (OpenImageIO's TIFF writer drops both: extra channels read back as
    // "channel3"...). pbrtfilm keeps them in the ImageDescription tag as one
    // JSON document: {"schema": "pbrtfilm-tiff/1", "channels": [...],
    // "metadata": {"pbrtfilm:KEY": value, ...}} (docs/STATS.md).
    nlohmann::json md = nlohmann::json::object();
    for (int i = 0; i < img->nStrings; ++i) md[img->stringKeys[i]] = img->stringValues[i];
    for (int i = 0; i < img->nFloats; ++i) {
      const float v = img->floatValues[i];
      md[img->floatKeys[i]] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf");
    }
    nlohmann::json channels = nlohmann::json::array();
    for (int c = 0; c < img->channels; ++c) channels.push_back(img->channelNames[c]);
    const nlohmann::json desc = {{"schema", "pbrtfilm-tiff/1"}, {"channels", channels}, {"metadata", md}};
    spec.attribute("ImageDescription", desc.dump());
    spec.attribute("Software", md.value("pbrtfilm:version", std::string()).empty()
                                   ? std::string("pbrtfilm")
                                   : "pbrtfilm " + md["pbrtfilm:version"].get<std::string>());
  }
  auto out = OIIO::ImageOutput::create(format);
  if (!out) return fail(std::string("OpenImageIO has no ") + format + " writer");
  if (!out->supports("ioproxy")) return fail(std::string("OpenImageIO's ") + format + " writer cannot write through a proxy");
  SinkProxy proxy(*sink);
  if (!out->set_ioproxy(&proxy)) return fail("cannot attach the output proxy: " + out->geterror());
  if (!out->open(sink->name, spec)) return fail("cannot create: " + out->geterror());
  bool ok = out->write_image(type, img->data);
  ok = out->close() && ok;
  if (proxy.Failed()) return fail("write failed");  // the sink has the OS reason
  if (!ok) return fail("write failed: " + out->geterror());
  return 0;
}

namespace {

// One input of compare, its spec read: a file, or bytes in memory (a stream)
// through OpenImageIO's IOMemReader; a reader that cannot take a proxy gets
// them in a temporary file, removed once the pixels are read.
struct Loaded {
  std::unique_ptr<OIIO_NAMESPACE::Filesystem::IOMemReader> proxy;
  std::unique_ptr<OIIO_NAMESPACE::ImageBuf> buf;
  std::string temp;
  ~Loaded() {
    if (!temp.empty()) ::unlink(temp.c_str());
  }
};

bool Open(const PbrtfilmOiioInput& in, Loaded& l, std::string& err) {
  namespace OIIO = OIIO_NAMESPACE;
  if (in.data) {
    l.proxy = std::make_unique<OIIO::Filesystem::IOMemReader>(in.data, size_t(in.size));
    l.buf = std::make_unique<OIIO::ImageBuf>(in.path, 0, 0, nullptr, nullptr, l.proxy.get());
    if (l.buf->init_spec(in.path, 0, 0)) return true;
    // the format's reader takes no proxy: a temporary file with the same extension
    const std::string path = in.path;
    const size_t dot = path.find_last_of('.');
    const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
    const char* dir = std::getenv("TMPDIR");
    std::string tmpl = std::string(dir && *dir ? dir : "/tmp") + "/pbrtfilm-compare-XXXXXX" + ext;
    const int fd = ::mkstemps(&tmpl[0], int(ext.size()));
    if (fd < 0) return err = in.name + std::string(": cannot create a temporary file: ") + std::strerror(errno), false;
    l.temp = tmpl;
    const char* p = static_cast<const char*>(in.data);
    for (unsigned long long done = 0; done < in.size;) {
      const ssize_t k = ::write(fd, p + done, size_t(in.size - done));
      if (k <= 0) {
        ::close(fd);
        return err = in.name + std::string(": cannot write a temporary file: ") + std::strerror(errno), false;
      }
      done += (unsigned long long)k;
    }
    ::close(fd);
    l.buf = std::make_unique<OIIO::ImageBuf>(l.temp);
    if (l.buf->init_spec(l.temp, 0, 0)) return true;
  } else {
    l.buf = std::make_unique<OIIO::ImageBuf>(in.path);
    if (l.buf->init_spec(in.path, 0, 0)) return true;
  }
  err = in.name + std::string(": ") + l.buf->geterror();
  return false;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) int pbrtfilm_oiio_read_pair(const PbrtfilmOiioInput* a,
                                                                              const PbrtfilmOiioInput* b,
                                                                              const PbrtfilmOiioPairRequest* req,
                                                                              PbrtfilmOiioPair* out, char* err,
                                                                              size_t errLen) {
  namespace OIIO = OIIO_NAMESPACE;
  auto fail = [&](const std::string& m, int code = 1) {
    std::snprintf(err, errLen, "%s", m.c_str());
    return code;
  };
  Loaded la, lb;
  std::string msg;
  if (!Open(*a, la, msg) || !Open(*b, lb, msg)) return fail(msg);
  OIIO::ImageBuf &A = *la.buf, &B = *lb.buf;
  for (const PbrtfilmOiioInput* in : {a, b}) {
    const OIIO::ImageBuf& im = in == a ? A : B;
    if (!im.spec().get_string_attribute("pbrtfilm:partial").empty())
      return fail(std::string(in->name) + " is a partial film (raw accumulators, not an image): develop it first with "
                  "'pbrtfilm merge " + in->name + " -o image.exr' and compare that", 2);
  }
  {
    // Both images as float, and the union of their data windows twice (3 channels) and the diff images.
    const OIIO::ROI u = OIIO::roi_union(A.roi(), B.roi());
    const double need = 4.0 * (double(A.spec().image_pixels()) * A.spec().nchannels +
                               double(B.spec().image_pixels()) * B.spec().nchannels + 12.0 * double(u.npixels()));
    if (need > double(req->maxBytes))
      return fail("comparing " + std::string(a->name) + " and " + std::string(b->name) + " needs " +
                  std::to_string((unsigned long long)(need / 1048576)) + " MiB, more than the " +
                  std::to_string(req->maxBytes >> 20) + " MiB this process may use");
  }
  const OIIO::ImageSpec &sa = A.spec(), &sb = B.spec();
  if (sa.full_width != sb.full_width || sa.full_height != sb.full_height || sa.full_x != sb.full_x ||
      sa.full_y != sb.full_y)
    return fail("display windows differ: " + std::string(a->name) + " is " + std::to_string(sa.full_width) + " x " +
                std::to_string(sa.full_height) + ", " + b->name + " " + std::to_string(sb.full_width) + " x " +
                std::to_string(sb.full_height));
  for (const PbrtfilmOiioInput* in : {a, b})
    if ((in == a ? sa : sb).nchannels < 3)
      return fail(std::string(in->name) + " has " + std::to_string((in == a ? sa : sb).nchannels) +
                  " channels; compare needs R, G, B");
  if (!A.read(0, 0, true, OIIO::TypeDesc::FLOAT)) return fail(std::string(a->name) + ": " + A.geterror());
  if (!B.read(0, 0, true, OIIO::TypeDesc::FLOAT)) return fail(std::string(b->name) + ": " + B.geterror());
  OIIO::ROI roi = OIIO::roi_union(A.roi(), B.roi());
  roi.chbegin = 0;
  roi.chend = 3;
  auto* pa = static_cast<std::vector<float>*>(req->pixelsA);
  auto* pb = static_cast<std::vector<float>*>(req->pixelsB);
  pa->assign(roi.npixels() * 3, 0.f);
  pb->assign(pa->size(), 0.f);
  if (!A.get_pixels(roi, OIIO::TypeDesc::FLOAT, pa->data()) || !B.get_pixels(roi, OIIO::TypeDesc::FLOAT, pb->data()))
    return fail("cannot read pixels: " + A.geterror() + B.geterror());
  out->fullWidth = sa.full_width;
  out->fullHeight = sa.full_height;
  out->channelsA = sa.nchannels;
  out->channelsB = sb.nchannels;
  out->sameDataWindow = A.roi().xbegin == B.roi().xbegin && A.roi().xend == B.roi().xend &&
                        A.roi().ybegin == B.roi().ybegin && A.roi().yend == B.roi().yend;
  out->roiX = roi.xbegin;
  out->roiY = roi.ybegin;
  out->roiW = roi.width();
  out->roiH = roi.height();
  return 0;
}

namespace {

// Per-channel statistics over the finite values, and the non-finite counts.
nlohmann::json ChannelStats(const OIIO_NAMESPACE::ImageSpec& spec, const std::vector<float>& px) {
  const size_t nch = size_t(spec.nchannels);
  std::vector<double> lo(nch, INFINITY), hi(nch, -INFINITY), sum(nch, 0);
  std::vector<long long> finite(nch, 0), nan(nch, 0), inf(nch, 0);
  for (size_t i = 0; i < px.size(); ++i) {
    const size_t c = i % nch;
    const float v = px[i];
    if (std::isnan(v)) {
      ++nan[c];
    } else if (std::isinf(v)) {
      ++inf[c];
    } else {
      lo[c] = std::min(lo[c], double(v));
      hi[c] = std::max(hi[c], double(v));
      sum[c] += double(v);
      ++finite[c];
    }
  }
  nlohmann::json out = nlohmann::json::array();
  for (size_t c = 0; c < nch; ++c) {
    const bool any = finite[c] > 0;
    out.push_back({{"name", c < spec.channelnames.size() ? spec.channelnames[c] : "channel" + std::to_string(c)},
                   {"type", spec.channelformat(int(c)).c_str()},
                   {"min", any ? nlohmann::json(lo[c]) : nlohmann::json(nullptr)},
                   {"max", any ? nlohmann::json(hi[c]) : nlohmann::json(nullptr)},
                   {"mean", any ? nlohmann::json(sum[c] / double(finite[c])) : nlohmann::json(nullptr)},
                   {"finite", finite[c]},
                   {"nan", nan[c]},
                   {"inf", inf[c]}});
  }
  return out;
}

nlohmann::json Window(int x, int y, int w, int h) { return {{"x", x}, {"y", y}, {"width", w}, {"height", h}}; }

}  // namespace

extern "C" __attribute__((visibility("default"))) int pbrtfilm_oiio_image_info(const char* path,
                                                                               unsigned long long maxBytes,
                                                                               void* json, char* err, size_t errLen) {
  namespace OIIO = OIIO_NAMESPACE;
  auto fail = [&](const std::string& m, int code) {
    std::snprintf(err, errLen, "%s", m.c_str());
    return code;
  };
  auto in = OIIO::ImageInput::open(path);
  if (!in) return fail(OIIO::geterror(), 3);
  const OIIO::ImageSpec spec = in->spec();
  const double need = 4.0 * double(spec.image_pixels()) * double(std::max(1, spec.nchannels));
  if (need > double(maxBytes))
    return fail(std::string(path) + ": its pixels need " + std::to_string((unsigned long long)(need / 1048576)) +
                    " MiB as float, more than the " + std::to_string(maxBytes >> 20) + " MiB this process may use",
                1);
  std::vector<float> px(size_t(spec.image_pixels()) * size_t(std::max(1, spec.nchannels)));
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()))
    return fail(std::string(path) + ": " + in->geterror(), 1);
  nlohmann::json meta = nlohmann::json::object();
  for (const OIIO::ParamValue& p : spec.extra_attribs) meta[p.name().string()] = p.get_string();
  nlohmann::json j = {{"schema", "pbrtfilm-image-info/1"},
                      {"file", path},
                      {"format", in->format_name()},
                      {"size", {spec.width, spec.height}},
                      {"data_window", Window(spec.x, spec.y, spec.width, spec.height)},
                      {"display_window", Window(spec.full_x, spec.full_y, spec.full_width, spec.full_height)},
                      {"pixels", (long long)spec.image_pixels()},
                      {"channels", ChannelStats(spec, px)},
                      {"partial_film", !spec.get_string_attribute("pbrtfilm:partial").empty()},
                      {"metadata", meta}};
  long long nan = 0, inf = 0;
  for (const auto& c : j["channels"]) {
    nan += c["nan"].get<long long>();
    inf += c["inf"].get<long long>();
  }
  j["nan"] = nan;
  j["inf"] = inf;
  *static_cast<std::string*>(json) = j.dump(2) + "\n";
  return 0;
}
