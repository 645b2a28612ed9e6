// The table kernel built for the compiler's baseline ISA:
// accumulate_kernel_body.inc as namespace `portable` (accumulate_kernel_common.h).
#include <cmath>

#include "film/accumulate_kernel.h"
#include "film/accumulate_kernel_common.h"
#include "base/color.h"
#include "filter/footprint.h"
#include "film/tile_layout.h"

namespace pbrtfilm {
namespace {
using namespace kernel_detail;

#define PF_NS portable
#define PF_FN __attribute__((always_inline PF_NOVEC))
#define PF_ENTRY __attribute__((noinline PF_NOVEC))
#define PF_AVX2 0
#define PF_BATCH_LANES 4
#include "film/accumulate_kernel_body.inc"

}  // namespace

void AddSamplesPortable(const TileJob& job, const Record* base, const uint32_t* index, size_t n) {
  portable::AddSamples(job, base, index, n);
}

}  // namespace pbrtfilm
