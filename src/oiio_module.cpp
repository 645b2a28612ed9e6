#include "oiio_module.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

extern "C" __attribute__((visibility("default"))) int pbrtfilm_oiio_write(const char* format, const char* path,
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
  for (int i = 0; i < img->nStrings; ++i) spec.attribute(img->stringKeys[i], img->stringValues[i]);
  for (int i = 0; i < img->nFloats; ++i) spec.attribute(img->floatKeys[i], img->floatValues[i]);
  auto out = OIIO::ImageOutput::create(format);
  if (!out) return fail(std::string("OpenImageIO has no ") + format + " writer");
  if (!out->open(path, spec)) return fail("cannot create: " + out->geterror());
  bool ok = out->write_image(type, img->data);
  ok = out->close() && ok;
  if (!ok) return fail("write failed: " + out->geterror());
  return 0;
}

extern "C" __attribute__((visibility("default"))) int pbrtfilm_oiio_compare(const char* a, const char* b, double relEps,
                                                                            PbrtfilmOiioCompare* out, char* err,
                                                                            size_t errLen) {
  namespace OIIO = OIIO_NAMESPACE;
  auto fail = [&](const std::string& m) {
    std::snprintf(err, errLen, "%s", m.c_str());
    return 1;
  };
  OIIO::ImageBuf A(a), B(b);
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
  OIIO::ImageBufAlgo::CompareResults cr = OIIO::ImageBufAlgo::compare(A, B, 1e30f, 1e30f, roi);
  if (cr.error) return fail("compare failed: " + A.geterror() + B.geterror());
  // relative MSE: mean of (a - b)^2 / (b^2 + eps), b the reference (second image)
  std::vector<float> pa(roi.npixels() * size_t(nch)), pb(pa.size());
  A.get_pixels(roi, OIIO::TypeDesc::FLOAT, pa.data());
  B.get_pixels(roi, OIIO::TypeDesc::FLOAT, pb.data());
  double rel = 0;
  for (size_t i = 0; i < pa.size(); ++i) {
    const double d = double(pa[i]) - double(pb[i]);
    rel += d * d / (double(pb[i]) * double(pb[i]) + relEps);
  }
  out->meanAbs = cr.meanerror;
  out->rmse = cr.rms_error;
  out->psnr = cr.PSNR;
  out->maxAbs = cr.maxerror;
  out->relMse = pa.empty() ? 0 : rel / double(pa.size());
  out->maxX = cr.maxx;
  out->maxY = cr.maxy;
  out->maxC = cr.maxc;
  out->values = (long long)pa.size();
  out->fullWidth = sa.full_width;
  out->fullHeight = sa.full_height;
  out->channels = nch;
  out->sameDataWindow = A.roi() == B.roi();
  return 0;
}
