// Eight-lane GCC vectors and the few lane-by-lane helpers the binning pass
// and the splat kernel share (simd_ops.inc). All always inlined; the kernel
// includes its own copies with its ISA's attributes.
#pragma once

// The helpers pass GCC vectors by value; all of them are inlined.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace pbrtfilm {

typedef float v4f __attribute__((vector_size(16)));
typedef float v8f __attribute__((vector_size(32)));
typedef int v8i __attribute__((vector_size(32)));
typedef unsigned v8u __attribute__((vector_size(32)));

#define PBRTFILM_SIMD_FN inline __attribute__((always_inline))
#include "simd_ops.inc"
#undef PBRTFILM_SIMD_FN

}  // namespace pbrtfilm
