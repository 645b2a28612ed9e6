// The filter as the accumulate loop sees it: per-axis weight lookups.
//
// pbrt-v3 tabulates one quadrant of the filter in a 16x16 table at bin centres
// (film.cpp 69-77) and indexes it with
//   ifx = min((int)floor(|(x - pFilmDiscrete.x) * invFilterRadius.x * 16|), 15)
// (film.h 137-148). Because every pbrt-v3 filter is a float product
// f(x) * f(y), the 2D table entry table[iy][ix] equals tx[ix] * ty[iy]
// (one float multiply) exactly; we keep the two 1D rows and multiply.
// size N > 0 generalises the table to N bins; size 0 ("exact") evaluates the
// filter at the true distance of every pixel centre.
#pragma once
#include <cmath>
#include <initializer_list>
#include <vector>

#include "filter/filters.h"

namespace pbrtfilm {

// Throws UsageError if the filter is degenerate for this table: a weight is
// NaN or infinite, or every weight is zero (a gaussian whose alpha leaves
// nothing above its tail, sinc with tau 1e-38, Mitchell B = 1e30).
void ValidateFilterTable(const FilterParams& f, int tableSize);

struct FilterTable {
  FilterParams filter;
  int size = 16;  // bins per axis over [0, radius]; 0 = exact evaluation
  Point2f invRadius;
  std::vector<float> tx, ty;  // bin-centre values per axis (empty if exact)

  static FilterTable Make(const FilterParams& f, int size);

  // Every entry is 1 (the box filter): the accumulate kernel's unit-weight path.
  bool UnitWeights() const {
    for (const std::vector<float>* axis : {&tx, &ty})
      for (float v : *axis)
        if (v != 1.f) return false;
    return size > 0;
  }

  // The 1D factor for integer pixel coordinate p at discrete sample position d
  // (pFilm - 0.5) along `axis`.
  float Weight(int axis, int p, float d) const {
    const float delta = float(p) - d;
    if (size == 0) return Evaluate1D(filter, axis, delta);
    const float inv = axis == 0 ? invRadius.x : invRadius.y;
    const float f = std::abs(delta * inv * float(size));
    int i = int(f);  // f >= 0: truncation is floor
    if (i > size - 1) i = size - 1;
    return (axis == 0 ? tx : ty)[size_t(i)];
  }
};

}  // namespace pbrtfilm
