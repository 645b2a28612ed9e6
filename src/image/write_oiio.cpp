// PNG, TIFF and HDR through OpenImageIO's module (oiio_module.h, loaded on
// first use): 8-bit sRGB for a display-referred format (the tone curve
// applied, NaN written as 0 and counted), float channels for the others;
// the bytes go through the OutputFile.
#include <cmath>
#include <cstdint>

#include "base/color.h"
#include "base/errors.h"
#include "image/format_writers.h"
#include "image/oiio_module.h"

namespace pbrtfilm {

namespace {

// The module's writes, into the OutputFile (which records a failure).
int SinkWrite(void* ctx, const void* data, size_t n, unsigned long long offset) {
  auto& out = *static_cast<OutputFile*>(ctx);
  try {
    out.WriteAt(data, n, offset);
    return 0;
  } catch (const std::exception&) {
    return 1;
  }
}

// The metadata as the module takes it: "pbrtfilm:KEY" names and their values.
struct ModuleMetadata {
  std::vector<std::string> keys;
  std::vector<const char*> stringKeys, stringValues, floatKeys;
  std::vector<float> floatValues;
  explicit ModuleMetadata(const Metadata& md) {
    for (auto& kv : md.strings) keys.push_back("pbrtfilm:" + kv.first);
    for (auto& kv : md.floats) keys.push_back("pbrtfilm:" + kv.first);
    for (size_t i = 0; i < md.strings.size(); ++i) {
      stringKeys.push_back(keys[i].c_str());
      stringValues.push_back(md.strings[i].second.c_str());
    }
    for (size_t i = 0; i < md.floats.size(); ++i) {
      floatKeys.push_back(keys[md.strings.size() + i].c_str());
      floatValues.push_back(md.floats[i].second);
    }
  }
};

}  // namespace

void WriteOiioImage(OutputFile& out, ImageFormat fmt, const Image& img, const WriteOptions& opts, const Metadata& md,
                    const ExtraChannels& extra, WriteStats& st) {
  const FormatSpec& spec = SpecOf(fmt);
  const bool eightBit = spec.eightBit;
  std::vector<std::string> names = {"R", "G", "B"};
  if (spec.extraChannels)
    for (auto& e : extra) names.push_back(e.first);
  std::vector<float, DefaultInitAllocator<float>> floats;
  std::vector<uint8_t> bytes;
  if (eightBit) {
    bytes.resize(img.rgb.size());
    for (size_t i = 0; i < img.rgb.size(); ++i) {
      st.nanWritten += std::isnan(img.rgb[i]);
      bytes[i] = ToSRGB8(ApplyTonemap(opts.display.tonemap, img.rgb[i]));
    }
  } else {
    floats = InterleaveChannels(img, spec.extraChannels ? extra : ExtraChannels{});
  }
  std::vector<const char*> channelNames;
  for (auto& n : names) channelNames.push_back(n.c_str());
  const ModuleMetadata m(md);
  PbrtfilmOiioImage oi{};
  oi.width = img.Width();
  oi.height = img.Height();
  oi.x = img.dataWindow.pMin.x;
  oi.y = img.dataWindow.pMin.y;
  oi.fullWidth = img.fullResolution.x;
  oi.fullHeight = img.fullResolution.y;
  oi.channels = eightBit ? 3 : int(names.size());
  oi.channelNames = channelNames.data();
  oi.isUint8 = eightBit;
  oi.data = eightBit ? static_cast<const void*>(bytes.data()) : static_cast<const void*>(floats.data());
  oi.nStrings = int(m.stringKeys.size());
  oi.stringKeys = m.stringKeys.data();
  oi.stringValues = m.stringValues.data();
  oi.nFloats = int(m.floatKeys.size());
  oi.floatKeys = m.floatKeys.data();
  oi.floatValues = m.floatValues.data();
  PbrtfilmOiioSink sink{&out, &SinkWrite, out.Target().c_str()};
  char err[1024] = "";
  auto write = reinterpret_cast<PbrtfilmOiioWriteFn>(OiioSymbol("pbrtfilm_oiio_write", "output " + out.Target()));
  const int rc = write(FormatName(fmt), &sink, &oi, err, sizeof err);
  out.ThrowIfFailed();  // a failed write, with its OS reason
  if (rc != 0) throw InputError("output " + out.Target() + ": " + err);
}

}  // namespace pbrtfilm
