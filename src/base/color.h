// Colour conversions with pbrt-v3's float constants (spectrum.h 56-66) and the
// sRGB transfer curve (pbrt.h GammaCorrect). Matrices are applied in double
// to double accumulators; the coefficients are the float constants pbrt uses.
#pragma once
#include <cstdint>

namespace pbrtfilm {

enum class ColorSpace : uint32_t { RGB = 0, XYZ = 1 };
const char* ColorSpaceName(ColorSpace c);

// pbrt-v3 RGBToXYZ / XYZToRGB, evaluated left to right.
void RGBToXYZ(const double rgb[3], double xyz[3]);
void XYZToRGB(const double xyz[3], double rgb[3]);
// XYZ -> linear sRGB with pbrt-v3's 6-digit coefficients as decimals in double
// (not rounded to float first): an XYZ dump's single conversion.
void XYZToRGBExact(const double xyz[3], double rgb[3]);

// Luminance as pbrt-v3 RGBSpectrum::y() (float); for XYZ input it is Y itself.
inline float Luminance(const float L[3], ColorSpace c) {
  if (c == ColorSpace::XYZ) return L[1];
  return 0.212671f * L[0] + 0.715160f * L[1] + 0.072169f * L[2];
}

// The same weights in double, for double sums (statistics planes).
inline double Luminance(double c0, double c1, double c2, ColorSpace c) {
  if (c == ColorSpace::XYZ) return c1;
  return double(0.212671f) * c0 + double(0.715160f) * c1 + double(0.072169f) * c2;
}

// pbrt-v3 GammaCorrect (float).
float GammaCorrect(float v);
// pbrt-v3 TO_BYTE: Clamp(255 * GammaCorrect(v) + 0.5, 0, 255); NaN maps to 0.
uint8_t ToSRGB8(float v);

}  // namespace pbrtfilm
