#include "image/display_transform.h"

#include <algorithm>
#include <cmath>

#include "base/errors.h"

namespace pbrtfilm {

float DisplayTransform::Factor() const { return exposure == 0 ? 1.f : float(std::exp2(double(exposure))); }

const char* TonemapName(Tonemap t) {
  switch (t) {
    case Tonemap::Reinhard: return "reinhard";
    case Tonemap::Aces: return "aces";
    default: return "clamp";
  }
}

Tonemap ParseTonemap(const std::string& name) {
  for (Tonemap t : {Tonemap::Clamp, Tonemap::Reinhard, Tonemap::Aces})
    if (name == TonemapName(t)) return t;
  throw UsageError("--tonemap: unknown curve \"" + name + "\", expected clamp, reinhard or aces");
}

float ApplyTonemap(Tonemap t, float v) {
  if (t == Tonemap::Clamp || std::isnan(v)) return v;
  const double x = std::max(0.0, double(v));
  if (std::isinf(x)) return 1.f;
  if (t == Tonemap::Reinhard) return float(x / (1.0 + x));
  // Narkowicz (2015): x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), clipped to [0, 1]
  const double y = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
  return float(std::min(1.0, std::max(0.0, y)));
}

void ScaleValues(float* v, size_t n, float factor) {
  if (factor == 1.f) return;
  for (size_t i = 0; i < n; ++i) v[i] *= factor;
}

}  // namespace pbrtfilm
