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
// in FilterParams, the default and the rule it must satisfy), and whether the
// continuous filter has negative lobes. The CLI, the metadata and stats, the
// merge checks, the memory estimate and the film read it from here: a sixth
// filter is a row here and its Evaluate1D / Evaluate1DExact cases.
struct FilterParamSpec {
  const char* name;              // "alpha", "B", "C", "tau"
  float FilterParams::*field;
  float defaultValue;
  bool positive;                 // must be > 0 (else: finite)
  const char* help;              // the CLI option's help
};
struct FilterSpec {
  FilterKind kind;
  const char* name;              // "box"
  const char* alias;             // another accepted name on the command line ("lanczos"), or nullptr
  float defaultRadius;           // pbrt-v3's, both axes
  std::vector<FilterParamSpec> params;
  bool negativeLobes;            // the continuous filter takes negative values
};
// Every filter, in the order of FilterKind.
const std::vector<FilterSpec>& AllFilters();
const FilterSpec& SpecOf(FilterKind k);
// The spec of the parameter `name` of filter k, or nullptr if it has none.
const FilterParamSpec* FindParam(FilterKind k, const std::string& name);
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
