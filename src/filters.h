// pbrt-v3's five reconstruction filters (src/filters/*), with their defaults.
// Every filter is separable: Evaluate(p) = Evaluate1D(x, p.x) * Evaluate1D(y, p.y)
// in float, which is exactly the product pbrt-v3's Evaluate computes, so two
// 1D lookups reproduce the 2D table bit for bit.
#pragma once
#include <string>

#include "geometry.h"

namespace pbrtfilm {

enum class FilterKind { Box, Triangle, Gaussian, Mitchell, Sinc };

struct FilterParams {
  FilterKind kind = FilterKind::Box;
  Point2f radius = {0.5f, 0.5f};  // pbrt xwidth / ywidth
  float alpha = 2.f;              // gaussian
  float B = 1.f / 3.f, C = 1.f / 3.f;  // mitchell
  float tau = 3.f;                // sinc (Lanczos window)
};

const char* FilterName(FilterKind k);
// Parses a filter name ("box", ...); throws UsageError on an unknown one.
FilterKind ParseFilterKind(const std::string& name);
// pbrt-v3's defaults for that filter (radius and parameters).
FilterParams DefaultFilterParams(FilterKind k);
// Throws UsageError if a radius or parameter is unusable (zero/negative radius, NaN...).
void ValidateFilterParams(const FilterParams& f);

// The 1D factor along one axis (0 = x, 1 = y) at signed distance d (pixels).
float Evaluate1D(const FilterParams& f, int axis, float d);
// The continuous filter in double at offset d (--filter-table exact): the
// same functions with double arithmetic, exp and sin, d / radius for the
// Mitchell argument (pbrt-v3 multiplies by a float reciprocal).
double Evaluate1DExact(const FilterParams& f, int axis, double d);

// pbrt-v3 Filter::Evaluate(p).
inline float Evaluate(const FilterParams& f, Point2f p) {
  return Evaluate1D(f, 0, p.x) * Evaluate1D(f, 1, p.y);
}

}  // namespace pbrtfilm
