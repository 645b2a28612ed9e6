// Which pixels a camera sample reaches: pbrt-v3's FilmTile::AddSample rule
// (film.h 127-132) in its float arithmetic,
//   pFilmDiscrete = pFilm - 0.5f,  x0 = ceil(pFD.x - rx),  x1 = floor(pFD.x + rx) + 1,
// clipped to the pixel bounds. So a sample a hair outside the sample bounds
// whose pFilm - 0.5 rounds onto them (pFilm = -1e-10 with box 0.5) reaches
// pixel 0, as in pbrt-v3, and one inside the (rounded-out) sample bounds may
// reach nothing.
//
// The rule is written here once, in two forms that compute the same
// expressions: scalar (DiscretePosition, ClippedFootprint, SampleFootprint:
// classification, the kernel's one-record path and exact path, the replay,
// explain) and eight samples at a time in vector lanes (DiscretePositionV,
// FootprintAxisV: the binning pass, tile_scheduler.cpp ClassifyBody, and the
// accumulate kernel's batches and box path). The lane form is built on the
// lane helpers of simd_ops.inc, once per instruction set: simd_ops.inc
// includes this file again, inside its namespace, with PBRTFILM_SIMD_FN
// defined (the scalar part is then skipped by its include guard; simd.h
// includes this file first, at namespace scope).
#ifndef PBRTFILM_FOOTPRINT_H
#define PBRTFILM_FOOTPRINT_H
#include <algorithm>
#include <cmath>

#include "base/fast_math.h"
#include "base/geometry.h"

namespace pbrtfilm {

// Beyond this the footprint of any radius (<= 1024) misses every film (<= 2^20
// pixels), and the float -> int conversions below stay in range.
constexpr float kFootprintRange = 1073741824.f;  // 2^30

struct PixelSpan {
  int x0, x1, y0, y1;  // half-open
  bool Empty() const { return x0 >= x1 || y0 >= y1; }
};

// pbrt-v3's pFilmDiscrete, per axis: what the footprint and the filter
// weights (the table index, |pixel - pFilmDiscrete|) are computed from.
inline float DiscretePosition(float p) { return p - 0.5f; }

// The pixels of `clip` that a sample at (px, py) reaches, for
// |px|, |py| < kFootprintRange (a record already classified).
inline PixelSpan ClippedFootprint(float px, float py, Point2f radius, const Bounds2i& clip) {
  const float dx = DiscretePosition(px), dy = DiscretePosition(py);
  return {std::max(CeilToInt(dx - radius.x), clip.pMin.x), std::min(FloorToInt(dx + radius.x) + 1, clip.pMax.x),
          std::max(CeilToInt(dy - radius.y), clip.pMin.y), std::min(FloorToInt(dy + radius.y) + 1, clip.pMax.y)};
}

// The same for any finite px, py: empty beyond kFootprintRange.
inline PixelSpan SampleFootprint(float px, float py, Point2f radius, const Bounds2i& bounds) {
  if (!(std::abs(px) < kFootprintRange && std::abs(py) < kFootprintRange)) return {0, 0, 0, 0};
  return ClippedFootprint(px, py, radius, bounds);
}

}  // namespace pbrtfilm
#endif  // PBRTFILM_FOOTPRINT_H

#if defined(PBRTFILM_SIMD_FN)
// The eight-lane form (inside the namespace of the simd_ops.inc that includes
// it, after its helpers), one axis at a time: lane l of [p0, p1) is the span
// ClippedFootprint gives sample l on that axis, from its discrete position d
// (DiscretePositionV of pFilm.x or pFilm.y, |pFilm| < kFootprintRange), the
// radius r and the clip [lo, hi) (the bounds in every lane, hoisted by the
// caller). Vectors by value and out-parameters, not structs of vectors, and
// d from the caller, who needs it for the weights too: the kernel's code is
// then what it was with the expressions written out (bench/NOTES.md,
// "footprint.h: the lane form's shape").
PBRTFILM_SIMD_FN v8f DiscretePositionV(v8f p) { return p - 0.5f; }

PBRTFILM_SIMD_FN void FootprintAxisV(v8f d, float r, v8i lo, v8i hi, v8i& p0, v8i& p1) {
  p0 = MaxV(CeilV(d - r), lo);
  p1 = MinV(FloorV(d + r) + 1, hi);
}
#endif  // PBRTFILM_SIMD_FN
