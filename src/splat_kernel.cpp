#include "splat_kernel.h"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "color.h"
#include "errors.h"
#include "film.h"

namespace pbrtfilm {
namespace {

// One record's footprint within the job's tile; false if it misses the tile.
// pbrt-v3 film.h 127-132: p0 = ceil(pFD - r), p1 = floor(pFD + r) + 1.
inline __attribute__((always_inline)) void AddSamplesBody(const TileJob& job, const Record* recs,
                                                          const uint32_t* idx, size_t n) {
  const FilterTable& table = *job.table;
  const float rx = table.filter.radius.x, ry = table.filter.radius.y;
  const Bounds2i tb = job.tile;
  float wx[kTileSize], wy[kTileSize];
  for (size_t k = 0; k < n; ++k) {
    const Record& r = recs[idx[k]];
    const float dx = r.px - 0.5f, dy = r.py - 0.5f;
    const int x0 = std::max(int(std::ceil(dx - rx)), tb.pMin.x);
    const int x1 = std::min(int(std::floor(dx + rx)) + 1, tb.pMax.x);
    const int y0 = std::max(int(std::ceil(dy - ry)), tb.pMin.y);
    const int y1 = std::min(int(std::floor(dy + ry)) + 1, tb.pMax.y);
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
    const double v0 = double(L[0]) * sw, v1 = double(L[1]) * sw, v2 = double(L[2]) * sw;
    const int nx = x1 - x0, ny = y1 - y0;
    for (int i = 0; i < nx; ++i) wx[i] = table.Weight(0, x0 + i, dx);
    for (int j = 0; j < ny; ++j) wy[j] = table.Weight(1, y0 + j, dy);
    double* row = job.pixels + (size_t((y0 - tb.pMin.y) * kTileSize + (x0 - tb.pMin.x)) * 4);
    for (int j = 0; j < ny; ++j, row += kTileSize * 4) {
      const float fy = wy[j];
      double* p = row;
      for (int i = 0; i < nx; ++i, p += 4) {
        const double w = double(wx[i] * fy);  // the pbrt table entry, a float product
        p[0] += v0 * w;
        p[1] += v1 * w;
        p[2] += v2 * w;
        p[3] += w;
      }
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
