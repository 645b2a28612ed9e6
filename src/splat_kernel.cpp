#include "splat_kernel.h"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "color.h"
#include "errors.h"
#include "fast_math.h"
#include "film.h"

namespace pbrtfilm {
namespace {

// Four lanes of one plane row (four neighbouring pixels of one channel), as
// GCC vectors: two SSE2 operations on the portable build, one AVX operation
// on the AVX2 build, the same IEEE operations lane by lane either way.
// may_alias + aligned(8): the film stores plain doubles at any pixel offset.
typedef double v4d __attribute__((vector_size(32), may_alias, aligned(8)));
typedef float v4f __attribute__((vector_size(16)));

// Everything the loop reads, copied into locals: the accumulator stores may
// alias anything, so fields read through pointers would be reloaded per record.
struct KernelConsts {
  float rx, ry, invRx, invRy, bins, maxLum;
  int last;
  const float* tx;
  const float* ty;
  Bounds2i tb;
  ColorSpace color;
};

// The 1D factors for pixels p0 .. p0+n-1 at discrete position d
// (pbrt-v3 film.h 137-148, generalised to N bins).
inline __attribute__((always_inline)) void TableWeights(const float* tab, float inv, float bins, int last, int p0,
                                                        int n, float d, float* w) {
  for (int i = 0; i < n; ++i) {
    const float f = std::abs((float(p0 + i) - d) * inv * bins);
    const int k = int(f);  // f >= 0: truncation is floor
    w[i] = tab[k < last ? k : last];
  }
}

// FilmTile::AddSample for each record, clipped to the job's tile.
// pbrt-v3 film.h 127-132: p0 = ceil(pFD - r), p1 = floor(pFD + r) + 1.
// Each row of the footprint is added four pixels at a time; lanes past the
// footprint carry weight 0 (and land in the row padding at the tile's edge).
// kMode: 0 plain, 1 with the statistics planes, 2 float accumulation (pbrt-v3's
// FilmTile arithmetic: float products, sums rounded to float after every add).
template <bool kExact, bool kClamp, int kLobes, int kMode>
inline __attribute__((always_inline)) void AddSamplesBody(const TileJob& job, const Record* recs,
                                                          size_t n) {
  const FilterTable& table = *job.table;
  const FilterParams filter = table.filter;
  const KernelConsts c{table.filter.radius.x, table.filter.radius.y, table.invRadius.x, table.invRadius.y,
                       float(table.size), job.maxSampleLuminance, table.size - 1,
                       table.tx.data(), table.ty.data(), job.tile, job.color};
  double* const planeR = job.pixels;
  float wx[kTileSize + 3], wy[kTileSize];
  for (size_t k = 0; k < n; ++k) {
    const Record& r = recs[k];
    const float dx = r.px - 0.5f, dy = r.py - 0.5f;
    const int x0 = std::max(CeilToInt(dx - c.rx), c.tb.pMin.x);
    const int x1 = std::min(FloorToInt(dx + c.rx) + 1, c.tb.pMax.x);
    const int y0 = std::max(CeilToInt(dy - c.ry), c.tb.pMin.y);
    const int y1 = std::min(FloorToInt(dy + c.ry) + 1, c.tb.pMax.y);
    if (x0 >= x1 || y0 >= y1) continue;
    float L[3] = {r.L[0], r.L[1], r.L[2]};
    if (kClamp) {
      const float y = Luminance(L, c.color);
      if (y > c.maxLum) {
        const float s = c.maxLum / y;
        for (float& ch : L) ch *= s;
      }
    }
    const double sw = double(r.weight);
    const double v0 = double(L[0]) * sw, v1 = double(L[1]) * sw, v2 = double(L[2]) * sw;
    const int nx = x1 - x0, ny = y1 - y0;
    const int groups = (nx + 3) >> 2;
    // x factors as scalars, then four lanes per group assembled from scalar
    // loads (a vector load of freshly stored scalars would stall on store
    // forwarding); lanes past the footprint get 0.
    if (kExact) {
      for (int i = 0; i < nx; ++i) wx[i] = Evaluate1D(filter, 0, float(x0 + i) - dx);
    } else {
      TableWeights(c.tx, c.invRx, c.bins, c.last, x0, nx, dx, wx);
    }
    wx[nx] = wx[nx + 1] = wx[nx + 2] = 0.f;
    v4f wxg[kTileSize / 4];
    for (int g = 0; g < groups; ++g) wxg[g] = v4f{wx[4 * g], wx[4 * g + 1], wx[4 * g + 2], wx[4 * g + 3]};
    v4d countg[kTileSize / 4];  // 1 for the lanes inside the footprint
    double vy = 0;              // luminance of L * weight
    constexpr bool kStats = kMode == 1;
    const float f0 = L[0] * r.weight, f1 = L[1] * r.weight, f2 = L[2] * r.weight;  // kMode 2
    if (kStats) {
      for (int g = 0; g < groups; ++g)
        for (int l = 0; l < 4; ++l) countg[g][l] = 4 * g + l < nx ? 1.0 : 0.0;
      vy = Luminance(v0, v1, v2, c.color);
    }
    if (kExact) {
      for (int j = 0; j < ny; ++j) wy[j] = Evaluate1D(filter, 1, float(y0 + j) - dy);
    } else {
      TableWeights(c.ty, c.invRy, c.bins, c.last, y0, ny, dy, wy);
    }
    double* row = planeR + (y0 - c.tb.pMin.y) * kTileRowStride + (x0 - c.tb.pMin.x);
    for (int j = 0; j < ny; ++j, row += kTileRowStride) {
      const float fy = wy[j];
      for (int g = 0; g < groups; ++g) {
        const v4f wf = wxg[g] * fy;  // the pbrt table entries, float products
        const v4d w = __builtin_convertvector(wf, v4d);
        v4d* pr = reinterpret_cast<v4d*>(row + 4 * g);
        v4d* pg = reinterpret_cast<v4d*>(row + 4 * g + kTilePlane);
        v4d* pb = reinterpret_cast<v4d*>(row + 4 * g + 2 * kTilePlane);
        v4d* pw = reinterpret_cast<v4d*>(row + 4 * g + 3 * kTilePlane);
        if (kMode == 2) {
          // every value here is a float, so the double <-> float conversions are exact
          *pr = __builtin_convertvector(__builtin_convertvector(*pr, v4f) + f0 * wf, v4d);
          *pg = __builtin_convertvector(__builtin_convertvector(*pg, v4f) + f1 * wf, v4d);
          *pb = __builtin_convertvector(__builtin_convertvector(*pb, v4f) + f2 * wf, v4d);
          *pw = __builtin_convertvector(__builtin_convertvector(*pw, v4f) + wf, v4d);
        } else {
          *pr += v0 * w;
          *pg += v1 * w;
          *pb += v2 * w;
          *pw += w;
        }
        if (kLobes > 0) {
          const v4d zero = {0, 0, 0, 0};
          const v4d wp = w > zero ? w : zero;  // the positive part of the filter
          *reinterpret_cast<v4d*>(row + 4 * g + 4 * kTilePlane) += wp;
          if (kLobes > 1) {
            *reinterpret_cast<v4d*>(row + 4 * g + 5 * kTilePlane) += v0 * wp;
            *reinterpret_cast<v4d*>(row + 4 * g + 6 * kTilePlane) += v1 * wp;
            *reinterpret_cast<v4d*>(row + 4 * g + 7 * kTilePlane) += v2 * wp;
          }
        }
        if (kStats) {
          double* st = row + 4 * g + (4 + kLobes) * kTilePlane;
          const v4d w2 = w * w;
          *reinterpret_cast<v4d*>(st) += countg[g];
          *reinterpret_cast<v4d*>(st + kTilePlane) += w2;
          *reinterpret_cast<v4d*>(st + 2 * kTilePlane) += w2 * vy;
          *reinterpret_cast<v4d*>(st + 3 * kTilePlane) += w2 * (vy * vy);
        }
      }
    }
  }
}

template <int kLobes, int kStats>
inline __attribute__((always_inline)) void DispatchPlanes(const TileJob& job, const Record* recs, size_t n) {
  const bool exact = job.table->size == 0;
  if (job.clampLuminance) {
    if (exact) return AddSamplesBody<true, true, kLobes, kStats>(job, recs, n);
    return AddSamplesBody<false, true, kLobes, kStats>(job, recs, n);
  }
  if (exact) return AddSamplesBody<true, false, kLobes, kStats>(job, recs, n);
  AddSamplesBody<false, false, kLobes, kStats>(job, recs, n);
}

template <int kStats>
inline __attribute__((always_inline)) void DispatchLobes(const TileJob& job, const Record* recs, size_t n) {
  if (job.lobePlanes == 0) return DispatchPlanes<0, kStats>(job, recs, n);
  if (job.lobePlanes == 1) return DispatchPlanes<1, kStats>(job, recs, n);
  DispatchPlanes<4, kStats>(job, recs, n);
}

inline __attribute__((always_inline)) void Dispatch(const TileJob& job, const Record* recs, size_t n) {
  if (job.floatAccumulation) return DispatchLobes<2>(job, recs, n);
  if (job.stats) return DispatchLobes<1>(job, recs, n);
  DispatchLobes<0>(job, recs, n);
}

__attribute__((optimize("no-tree-vectorize"))) void AddSamplesPortable(const TileJob& job, const Record* recs, size_t n) {
  Dispatch(job, recs, n);
}

#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
__attribute__((target("avx2"), optimize("no-tree-vectorize"))) void AddSamplesAVX2(const TileJob& job, const Record* recs,
                                                    size_t n) {
  Dispatch(job, recs, n);
}
#endif

std::atomic<int> gKernel{-1};

KernelIsa Choose() {
  if (const char* e = std::getenv("PBRTFILM_KERNEL")) {
    if (std::strcmp(e, "portable") == 0) return KernelIsa::Portable;
    if (std::strcmp(e, "avx2") == 0 && KernelIsaAvailable(KernelIsa::AVX2)) return KernelIsa::AVX2;
  }
  return KernelIsaAvailable(KernelIsa::AVX2) ? KernelIsa::AVX2 : KernelIsa::Portable;
}

}  // namespace

const char* KernelIsaName(KernelIsa k) { return k == KernelIsa::AVX2 ? "avx2" : "portable"; }

bool KernelIsaAvailable(KernelIsa k) {
  if (k == KernelIsa::Portable) return true;
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

KernelIsa ActiveKernel() {
  int k = gKernel.load(std::memory_order_relaxed);
  if (k < 0) {
    k = int(Choose());
    gKernel.store(k, std::memory_order_relaxed);
  }
  return KernelIsa(k);
}

void SetActiveKernel(KernelIsa k) {
  if (!KernelIsaAvailable(k)) throw UsageError(std::string("kernel ") + KernelIsaName(k) + " is not available here");
  gKernel.store(int(k), std::memory_order_relaxed);
}

void AddSamplesToTile(const TileJob& job, const Record* recs, size_t n) {
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
  if (ActiveKernel() == KernelIsa::AVX2) return AddSamplesAVX2(job, recs, n);
#endif
  AddSamplesPortable(job, recs, n);
}

}  // namespace pbrtfilm
