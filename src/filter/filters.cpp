#include "filter/filters.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "base/errors.h"

namespace pbrtfilm {

static constexpr float kPi = 3.14159265358979323846f;

const std::vector<FilterSpec>& AllFilters() {
  static const std::vector<FilterSpec> kFilters = {
      {FilterKind::Box, "box", nullptr, 0.5f, {}, false},
      {FilterKind::Triangle, "triangle", nullptr, 2.f, {}, false},
      {FilterKind::Gaussian, "gaussian", nullptr, 2.f,
       {{"alpha", &FilterParams::alpha, 2.f, true, "Gaussian falloff (default 2)"}}, false},
      {FilterKind::Mitchell, "mitchell", nullptr, 2.f,
       {{"B", &FilterParams::B, 1.f / 3.f, false, "Mitchell B (default 1/3)"},
        {"C", &FilterParams::C, 1.f / 3.f, false, "Mitchell C (default 1/3)"}},
       true},
      {FilterKind::Sinc, "sinc", "lanczos", 4.f,
       {{"tau", &FilterParams::tau, 3.f, true, "Lanczos sinc window tau (default 3)"}}, true},
  };
  return kFilters;
}

const FilterSpec& SpecOf(FilterKind k) {
  for (const FilterSpec& s : AllFilters())
    if (s.kind == k) return s;
  throw std::logic_error("filter kind without a spec");
}

const FilterParamSpec* FindParam(FilterKind k, const std::string& name) {
  for (const FilterParamSpec& p : SpecOf(k).params)
    if (name == p.name) return &p;
  return nullptr;
}

std::vector<std::string> AllFilterParamNames() {
  std::vector<std::string> names;
  for (const FilterSpec& s : AllFilters())
    for (const FilterParamSpec& p : s.params)
      if (std::find(names.begin(), names.end(), p.name) == names.end()) names.push_back(p.name);
  return names;
}

std::vector<std::string> FilterParamOptions() {
  std::vector<std::string> o;
  for (const std::string& n : AllFilterParamNames()) {
    o.push_back("--" + n);
    if (n == "alpha") o.push_back("--sigma");
  }
  return o;
}

std::vector<std::pair<std::string, float>> FilterParamValues(const FilterParams& f) {
  std::vector<std::pair<std::string, float>> v;
  for (const FilterParamSpec& p : SpecOf(f.kind).params) v.push_back({p.name, f.*p.field});
  return v;
}

std::vector<std::pair<std::string, float>> FilterMetadataFloats(const FilterParams& f) {
  std::vector<std::pair<std::string, float>> v = {{"filter_xradius", f.radius.x}, {"filter_yradius", f.radius.y}};
  for (auto& [name, value] : FilterParamValues(f)) v.push_back({"filter_" + name, value});
  return v;
}

std::vector<std::string> AllFilterMetadataKeys() {
  std::vector<std::string> keys = {"filter_xradius", "filter_yradius"};
  for (const std::string& n : AllFilterParamNames()) keys.push_back("filter_" + n);
  return keys;
}

FilterParams FilterFromMetadata(const std::string& name, const std::function<const float*(const std::string&)>& find) {
  FilterParams f = DefaultFilterParams(ParseFilterKind(name));
  if (const float* v = find("filter_xradius")) f.radius.x = *v;
  if (const float* v = find("filter_yradius")) f.radius.y = *v;
  for (const FilterParamSpec& p : SpecOf(f.kind).params)
    if (const float* v = find(std::string("filter_") + p.name)) f.*p.field = *v;
  return f;
}

std::string DescribeFilter(const FilterParams& f, const char* paramPrefix) {
  std::ostringstream d;
  d << FilterName(f.kind) << " radius " << f.radius.x << " x " << f.radius.y;
  for (auto& [name, value] : FilterParamValues(f)) d << " " << paramPrefix << name << " " << value;
  return d.str();
}

const char* FilterName(FilterKind k) { return SpecOf(k).name; }

FilterKind ParseFilterKind(const std::string& n) {
  std::string names;
  for (const FilterSpec& s : AllFilters()) {
    if (n == s.name || (s.alias && n == s.alias)) return s.kind;
    names += std::string(names.empty() ? "" : &s == &AllFilters().back() ? " or " : ", ") + s.name +
             (s.alias ? std::string(" (") + s.alias + ")" : "");
  }
  throw UsageError("unknown filter \"" + n + "\", expected " + names);
}

FilterParams DefaultFilterParams(FilterKind k) {
  FilterParams f;
  f.kind = k;
  const FilterSpec& s = SpecOf(k);
  f.radius = {s.defaultRadius, s.defaultRadius};
  for (const FilterParamSpec& p : s.params) f.*p.field = p.defaultValue;
  return f;
}

void ValidateFilterParams(const FilterParams& f) {
  for (float r : {f.radius.x, f.radius.y})
    if (!(r > 0.f) || !std::isfinite(r) || r > 1024.f)
      throw UsageError("filter radius " + FloatText(r) + " is unusable, expected 0 < radius <= 1024");
  const FilterSpec& s = SpecOf(f.kind);
  // "gaussian alpha must be a finite number > 0", "mitchell B and C must be finite"
  std::string finite;
  for (const FilterParamSpec& p : s.params)
    if (!p.positive) finite += std::string(finite.empty() ? "" : " and ") + p.name;
  for (const FilterParamSpec& p : s.params) {
    const float v = f.*p.field;
    if (!std::isfinite(v) || (p.positive && !(v > 0.f)))
      throw UsageError(std::string(s.name) + " " + (p.positive ? std::string(p.name) + " must be a finite number > 0"
                                                               : finite + " must be finite"));
  }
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
