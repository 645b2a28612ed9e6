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

// Four doubles (r, g, b, weight sum) of one accumulator pixel, as a GCC
// vector: two SSE2 operations on the portable build, one AVX operation on
// the AVX2 build, the same IEEE additions either way. may_alias: the film
// stores plain doubles.
typedef double v4d __attribute__((vector_size(32), may_alias));

// The 1D factors for pixels p0 .. p0+n-1 at discrete position d
// (pbrt-v3 film.h 137-148, generalised to N bins; exact: evaluate).
inline __attribute__((always_inline)) void Weights1D(const FilterTable& t, int axis, int p0, int n, float d,
                                                     float* w) {
  if (t.size == 0) {
    for (int i = 0; i < n; ++i) w[i] = Evaluate1D(t.filter, axis, float(p0 + i) - d);
    return;
  }
  const float inv = axis == 0 ? t.invRadius.x : t.invRadius.y;
  const float bins = float(t.size);
  const int last = t.size - 1;
  const float* tab = axis == 0 ? t.tx.data() : t.ty.data();
  for (int i = 0; i < n; ++i) {
    const float f = std::abs((float(p0 + i) - d) * inv * bins);
    const int k = int(f);  // f >= 0: truncation is floor
    w[i] = tab[k < last ? k : last];
  }
}

// FilmTile::AddSample for each record, clipped to the job's tile.
// pbrt-v3 film.h 127-132: p0 = ceil(pFD - r), p1 = floor(pFD + r) + 1.
inline __attribute__((always_inline)) void AddSamplesBody(const TileJob& job, const Record* recs,
                                                          const uint32_t* idx, size_t n) {
  const FilterTable& table = *job.table;
  const float rx = table.filter.radius.x, ry = table.filter.radius.y;
  const Bounds2i tb = job.tile;
  v4d* const pixels = static_cast<v4d*>(__builtin_assume_aligned(static_cast<void*>(job.pixels), 32));
  float wx[kTileSize], wy[kTileSize];
  for (size_t k = 0; k < n; ++k) {
    const Record& r = recs[idx[k]];
    const float dx = r.px - 0.5f, dy = r.py - 0.5f;
    const int x0 = std::max(CeilToInt(dx - rx), tb.pMin.x);
    const int x1 = std::min(FloorToInt(dx + rx) + 1, tb.pMax.x);
    const int y0 = std::max(CeilToInt(dy - ry), tb.pMin.y);
    const int y1 = std::min(FloorToInt(dy + ry) + 1, tb.pMax.y);
    if (x0 >= x1 || y0 >= y1) continue;
    float L[3] = {r.L[0], r.L[1], r.L[2]};
    if (job.clampLuminance) {
      const float y = Luminance(L, job.color);
      if (y > job.maxSampleLuminance) {
        const float s = job.maxSampleLuminance / y;
        for (float& c : L) c *= s;
      }
    }
    const double sw = double(r.weight);
    const v4d v = {double(L[0]) * sw, double(L[1]) * sw, double(L[2]) * sw, 1.0};
    const int nx = x1 - x0, ny = y1 - y0;
    Weights1D(table, 0, x0, nx, dx, wx);
    Weights1D(table, 1, y0, ny, dy, wy);
    v4d* row = pixels + (y0 - tb.pMin.y) * kTileSize + (x0 - tb.pMin.x);
    for (int j = 0; j < ny; ++j, row += kTileSize) {
      const float fy = wy[j];
      for (int i = 0; i < nx; ++i) row[i] += v * double(wx[i] * fy);  // the pbrt table entry, a float product
    }
  }
}

void AddSamplesPortable(const TileJob& job, const Record* recs, const uint32_t* idx, size_t n) {
  AddSamplesBody(job, recs, idx, n);
}

#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
__attribute__((target("avx2"))) void AddSamplesAVX2(const TileJob& job, const Record* recs,
                                                    const uint32_t* idx, size_t n) {
  AddSamplesBody(job, recs, idx, n);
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

void AddSamplesToTile(const TileJob& job, const Record* recs, const uint32_t* idx, size_t n) {
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
  if (ActiveKernel() == KernelIsa::AVX2) return AddSamplesAVX2(job, recs, idx, n);
#endif
  AddSamplesPortable(job, recs, idx, n);
}

}  // namespace pbrtfilm
