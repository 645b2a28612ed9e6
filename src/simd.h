// Eight-lane GCC vectors and the few lane-by-lane helpers the binning pass
// and the splat kernel share. All always inlined, so they compile for the
// ISA of the function that uses them (portable or target("avx2")).
#pragma once

// The helpers pass GCC vectors by value; all of them are inlined.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace pbrtfilm {

typedef float v4f __attribute__((vector_size(16)));
typedef float v8f __attribute__((vector_size(32)));
typedef int v8i __attribute__((vector_size(32)));
typedef unsigned v8u __attribute__((vector_size(32)));

#define PBRTFILM_SIMD_INLINE inline __attribute__((always_inline))

// int(ceil(x)) and int(floor(x)) lane by lane, as CeilToInt / FloorToInt.
PBRTFILM_SIMD_INLINE v8i CeilV(v8f x) {
  const v8i i = __builtin_convertvector(x, v8i);
  return i - (__builtin_convertvector(i, v8f) < x);  // true is -1
}
PBRTFILM_SIMD_INLINE v8i FloorV(v8f x) {
  const v8i i = __builtin_convertvector(x, v8i);
  return i + (__builtin_convertvector(i, v8f) > x);
}
// Selections as masks (a vector ?: is lowered lane by lane on SSE2).
PBRTFILM_SIMD_INLINE v8i Select(v8i m, v8i a, v8i b) { return (a & m) | (b & ~m); }
PBRTFILM_SIMD_INLINE v8i MaxV(v8i a, v8i b) { return Select(a > b, a, b); }
PBRTFILM_SIMD_INLINE v8i MinV(v8i a, v8i b) { return Select(a < b, a, b); }
PBRTFILM_SIMD_INLINE v8f Keep(v8i m, v8f a) { return (v8f)((v8i)a & m); }  // a where m, else +0
// NaN or +-Inf: all exponent bits set.
PBRTFILM_SIMD_INLINE v8i NonFiniteV(v8f x) { return ((v8i)x & 0x7f800000) == 0x7f800000; }

#undef PBRTFILM_SIMD_INLINE

}  // namespace pbrtfilm
