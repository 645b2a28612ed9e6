// The table kernel built for AVX2 (functions with target("avx2"), chosen at run time):
// accumulate_kernel_body.inc as namespace `avx2` (accumulate_kernel_common.h).
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
#include <immintrin.h>

#include <cmath>

#include "film/accumulate_kernel.h"
#include "film/accumulate_kernel_common.h"
#include "base/color.h"
#include "filter/footprint.h"
#include "film/tile_layout.h"

namespace pbrtfilm {
namespace {
using namespace kernel_detail;

#define PF_NS avx2
#define PF_FN __attribute__((always_inline, target("avx2") PF_NOVEC))
#define PF_ENTRY __attribute__((noinline, target("avx2") PF_NOVEC))
#define PF_AVX2 1
#define PF_BATCH_LANES 16
#include "film/accumulate_kernel_body.inc"

}  // namespace

void AddSamplesAvx2(const TileJob& job, const Record* base, const uint32_t* index, size_t n) {
  avx2::AddSamples(job, base, index, n);
}

}  // namespace pbrtfilm
#endif  // PBRTFILM_HAVE_AVX2_KERNEL
