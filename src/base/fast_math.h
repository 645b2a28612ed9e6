// Exact floor/ceil to int for floats well inside the int range (|x| < 2^30),
// without a libm call on the baseline x86-64 ISA (no SSE4.1 roundss). The
// results equal (int)std::floor(x) and (int)std::ceil(x) for every such x.
#pragma once
#include <cstdint>
#include <cstring>

namespace pbrtfilm {

inline int FloorToInt(float x) {
  const int i = int(x);  // truncates toward zero
  return i - (float(i) > x);
}
inline int CeilToInt(float x) {
  const int i = int(x);
  return i + (float(i) < x);
}

inline uint32_t FloatBits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
// NaN or +-Inf: all exponent bits set.
inline bool NonFinite(float f) { return (FloatBits(f) & 0x7f800000u) == 0x7f800000u; }

}  // namespace pbrtfilm
