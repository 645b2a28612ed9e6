#include "film/accumulate_kernel.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "base/color.h"
#include "filter/footprint.h"
#include "film/tile_layout.h"

namespace pbrtfilm {
namespace {

// --filter-table exact: the continuous filter in double at the double offset
// (pixel centre - pFilm) and double 2D weights, one record at a time. Which
// pixels a record reaches follows pbrt-v3's float rule, as in the table path.
void AddSamplesExact(const TileJob& job, const Record* base, const uint32_t* index, size_t n) {
  const FilterParams& f = job.table->filter;
  // the spec row's evaluation, looked up once (it is called for every pixel of a footprint)
  double (*const eval)(const FilterParams&, int, double) = SpecOf(f.kind).evalExact;
  const size_t ps = job.planeStride;
  const Bounds2i& tb = job.tile;
  std::vector<double> wx, wy;
  for (size_t k = 0; k < n; ++k) {
    const Record& r = base[index ? index[k] : k];
    float L[3] = {r.L[0], r.L[1], r.L[2]};
    if (job.clampLuminance) {
      const float y = Luminance(L, job.color);
      if (y > job.maxSampleLuminance) {
        const float s = job.maxSampleLuminance / y;
        for (float& ch : L) ch *= s;
      }
    }
    const double v[3] = {double(L[0]) * double(r.weight), double(L[1]) * double(r.weight),
                         double(L[2]) * double(r.weight)};
    const float fv[3] = {L[0] * r.weight, L[1] * r.weight, L[2] * r.weight};
    const double vy = job.stats ? Luminance(v[0], v[1], v[2], job.color) : 0.0;
    const PixelSpan fp = ClippedFootprint(r.px, r.py, f.radius, tb);
    if (fp.Empty()) continue;
    const int x0 = fp.x0, x1 = fp.x1, y0 = fp.y0, y1 = fp.y1;
    wx.resize(size_t(x1 - x0));
    wy.resize(size_t(y1 - y0));
    for (int x = x0; x < x1; ++x) wx[size_t(x - x0)] = eval(f, 0, double(x) + 0.5 - double(r.px));
    for (int y = y0; y < y1; ++y) wy[size_t(y - y0)] = eval(f, 1, double(y) + 0.5 - double(r.py));
    for (int y = y0; y < y1; ++y) {
      double* row = job.pixels + size_t(y - tb.pMin.y) * kTileRowStride + size_t(x0 - tb.pMin.x);
      for (int x = x0; x < x1; ++x, ++row) {
        const double w = wx[size_t(x - x0)] * wy[size_t(y - y0)];
        if (job.floatAccumulation) {
          const float wf = float(w);
          for (int c = 0; c < 3; ++c)
            row[size_t(kPlaneR + c) * ps] = double(float(row[size_t(kPlaneR + c) * ps]) + fv[c] * wf);
          row[kPlaneWeight * ps] = double(float(row[kPlaneWeight * ps]) + wf);
        } else {
          for (int c = 0; c < 3; ++c) row[size_t(kPlaneR + c) * ps] += v[c] * w;
          row[kPlaneWeight * ps] += w;
        }
        const double wp = w > 0 ? w : 0.0;
        if (job.lobePlanes >= kLobePlanesWeight) row[kPlanePositiveWeight * ps] += wp;
        if (job.lobePlanes == kLobePlanesPositive)
          for (int c = 0; c < 3; ++c) row[size_t(kPlanePositiveR + c) * ps] += v[c] * wp;
        if (job.stats) {
          double* st = row + size_t(StatsPlane(job.lobePlanes)) * ps;
          st[kStatCount * ps] += 1;
          st[kStatW2 * ps] += w * w;
          st[kStatW2Y * ps] += w * w * vy;
          st[kStatW2YY * ps] += w * w * (vy * vy);
        }
      }
    }
  }
}

}  // namespace

void AddSamplesToTile(const TileJob& job, const Record* base, const uint32_t* index, size_t n) {
  if (job.table->size == 0) return AddSamplesExact(job, base, index, n);
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
  if (job.kernel == KernelIsa::AVX2) return AddSamplesAvx2(job, base, index, n);
#endif
  AddSamplesPortable(job, base, index, n);
}

}  // namespace pbrtfilm
