#include "filters.h"

#include <cmath>

#include "errors.h"

namespace pbrtfilm {

static constexpr float kPi = 3.14159265358979323846f;

const char* FilterName(FilterKind k) {
  switch (k) {
    case FilterKind::Box: return "box";
    case FilterKind::Triangle: return "triangle";
    case FilterKind::Gaussian: return "gaussian";
    case FilterKind::Mitchell: return "mitchell";
    case FilterKind::Sinc: return "sinc";
  }
  return "?";
}

FilterKind ParseFilterKind(const std::string& n) {
  for (FilterKind k : {FilterKind::Box, FilterKind::Triangle, FilterKind::Gaussian, FilterKind::Mitchell,
                       FilterKind::Sinc})
    if (n == FilterName(k)) return k;
  if (n == "lanczos") return FilterKind::Sinc;  // pbrt-v4's name for the same windowed sinc
  throw UsageError("unknown filter \"" + n + "\", expected box, triangle, gaussian, mitchell or sinc (lanczos)");
}

FilterParams DefaultFilterParams(FilterKind k) {
  FilterParams f;
  f.kind = k;
  float r = k == FilterKind::Box ? 0.5f : k == FilterKind::Sinc ? 4.f : 2.f;
  f.radius = {r, r};
  return f;
}

void ValidateFilterParams(const FilterParams& f) {
  for (float r : {f.radius.x, f.radius.y})
    if (!(r > 0.f) || !std::isfinite(r) || r > 1024.f)
      throw UsageError("filter radius " + std::to_string(r) + " is unusable, expected 0 < radius <= 1024");
  if (!std::isfinite(f.alpha) || !(f.alpha > 0.f))
    throw UsageError("gaussian alpha must be a finite number > 0");
  if (!std::isfinite(f.B) || !std::isfinite(f.C)) throw UsageError("mitchell B and C must be finite");
  if (!std::isfinite(f.tau) || !(f.tau > 0.f)) throw UsageError("sinc tau must be a finite number > 0");
}

namespace {

float Gaussian(float d, float alpha, float expv) { return std::max(0.f, std::exp(-alpha * d * d) - expv); }

float Mitchell1D(float x, float B, float C) {
  x = std::abs(2 * x);
  if (x > 1)
    return ((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x + (8 * B + 24 * C)) *
           (1.f / 6.f);
  return ((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x + (6 - 2 * B)) * (1.f / 6.f);
}

float Sinc(float x) {
  x = std::abs(x);
  if (x < 1e-5f) return 1;
  return std::sin(kPi * x) / (kPi * x);
}

float WindowedSinc(float x, float radius, float tau) {
  x = std::abs(x);
  if (x > radius) return 0;
  return Sinc(x) * Sinc(x / tau);
}

}  // namespace

float Evaluate1D(const FilterParams& f, int axis, float d) {
  const float r = axis == 0 ? f.radius.x : f.radius.y;
  switch (f.kind) {
    case FilterKind::Box: return 1.f;
    case FilterKind::Triangle: return std::max(0.f, r - std::abs(d));
    case FilterKind::Gaussian: return Gaussian(d, f.alpha, std::exp(-f.alpha * r * r));
    case FilterKind::Mitchell: return Mitchell1D(d * (1 / r), f.B, f.C);
    case FilterKind::Sinc: return WindowedSinc(d, r, f.tau);
  }
  return 0.f;
}

}  // namespace pbrtfilm

namespace pbrtfilm {

double Evaluate1DExact(const FilterParams& f, int axis, double d) {
  const double r = axis == 0 ? double(f.radius.x) : double(f.radius.y);
  const double ad = std::abs(d);
  switch (f.kind) {
    case FilterKind::Box: return 1.0;
    case FilterKind::Triangle: return std::max(0.0, r - ad);
    case FilterKind::Gaussian: {
      const double a = double(f.alpha);
      return std::max(0.0, std::exp(-a * d * d) - std::exp(-a * r * r));
    }
    case FilterKind::Mitchell: {
      const double x = std::abs(2 * d / r), B = double(f.B), C = double(f.C);
      if (x > 1)
        return ((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x + (8 * B + 24 * C)) / 6;
      return ((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x + (6 - 2 * B)) / 6;
    }
    case FilterKind::Sinc: {
      if (ad > r) return 0.0;
      const double pi = 3.14159265358979323846;
      auto sinc = [&](double x) { return x == 0 ? 1.0 : std::sin(pi * x) / (pi * x); };
      return sinc(ad) * sinc(ad / double(f.tau));
    }
  }
  return 0.0;
}

}  // namespace pbrtfilm
