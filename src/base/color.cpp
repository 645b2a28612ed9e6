#include "base/color.h"

#include <algorithm>
#include <cmath>

namespace pbrtfilm {

const char* ColorSpaceName(ColorSpace c) { return c == ColorSpace::XYZ ? "xyz" : "rgb"; }

void RGBToXYZ(const double c[3], double x[3]) {
  x[0] = double(0.412453f) * c[0] + double(0.357580f) * c[1] + double(0.180423f) * c[2];
  x[1] = double(0.212671f) * c[0] + double(0.715160f) * c[1] + double(0.072169f) * c[2];
  x[2] = double(0.019334f) * c[0] + double(0.119193f) * c[1] + double(0.950227f) * c[2];
}

void XYZToRGB(const double x[3], double c[3]) {
  c[0] = double(3.240479f) * x[0] - double(1.537150f) * x[1] - double(0.498535f) * x[2];
  c[1] = double(-0.969256f) * x[0] + double(1.875991f) * x[1] + double(0.041556f) * x[2];
  c[2] = double(0.055648f) * x[0] - double(0.204043f) * x[1] + double(1.057311f) * x[2];
}

void XYZToRGBExact(const double x[3], double c[3]) {
  c[0] = 3.240479 * x[0] - 1.537150 * x[1] - 0.498535 * x[2];
  c[1] = -0.969256 * x[0] + 1.875991 * x[1] + 0.041556 * x[2];
  c[2] = 0.055648 * x[0] - 0.204043 * x[1] + 1.057311 * x[2];
}

float GammaCorrect(float v) {
  if (v <= 0.0031308f) return 12.92f * v;
  return 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
}

uint8_t ToSRGB8(float v) {
  if (std::isnan(v)) return 0;
  float b = 255.f * GammaCorrect(v) + 0.5f;
  b = std::min(255.f, std::max(0.f, b));
  return static_cast<uint8_t>(b);
}

}  // namespace pbrtfilm
