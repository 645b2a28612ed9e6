// The lane-by-lane helpers of simd.h (and with them the eight-lane footprint
// of footprint.h), included once per instruction set:
// by simd.h (plain always-inline functions, for callers built for the
// compiler's baseline ISA) and by accumulate_kernel_body.inc inside each of its
// namespaces with the kernel's function attributes. clang rejects a call
// that passes 256-bit vectors by value between functions built for
// different ISAs (target("avx2") calling a baseline function), inlined or
// not, so the AVX2 kernel needs its own AVX2 copies. Define PBRTFILM_SIMD_FN
// before including; no include guard on purpose.

// int(ceil(x)) and int(floor(x)) lane by lane, as CeilToInt / FloorToInt.
PBRTFILM_SIMD_FN v8i CeilV(v8f x) {
  const v8i i = __builtin_convertvector(x, v8i);
  return i - (__builtin_convertvector(i, v8f) < x);  // true is -1
}
PBRTFILM_SIMD_FN v8i FloorV(v8f x) {
  const v8i i = __builtin_convertvector(x, v8i);
  return i + (__builtin_convertvector(i, v8f) > x);
}
// Selections as masks (a vector ?: is lowered lane by lane on SSE2).
PBRTFILM_SIMD_FN v8i Select(v8i m, v8i a, v8i b) { return (a & m) | (b & ~m); }
PBRTFILM_SIMD_FN v8i MaxV(v8i a, v8i b) { return Select(a > b, a, b); }
PBRTFILM_SIMD_FN v8i MinV(v8i a, v8i b) { return Select(a < b, a, b); }
PBRTFILM_SIMD_FN v8f Keep(v8i m, v8f a) { return (v8f)((v8i)a & m); }  // a where m, else +0
// NaN or +-Inf: all exponent bits set.
PBRTFILM_SIMD_FN v8i NonFiniteV(v8f x) { return ((v8i)x & 0x7f800000) == 0x7f800000; }
PBRTFILM_SIMD_FN v8f AbsV(v8f x) { return (v8f)((v8i)x & 0x7fffffff); }

// pbrt-v3's footprint of eight samples (FootprintAxisV), on the helpers above.
#ifndef PBRTFILM_FOOTPRINT_H
#error "footprint.h must be included at namespace scope before simd_ops.inc (simd.h does)"
#endif
#include "filter/footprint.h"

