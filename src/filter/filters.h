// pbrt-v3's five reconstruction filters (src/filters/*), with their defaults.
// Every filter is separable: Evaluate(p) = Evaluate1D(x, p.x) * Evaluate1D(y, p.y)
// in float, which is exactly the product pbrt-v3's Evaluate computes, so two
// 1D lookups reproduce the 2D table bit for bit.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "base/geometry.h"

namespace pbrtfilm {

enum class FilterKind { Box, Triangle, Gaussian, Mitchell, Sinc };

struct FilterParams {
  FilterKind kind = FilterKind::Box;
  Point2f radius = {0.5f, 0.5f};  // pbrt xwidth / ywidth
  float alpha = 2.f;              // gaussian
  float B = 1.f / 3.f, C = 1.f / 3.f;  // mitchell
  float tau = 3.f;                // sinc (Lanczos window)
};

// Each filter described in one place: its name, pbrt-v3's default radius,
// the parameters it has beyond the radius (the CLI option --NAME, the stats
// JSON key NAME, the image metadata key "filter_NAME", where the value lives
// in FilterParams, the default and the rule it must satisfy, its names in
// pbrt-v3 and pbrt-v4 scenes and the conversion of pbrt-v4's value), whether
// the continuous filter has negative lobes, its 1D function in float and
// double and its integral. The CLI, the metadata and stats, the merge checks,
// the scene reader, the memory estimate and the film read it from here: a
// sixth filter is a row here (and its functions in filters.cpp).
struct FilterParamSpec {
  const char* name;              // "alpha", "B", "C", "tau"
  float FilterParams::*field;
  float defaultValue;
  bool positive;                 // must be > 0 (else: finite)
  const char* help;              // the CLI option's help
  // The scene parameter ("float alpha") in pbrt-v3 and pbrt-v4 ("float sigma").
  const char* pbrtV3Name = nullptr;
  const char* pbrtV4Name = nullptr;
  // pbrt-v4's value to ours (AlphaFromSigma) and back, nullptr where pbrt-v4's
  // value is ours; a converted value must be positive and finite.
  float (*fromPbrtV4)(double) = nullptr;
  double (*toPbrtV4)(double) = nullptr;
  const char* pbrtV4Help = nullptr;  // the CLI option --PBRTV4NAME's help, where the names differ
};
struct FilterSpec {
  FilterKind kind;
  const char* name;              // "box", also its name in pbrt-v3 and pbrt-v4 scenes
  const char* alias;             // another accepted name on the command line ("lanczos"), or nullptr
  float defaultRadius;           // pbrt-v3's, both axes
  std::vector<FilterParamSpec> params;
  bool negativeLobes;            // the continuous filter takes negative values
  float pbrtV4DefaultRadius;     // pbrt-v4's default radius (where a scene gives none)
  // The 1D factor along `axis` (0 = x, 1 = y) at signed distance d (pixels):
  // `eval` in pbrt-v3's float arithmetic (Evaluate1D), `evalExact` the same
  // definition in double (Evaluate1DExact).
  float (*eval)(const FilterParams& f, int axis, float d);
  double (*evalExact)(const FilterParams& f, int axis, double d);
  // The integral of evalExact over [-radius, radius] along `axis`, in closed
  // form, or nullptr: FilterIntegral1D integrates numerically.
  double (*integral1D)(const FilterParams& f, int axis);
};
// Every filter, in the order of FilterKind.
const std::vector<FilterSpec>& AllFilters();
const FilterSpec& SpecOf(FilterKind k);
// The spec of the parameter `name` of filter k, or nullptr if it has none.
const FilterParamSpec* FindParam(FilterKind k, const std::string& name);
// The parameter of filter k that a pbrt-v3 (pbrtV4 false) or pbrt-v4 scene
// names `name` ("sigma": gaussian's alpha in pbrt-v4), or nullptr.
const FilterParamSpec* FindPbrtParam(FilterKind k, const std::string& name, bool pbrtV4);
// The parameter whose pbrt-v4 form (converted, a CLI option too) is named
// `name` (sigma: gaussian's alpha), or nullptr.
const FilterParamSpec* FindPbrtV4Form(const std::string& name);
// The names of every filter's parameters ("alpha", "B", "C", "tau"), once each.
std::vector<std::string> AllFilterParamNames();
// The CLI options of the parameters, "--alpha", "--sigma" (pbrt-v4's form of
// alpha, right after it), "--B", "--C", "--tau".
std::vector<std::string> FilterParamOptions();
// f's own parameters (those of its kind), name and value, in the spec's order.
std::vector<std::pair<std::string, float>> FilterParamValues(const FilterParams& f);

// The image metadata of a filter (the "filter" string aside): filter_xradius,
// filter_yradius and filter_NAME for each of its parameters.
std::vector<std::pair<std::string, float>> FilterMetadataFloats(const FilterParams& f);
// Every float key some filter stores, once each (partial films that are
// merged must agree on all of them).
std::vector<std::string> AllFilterMetadataKeys();
// A filter read back from its name and metadata floats (`find` returns the
// value of a key or nullptr; a missing key keeps the default).
FilterParams FilterFromMetadata(const std::string& name, const std::function<const float*(const std::string&)>& find);
// "mitchell radius 2 x 2 B 0.333 C 0.333": a one-line description.
std::string DescribeFilter(const FilterParams& f, const char* paramPrefix = "");

const char* FilterName(FilterKind k);
// Every filter's name in the spec's order, or sorted, joined by ", " ("box,
// triangle, gaussian, mitchell, sinc").
std::string FilterNameList(bool sorted);
// "OPTION applies to the gaussian filter, not GIVEN": the message for a
// parameter given to a filter without it (`param` by its spec name; the
// filters that have it, from the spec).
std::string ParamOfOtherFilters(const std::string& option, const std::string& param, const std::string& given);
// Parses a filter name ("box", ...); throws UsageError on an unknown one.
FilterKind ParseFilterKind(const std::string& name);
// pbrt-v3's defaults for that filter (radius and parameters).
FilterParams DefaultFilterParams(FilterKind k);
// The defaults a pbrt-v3 or pbrt-v4 scene implies (pbrt-v4's gaussian has radius 1.5).
FilterParams PbrtDefaultFilterParams(FilterKind k, bool pbrtV4);
// Throws UsageError if a radius or parameter is unusable (zero/negative radius, NaN...).
void ValidateFilterParams(const FilterParams& f);

// The names of the radii in pbrt-v3 scenes (xwidth, ywidth: pbrt-v3's
// "width" is the radius) and pbrt-v4 scenes (xradius, yradius).
extern const char* const kPbrtV3RadiusNames[2];
extern const char* const kPbrtV4RadiusNames[2];
// The scene parameter names only pbrt-v3 (pbrtV4 false: xwidth, ywidth, alpha)
// or only pbrt-v4 (true: xradius, yradius, sigma) has, radii first, once each.
std::vector<std::string> PbrtOnlyFilterNames(bool pbrtV4);

// pbrt-v4's gaussian takes its standard deviation sigma, pbrt-v3's the
// falloff alpha of exp(-alpha x^2); exp(-x^2 / (2 sigma^2)) is the same curve
// for alpha = 1 / (2 sigma^2), computed in double and rounded once to float.
// For sigma > 0 (and alpha > 0 in the inverse).
float AlphaFromSigma(double sigma);
double SigmaFromAlpha(double alpha);

// The 1D factor along one axis (0 = x, 1 = y) at signed distance d (pixels).
float Evaluate1D(const FilterParams& f, int axis, float d);
// The continuous filter in double at offset d (--filter-table exact): the
// same definitions with double arithmetic, exp and sin, d / radius for the
// Mitchell argument (pbrt-v3 multiplies by a float reciprocal).
double Evaluate1DExact(const FilterParams& f, int axis, double d);

// The integral of Evaluate1DExact over [-radius, radius] along `axis`: the
// spec's closed form, else Gauss-Legendre quadrature (FilterQuadrature1D).
double FilterIntegral1D(const FilterParams& f, int axis);
// The filter's integral over its support, the product of the two axes' (the
// filters are separable).
double FilterIntegral(const FilterParams& f);
// Composite Gauss-Legendre quadrature of Evaluate1DExact over [-r, r]: by
// symmetry twice [0, r], in 64 ceil(r / 4) equal panels (an even number, so
// the kinks at 0 and r/2 are panel ends; at least 16 per pixel, 8 per period
// of the sinc) of 20 points each: exact to rounding for smooth pieces.
double FilterQuadrature1D(const FilterParams& f, int axis);

// pbrt-v3 Filter::Evaluate(p).
inline float Evaluate(const FilterParams& f, Point2f p) {
  return Evaluate1D(f, 0, p.x) * Evaluate1D(f, 1, p.y);
}

}  // namespace pbrtfilm
