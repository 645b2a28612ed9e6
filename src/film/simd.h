// Eight-lane GCC vectors and the few lane-by-lane helpers the binning pass
// and the accumulate kernel share (simd_ops.inc, footprint.h's eight-lane
// form). All always inlined; the kernel includes its own copies with its
// ISA's attributes.
#pragma once
#include "filter/footprint.h"  // its scalar part here, at namespace scope; simd_ops.inc adds the lane form

// The helpers pass GCC vectors by value; all of them are inlined.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace pbrtfilm {

typedef float v4f __attribute__((vector_size(16)));
typedef float v8f __attribute__((vector_size(32)));
typedef int v8i __attribute__((vector_size(32)));
typedef unsigned v8u __attribute__((vector_size(32)));

#define PBRTFILM_SIMD_FN inline __attribute__((always_inline))
#include "film/simd_ops.inc"
#undef PBRTFILM_SIMD_FN

}  // namespace pbrtfilm
