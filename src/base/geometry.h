// Geometry in pbrt-v3's terms.
// Conventions (used throughout pbrtfilm):
//  - Bounds2i are half-open: [pMin, pMax). An empty or inverted box has no pixels.
//  - Pixel (x, y) covers [x, x+1) x [y, y+1); its centre is (x + 0.5, y + 0.5).
//  - y grows downwards; positions are in pixels of the *full* image.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace pbrtfilm {

struct Point2i {
  int x = 0, y = 0;
};
struct Point2f {
  float x = 0, y = 0;
};

struct Bounds2i {
  Point2i pMin, pMax;
  int Width() const { return std::max(0, pMax.x - pMin.x); }
  int Height() const { return std::max(0, pMax.y - pMin.y); }
  int64_t Area() const { return int64_t(Width()) * Height(); }
  bool Empty() const { return pMax.x <= pMin.x || pMax.y <= pMin.y; }
  bool InsideExclusive(Point2i p) const {
    return p.x >= pMin.x && p.x < pMax.x && p.y >= pMin.y && p.y < pMax.y;
  }
  bool operator==(const Bounds2i& o) const {
    return pMin.x == o.pMin.x && pMin.y == o.pMin.y && pMax.x == o.pMax.x && pMax.y == o.pMax.y;
  }
  bool operator!=(const Bounds2i& o) const { return !(*this == o); }
};

inline Bounds2i Intersect(const Bounds2i& a, const Bounds2i& b) {
  Bounds2i r;
  r.pMin = {std::max(a.pMin.x, b.pMin.x), std::max(a.pMin.y, b.pMin.y)};
  r.pMax = {std::min(a.pMax.x, b.pMax.x), std::min(a.pMax.y, b.pMax.y)};
  return r;
}

// The smallest bounds holding both.
inline Bounds2i Union(const Bounds2i& a, const Bounds2i& b) {
  Bounds2i r;
  r.pMin = {std::min(a.pMin.x, b.pMin.x), std::min(a.pMin.y, b.pMin.y)};
  r.pMax = {std::max(a.pMax.x, b.pMax.x), std::max(a.pMax.y, b.pMax.y)};
  return r;
}

}  // namespace pbrtfilm
