// Which pixels a camera sample reaches: pbrt-v3's FilmTile::AddSample rule
// (film.h 127-132) in its float arithmetic,
//   pFilmDiscrete = pFilm - 0.5f,  x0 = ceil(pFD.x - rx),  x1 = floor(pFD.x + rx) + 1,
// clipped to the pixel bounds. So a sample a hair outside the sample bounds
// whose pFilm - 0.5 rounds onto them (pFilm = -1e-10 with box 0.5) reaches
// pixel 0, as in pbrt-v3, and one inside the (rounded-out) sample bounds may
// reach nothing. The splat kernel (splat_kernel_body.inc FootprintOf) and the
// binning's eight-lane form (tile_scheduler.cpp ClassifyBody) compute the same
// expressions.
#pragma once
#include <cmath>

#include "fast_math.h"
#include "geometry.h"

namespace pbrtfilm {

// Beyond this the footprint of any radius (<= 1024) misses every film (<= 2^20
// pixels), and the float -> int conversions below stay in range.
constexpr float kFootprintRange = 1073741824.f;  // 2^30

struct PixelSpan {
  int x0, x1, y0, y1;  // half-open
  bool Empty() const { return x0 >= x1 || y0 >= y1; }
};

// The pixels of `bounds` that a sample at (px, py) reaches (finite px, py).
inline PixelSpan SampleFootprint(float px, float py, Point2f radius, const Bounds2i& bounds) {
  if (!(std::abs(px) < kFootprintRange && std::abs(py) < kFootprintRange)) return {0, 0, 0, 0};
  const float dx = px - 0.5f, dy = py - 0.5f;
  PixelSpan s;
  s.x0 = CeilToInt(dx - radius.x);
  s.x1 = FloorToInt(dx + radius.x) + 1;
  s.y0 = CeilToInt(dy - radius.y);
  s.y1 = FloorToInt(dy + radius.y) + 1;
  if (s.x0 < bounds.pMin.x) s.x0 = bounds.pMin.x;
  if (s.x1 > bounds.pMax.x) s.x1 = bounds.pMax.x;
  if (s.y0 < bounds.pMin.y) s.y0 = bounds.pMin.y;
  if (s.y1 > bounds.pMax.y) s.y1 = bounds.pMax.y;
  return s;
}

}  // namespace pbrtfilm
