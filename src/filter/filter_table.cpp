#include "filter/filter_table.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "base/errors.h"

namespace pbrtfilm {

FilterTable FilterTable::Make(const FilterParams& f, int size) {
  ValidateFilterParams(f);
  if (size < 0 || size > 65536) throw UsageError("filter table size must be 1..65536 or exact");
  FilterTable t;
  t.filter = f;
  t.size = size;
  t.invRadius = {1 / f.radius.x, 1 / f.radius.y};
  if (size > 0) {
    t.tx.resize(size_t(size));
    t.ty.resize(size_t(size));
    for (int i = 0; i < size; ++i) {
      // pbrt-v3: (x + 0.5f) * filter->radius.x / filterTableWidth, multiply first.
      t.tx[size_t(i)] = Evaluate1D(f, 0, (float(i) + 0.5f) * f.radius.x / float(size));
      t.ty[size_t(i)] = Evaluate1D(f, 1, (float(i) + 0.5f) * f.radius.y / float(size));
    }
  }
  return t;
}

namespace {

std::string Params(const FilterParams& f) {
  std::ostringstream s;
  s << FilterName(f.kind) << " filter (radius " << f.radius.x << " x " << f.radius.y;
  for (auto& [name, value] : FilterParamValues(f)) s << ", --" << name << " " << value;
  s << ")";
  return s.str();
}

}  // namespace

void ValidateFilterTable(const FilterParams& f, int tableSize) {
  ValidateFilterParams(f);
  // The weights the film will use: the table's bins, or (exact) the filter at
  // many offsets across its support.
  const int n = tableSize > 0 ? tableSize : 257;
  float maxAbs[2] = {0, 0};
  for (int axis = 0; axis < 2; ++axis) {
    const float r = axis == 0 ? f.radius.x : f.radius.y;
    bool any = false;
    for (int i = 0; i < n; ++i) {
      const float d = tableSize > 0 ? (float(i) + 0.5f) * r / float(n) : float(i) * r / float(n - 1);
      const float w = Evaluate1D(f, axis, d);
      if (!std::isfinite(w))
        throw UsageError("the " + Params(f) + " is degenerate: its weight at offset " + std::to_string(d) + " is " +
                         (std::isnan(w) ? "NaN" : "infinite"));
      any |= w != 0.f;
      maxAbs[axis] = std::max(maxAbs[axis], std::abs(w));
    }
    if (!any)
      throw UsageError("the " + Params(f) + " is zero everywhere (every " + (tableSize > 0 ? "table " : "") +
                       "weight along " + (axis == 0 ? "x" : "y") + " is 0): no sample could reach a pixel");
  }
  if (!std::isfinite(maxAbs[0] * maxAbs[1]))
    throw UsageError("the " + Params(f) + " is degenerate: its 2D weights overflow float");
}

}  // namespace pbrtfilm
