// The parts of the table kernel that its two builds share (internal to
// accumulate_kernel*.cpp): the vector types, the filter-table axis in
// locals, and the no-auto-vectorisation attribute. Each ISA's build of
// accumulate_kernel_body.inc is a translation unit of its own
// (accumulate_kernel_portable.cpp, accumulate_kernel_avx2.cpp), so that the
// two compile in parallel; accumulate_kernel.cpp dispatches.
#pragma once
#include <algorithm>

#include "filter/filter_table.h"
#include "film/simd.h"
#include "film/tile_layout.h"

namespace pbrtfilm {
namespace kernel_detail {

// Four lanes of one plane row (four neighbouring pixels of one channel), as
// GCC vectors: two SSE2 operations on the portable build, one AVX operation
// on the AVX2 build, the same IEEE operations lane by lane either way.
// may_alias + aligned(8): the film stores plain doubles at any pixel offset.
typedef double v4d __attribute__((vector_size(32), may_alias, aligned(8)));
typedef double v4dv __attribute__((vector_size(32)));

constexpr int kMaxLanes = kTileSize + 8;  // a footprint clipped to a tile, rounded up to 8 lanes

// One axis of the filter table, copied into locals (the accumulator stores
// may alias anything, so fields read through pointers would be reloaded).
struct Axis {
  float inv, bins, radius;
  unsigned last;
  const float* tab;
  float (*eval)(const FilterParams& f, int axis, float d);  // exact: the filter's evaluation
  v8f lo, hi;  // tab[0..15] as two vectors when the table has <= 16 bins
  bool exact;  // evaluate the filter (no table)
  bool small;  // <= 16 bins: lookups by permutes
};

inline Axis MakeAxis(const FilterTable& t, int axis) {
  Axis a{};
  a.inv = axis == 0 ? t.invRadius.x : t.invRadius.y;
  a.radius = axis == 0 ? t.filter.radius.x : t.filter.radius.y;
  a.bins = float(t.size);
  a.last = unsigned(t.size > 0 ? t.size - 1 : 0);
  a.tab = t.size > 0 ? (axis == 0 ? t.tx.data() : t.ty.data()) : nullptr;
  a.exact = t.size == 0;
  a.eval = SpecOf(t.filter.kind).eval;  // looked up once per tile job, called per pixel
  a.small = t.size > 0 && t.size <= 16;
  for (int i = 0; i < 8 && t.size > 0; ++i) {
    a.lo[i] = a.tab[std::min(i, t.size - 1)];
    a.hi[i] = a.tab[std::min(i + 8, t.size - 1)];
  }
  return a;
}

// GCC: no auto-vectorisation on top of the explicit vectors (clang has no such attribute)
#if defined(__clang__)
#define PF_NOVEC
#else
#define PF_NOVEC , optimize("no-tree-vectorize")
#endif

}  // namespace kernel_detail

}  // namespace pbrtfilm
