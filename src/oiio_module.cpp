#include "oiio_module.h"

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

extern "C" __attribute__((visibility("default"))) int pbrtfilm_oiio_compare(const char* a, const char* b,
                                                                            const PbrtfilmOiioCompareRequest* req,
                                                                            PbrtfilmOiioCompare* out, char* err,
                                                                            size_t errLen) {
  namespace OIIO = OIIO_NAMESPACE;
  auto fail = [&](const std::string& m, int code = 1) {
    std::snprintf(err, errLen, "%s", m.c_str());
    return code;
  };
  OIIO::ImageBuf A(a), B(b);
  if (!A.init_spec(a, 0, 0)) return fail(std::string(a) + ": " + A.geterror());
  if (!B.init_spec(b, 0, 0)) return fail(std::string(b) + ": " + B.geterror());
  for (const char* name : {a, b}) {
    const OIIO::ImageBuf& im = name == a ? A : B;
    if (!im.spec().get_string_attribute("pbrtfilm:partial").empty())
      return fail(std::string(name) + " is a partial film (raw accumulators, not an image): develop it first with "
                  "'pbrtfilm merge " + name + " -o image.exr' and compare that", 2);
  }
  {
    // Both images as float, and the union of their data windows twice (3 channels) and the diff.
    const OIIO::ROI u = OIIO::roi_union(A.roi(), B.roi());
    const double need = 4.0 * (double(A.spec().image_pixels()) * A.spec().nchannels +
                               double(B.spec().image_pixels()) * B.spec().nchannels + 9.0 * double(u.npixels()));
    if (need > double(req->maxBytes))
      return fail("comparing " + std::string(a) + " and " + std::string(b) + " needs " +
                  std::to_string((unsigned long long)(need / 1048576)) + " MiB, more than the " +
                  std::to_string(req->maxBytes >> 20) + " MiB this process may use");
  }
  if (!A.read(0, 0, true, OIIO::TypeDesc::FLOAT)) return fail(std::string(a) + ": " + A.geterror());
  if (!B.read(0, 0, true, OIIO::TypeDesc::FLOAT)) return fail(std::string(b) + ": " + B.geterror());
  const OIIO::ImageSpec &sa = A.spec(), &sb = B.spec();
  if (sa.full_width != sb.full_width || sa.full_height != sb.full_height || sa.full_x != sb.full_x ||
      sa.full_y != sb.full_y)
    return fail("display windows differ: " + std::to_string(sa.full_width) + " x " + std::to_string(sa.full_height) +
                " vs " + std::to_string(sb.full_width) + " x " + std::to_string(sb.full_height));
  const int nch = std::min(3, std::min(sa.nchannels, sb.nchannels));
  if (sa.nchannels < 3 || sb.nchannels < 3) return fail("both images need at least 3 channels (RGB)");
  OIIO::ROI roi = OIIO::roi_union(A.roi(), B.roi());
  roi.chbegin = 0;
  roi.chend = nch;
  // Pixels outside an image's data window read as 0 (get_pixels over the union).
  std::vector<float> pa(roi.npixels() * size_t(nch)), pb(pa.size());
  if (!A.get_pixels(roi, OIIO::TypeDesc::FLOAT, pa.data()) || !B.get_pixels(roi, OIIO::TypeDesc::FLOAT, pb.data()))
    return fail("cannot read pixels: " + A.geterror() + B.geterror());
  auto* diff = static_cast<std::vector<float>*>(req->diff);
  if (diff) diff->assign(pa.size(), 0.f);
  // The metrics are over values finite in both images; non-finite values are
  // counted per class, and a non-finite value in A that B does not have (same
  // class at the same place) is a mismatch, which fails every threshold.
  // (ImageBufAlgo::compare has no such classes, so the sums are kept here.)
  double sumAbs = 0, sumSq = 0, rel = 0, maxAbs = 0;
  long long finite = 0, nanA = 0, infA = 0, nanB = 0, infB = 0, mismatch = 0, over[2] = {0, 0};
  size_t maxAt = 0;
  double pixelMax = 0;  // the largest |A-B| of the current pixel (a mismatch counts as infinite)
  for (size_t i = 0; i < pa.size(); ++i) {
    const float x = pa[i], y = pb[i];
    const bool fx = std::isfinite(x), fy = std::isfinite(y);
    nanA += std::isnan(x);
    infA += std::isinf(x);
    nanB += std::isnan(y);
    infB += std::isinf(y);
    if (!fx || !fy) {
      const bool same = (std::isnan(x) && std::isnan(y)) || (std::isinf(x) && std::isinf(y) && x == y);
      mismatch += !same;
      if (!same) pixelMax = std::numeric_limits<double>::infinity();
      if (diff && !same) (*diff)[i] = std::numeric_limits<float>::infinity();
    } else {
      const double d = std::abs(double(x) - double(y));
      ++finite;
      sumAbs += d;
      sumSq += d * d;
      rel += d * d / (double(y) * double(y) + req->relEps);
      pixelMax = std::max(pixelMax, d);
      if (diff) (*diff)[i] = float(d * req->diffScale);
      if (d > maxAbs) {
        maxAbs = d;
        maxAt = i;
      }
    }
    if (i % size_t(nch) == size_t(nch) - 1) {  // the pixel's last channel
      for (int t = 0; t < 2; ++t) over[t] += req->thresholds[t] >= 0 && pixelMax > req->thresholds[t];
      pixelMax = 0;
    }
  }
  const size_t px = maxAt / size_t(nch);
  out->meanAbs = finite ? sumAbs / double(finite) : 0;
  out->rmse = finite ? std::sqrt(sumSq / double(finite)) : 0;
  out->psnr = out->rmse > 0 ? 20 * std::log10(req->psnrPeak / out->rmse) : std::numeric_limits<double>::infinity();
  out->maxAbs = maxAbs;
  out->relMse = finite ? rel / double(finite) : 0;
  out->maxX = roi.xbegin + int(px % size_t(roi.width()));
  out->maxY = roi.ybegin + int(px / size_t(roi.width()));
  out->maxC = int(maxAt % size_t(nch));
  out->values = (long long)pa.size();
  out->pixels = (long long)roi.npixels();
  out->nanA = nanA;
  out->infA = infA;
  out->nanB = nanB;
  out->infB = infB;
  out->nonfiniteMismatch = mismatch;
  out->over[0] = over[0];
  out->over[1] = over[1];
  out->fullWidth = sa.full_width;
  out->fullHeight = sa.full_height;
  out->channels = nch;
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
