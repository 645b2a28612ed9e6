#include "filter/filters.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "base/errors.h"
#include "base/gauss_legendre.h"

namespace pbrtfilm {

namespace {

// One definition of each filter's 1D function, for T = float (pbrt-v3's
// arithmetic, bit for bit: Evaluate1D) and T = double (Evaluate1DExact). The
// two differ on purpose only where Arith<T> says.
template <typename T>
struct Arith;
template <>
struct Arith<float> {
  static constexpr float kPi = 3.14159265358979323846f;
  // pbrt-v3's MitchellFilter: |2 x| for x = d * invRadius (a float reciprocal),
  // the polynomial times (1.f / 6.f)
  static float MitchellArg(float d, float r) { return std::abs(2 * (d * (1 / r))); }
  static float Sixth(float v) { return v * (1.f / 6.f); }
  // pbrt-v3's Sinc: 1 below 1e-5
  static bool SincIsOne(float x) { return x < 1e-5f; }
};
template <>
struct Arith<double> {
  static constexpr double kPi = 3.14159265358979323846;
  static double MitchellArg(double d, double r) { return std::abs(2 * d / r); }
  static double Sixth(double v) { return v / 6; }
  static bool SincIsOne(double x) { return x == 0; }
};
static_assert(float(Arith<double>::kPi) == Arith<float>::kPi, "one pi");

template <typename T>
T Radius(const FilterParams& f, int axis) {
  return T(axis == 0 ? f.radius.x : f.radius.y);
}
double Radius(const FilterParams& f, int axis) { return Radius<double>(f, axis); }

// pbrt-v3's BoxFilter: 1 over [-r, r].
struct Box {
  template <typename T>
  static T Eval(const FilterParams&, int, T) {
    return 1;
  }
  static double Integral(const FilterParams& f, int axis) { return 2 * Radius(f, axis); }
};

// pbrt-v3's TriangleFilter: max(0, r - |d|), integral r^2.
struct Triangle {
  template <typename T>
  static T Eval(const FilterParams& f, int axis, T d) {
    return std::max(T(0), Radius<T>(f, axis) - std::abs(d));
  }
  static double Integral(const FilterParams& f, int axis) { return Radius(f, axis) * Radius(f, axis); }
};

// pbrt-v3's GaussianFilter: exp(-alpha d^2) - exp(-alpha r^2), at least 0.
struct Gaussian {
  template <typename T>
  static T Eval(const FilterParams& f, int axis, T d) {
    const T a = T(f.alpha), r = Radius<T>(f, axis);
    return std::max(T(0), std::exp(-a * d * d) - std::exp(-a * r * r));
  }
  // the integral of exp(-a d^2) over [-r, r] is sqrt(pi / a) erf(sqrt(a) r)
  static double Integral(const FilterParams& f, int axis) {
    const double a = double(f.alpha), r = Radius(f, axis);
    return std::sqrt(Arith<double>::kPi / a) * std::erf(std::sqrt(a) * r) - 2 * r * std::exp(-a * r * r);
  }
};

// pbrt-v3's MitchellFilter: the Mitchell-Netravali cubic k(x) at x = |2 d / r|
// (pieces on [0, 1] and [1, 2]).
struct Mitchell {
  template <typename T>
  static T Eval(const FilterParams& f, int axis, T d) {
    using A = Arith<T>;
    const T x = A::MitchellArg(d, Radius<T>(f, axis)), B = T(f.B), C = T(f.C);
    if (x > 1)
      return A::Sixth((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x + (8 * B + 24 * C));
    return A::Sixth((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x + (6 - 2 * B));
  }
  // d = x r / 2: the integral is r times that of k over [0, 2], the
  // polynomials' antiderivatives at 1 and 2 (both pieces of [0, 2]):
  // (3 - B / 4 + C / 2) / 6 + (B / 4 - C / 2) / 6, which is 1/2 for every B, C.
  static double Integral(const FilterParams& f, int axis) {
    const double B = double(f.B), C = double(f.C);
    const double inner = ((12 - 9 * B - 6 * C) / 4 + (-18 + 12 * B + 6 * C) / 3 + (6 - 2 * B)) / 6;
    const double outer =
        ((-B - 6 * C) * 15 / 4 + (6 * B + 30 * C) * 7 / 3 + (-12 * B - 48 * C) * 3 / 2 + (8 * B + 24 * C)) / 6;
    return Radius(f, axis) * (inner + outer);
  }
};

// pbrt-v3's LanczosSincFilter: sinc(d) sinc(d / tau) on [-r, r]; its
// integral has no closed form (FilterQuadrature1D).
struct Sinc {
  template <typename T>
  static T SincOf(T x) {
    x = std::abs(x);
    if (Arith<T>::SincIsOne(x)) return 1;
    return std::sin(Arith<T>::kPi * x) / (Arith<T>::kPi * x);
  }
  template <typename T>
  static T Eval(const FilterParams& f, int axis, T d) {
    const T x = std::abs(d);
    if (x > Radius<T>(f, axis)) return 0;
    return SincOf(x) * SincOf(x / T(f.tau));
  }
};

}  // namespace

const char* const kPbrtV3RadiusNames[2] = {"xwidth", "ywidth"};
const char* const kPbrtV4RadiusNames[2] = {"xradius", "yradius"};

float AlphaFromSigma(double sigma) { return float(1.0 / (2.0 * sigma * sigma)); }
double SigmaFromAlpha(double alpha) { return std::sqrt(1.0 / (2.0 * alpha)); }

const std::vector<FilterSpec>& AllFilters() {
  static const std::vector<FilterSpec> kFilters = {
      {FilterKind::Box, "box", nullptr, 0.5f, {}, false, 0.5f, &Box::Eval<float>, &Box::Eval<double>, &Box::Integral},
      {FilterKind::Triangle, "triangle", nullptr, 2.f, {}, false, 2.f, &Triangle::Eval<float>, &Triangle::Eval<double>,
       &Triangle::Integral},
      {FilterKind::Gaussian, "gaussian", nullptr, 2.f,
       {{"alpha", &FilterParams::alpha, 2.f, true, "Gaussian falloff (default 2)", "alpha", "sigma", &AlphaFromSigma,
         &SigmaFromAlpha, "Gaussian standard deviation, pbrt-v4's parameter: alpha = 1 / (2 sigma^2)"}},
       false, 1.5f, &Gaussian::Eval<float>, &Gaussian::Eval<double>, &Gaussian::Integral},  // pbrt-v4: sigma 0.5 = alpha 2
      {FilterKind::Mitchell, "mitchell", nullptr, 2.f,
       {{"B", &FilterParams::B, 1.f / 3.f, false, "Mitchell B (default 1/3)", "B", "B"},
        {"C", &FilterParams::C, 1.f / 3.f, false, "Mitchell C (default 1/3)", "C", "C"}},
       true, 2.f, &Mitchell::Eval<float>, &Mitchell::Eval<double>, &Mitchell::Integral},
      {FilterKind::Sinc, "sinc", "lanczos", 4.f,
       {{"tau", &FilterParams::tau, 3.f, true, "Lanczos sinc window tau (default 3)", "tau", "tau"}}, true, 4.f,
       &Sinc::Eval<float>, &Sinc::Eval<double>, nullptr},
  };
  return kFilters;
}

const FilterSpec& SpecOf(FilterKind k) {
  const std::vector<FilterSpec>& all = AllFilters();  // in the order of FilterKind
  const size_t i = size_t(k);
  if (i >= all.size() || all[i].kind != k) throw std::logic_error("filter kind without a spec");
  return all[i];
}

const FilterParamSpec* FindParam(FilterKind k, const std::string& name) {
  for (const FilterParamSpec& p : SpecOf(k).params)
    if (name == p.name) return &p;
  return nullptr;
}

const FilterParamSpec* FindPbrtParam(FilterKind k, const std::string& name, bool pbrtV4) {
  for (const FilterParamSpec& p : SpecOf(k).params)
    if (name == (pbrtV4 ? p.pbrtV4Name : p.pbrtV3Name)) return &p;
  return nullptr;
}

const FilterParamSpec* FindPbrtV4Form(const std::string& name) {
  for (const FilterSpec& s : AllFilters())
    for (const FilterParamSpec& p : s.params)
      if (p.fromPbrtV4 && name == p.pbrtV4Name) return &p;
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
    for (const FilterSpec& s : AllFilters())  // pbrt-v4's form of a parameter, right after it: --sigma
      for (const FilterParamSpec& p : s.params)
        if (n == p.name && p.fromPbrtV4 &&
            std::find(o.begin(), o.end(), std::string("--") + p.pbrtV4Name) == o.end())
          o.push_back(std::string("--") + p.pbrtV4Name);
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

std::string ParamOfOtherFilters(const std::string& option, const std::string& param, const std::string& given) {
  std::string owners;
  for (const FilterSpec& spec : AllFilters())
    if (FindParam(spec.kind, param)) owners += std::string(owners.empty() ? "" : " or ") + spec.name;
  return option + " applies to the " + owners + " filter, not " + given;
}

std::string FilterNameList(bool sorted) {
  std::vector<std::string> names;
  for (const FilterSpec& s : AllFilters()) names.push_back(s.name);
  if (sorted) std::sort(names.begin(), names.end());
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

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

FilterParams PbrtDefaultFilterParams(FilterKind k, bool pbrtV4) {
  FilterParams f = DefaultFilterParams(k);
  if (pbrtV4) f.radius = {SpecOf(k).pbrtV4DefaultRadius, SpecOf(k).pbrtV4DefaultRadius};
  return f;
}

std::vector<std::string> PbrtOnlyFilterNames(bool pbrtV4) {
  const char* const* radii = pbrtV4 ? kPbrtV4RadiusNames : kPbrtV3RadiusNames;
  std::vector<std::string> names(radii, radii + 2);
  for (const FilterSpec& s : AllFilters())
    for (const FilterParamSpec& p : s.params) {
      const std::string mine = pbrtV4 ? p.pbrtV4Name : p.pbrtV3Name, other = pbrtV4 ? p.pbrtV3Name : p.pbrtV4Name;
      if (mine != other && std::find(names.begin(), names.end(), mine) == names.end()) names.push_back(mine);
    }
  return names;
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

// The film's exact tables call these per pixel of a sample's footprint: the
// row by index (AllFilters is in the order of FilterKind; a test checks it).
float Evaluate1D(const FilterParams& f, int axis, float d) { return AllFilters()[size_t(f.kind)].eval(f, axis, d); }

double Evaluate1DExact(const FilterParams& f, int axis, double d) {
  return AllFilters()[size_t(f.kind)].evalExact(f, axis, d);
}

double FilterQuadrature1D(const FilterParams& f, int axis) {
  static const GaussLegendre gl(20);
  const double r = Radius(f, axis);
  const int panels = 64 * int(std::ceil(r / 4));
  const double h = r / panels;
  double sum = 0;
  for (int i = 0; i < panels; ++i) {
    const double m = (i + 0.5) * h;
    for (size_t k = 0; k < gl.x.size(); ++k) sum += gl.w[k] * Evaluate1DExact(f, axis, m + 0.5 * h * gl.x[k]);
  }
  return sum * h;  // 2 (halves) x h / 2 (panel's Jacobian)
}

double FilterIntegral1D(const FilterParams& f, int axis) {
  const FilterSpec& s = SpecOf(f.kind);
  return s.integral1D ? s.integral1D(f, axis) : FilterQuadrature1D(f, axis);
}

double FilterIntegral(const FilterParams& f) { return FilterIntegral1D(f, 0) * FilterIntegral1D(f, 1); }

}  // namespace pbrtfilm
