#include "oiio_module.h"

#include <OpenImageIO/imageio.h>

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
