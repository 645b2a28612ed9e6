// --exposure and --tonemap: what a developed image goes through before it is
// encoded. Exposure (a factor 2^stops) applies to every format; the tone curve
// only to display-referred (8-bit sRGB) outputs, where values above 1 would
// otherwise be clipped. Both are recorded in the output's metadata
// (pbrtfilm:exposure, pbrtfilm:tonemap) when given.
#pragma once
#include <cstddef>
#include <string>

namespace pbrtfilm {

enum class Tonemap {
  Clamp,     // today's behaviour and the default: values above 1 are clipped by the encoding
  Reinhard,  // x / (1 + x), per channel
  Aces       // Narkowicz's fit of the ACES filmic curve, per channel
};

struct DisplayTransform {
  float exposure = 0;                 // stops: values are multiplied by 2^exposure
  Tonemap tonemap = Tonemap::Clamp;
  bool exposureGiven = false, tonemapGiven = false;  // recorded in the metadata only when given
  bool Given() const { return exposureGiven || tonemapGiven; }
  // The factor 2^exposure (exactly 1 for 0 stops).
  float Factor() const;
};

// "clamp", "reinhard", "aces"; ParseTonemap throws UsageError for anything else.
const char* TonemapName(Tonemap t);
Tonemap ParseTonemap(const std::string& name);
// The tone curve of one channel value (linear in, linear in [0, 1] out for
// the smooth curves; Clamp returns v unchanged). NaN stays NaN.
float ApplyTonemap(Tonemap t, float v);
// v[i] *= factor for n values (nothing when factor is 1).
void ScaleValues(float* v, size_t n, float factor);

}  // namespace pbrtfilm
