// Bad records: their classes (counted separately), the policies that decide
// what happens to them, and the classification of one camera sample or splat
// (pbrt-v3's float rules).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "color.h"
#include "geometry.h"
#include "samples.h"

namespace pbrtfilm {

// What happens to a bad record. Keep applies to negative L/weight only (pbrt-v3
// adds them like any other sample; they are still counted).
enum class InvalidPolicy { Drop, Zero, Error, Keep };
const char* InvalidPolicyName(InvalidPolicy p);

// Classes of bad records, counted separately.
enum InvalidClass : int {
  kInvalidNaN = 0,      // NaN in pFilm, L or weight
  kInvalidInf = 1,      // +-Inf in pFilm, L or weight
  kInvalidNegative = 2, // a negative L channel or weight (splats: negative luminance)
  kInvalidOutside = 3,  // out of reach, not invalid: its footprint (pbrt-v3's float rule, footprint.h) reaches
                        // no pixel of the chosen filter and crop (a dump padded for a wider filter, a crop, or
                        // 1e30); counted, never warned about, never an --invalid error
  kInvalidClasses = 4
};
const char* InvalidClassName(int c);

struct InvalidStats {
  static constexpr size_t kFirst = 5;  // record indices kept per class
  uint64_t count[kInvalidClasses] = {0, 0, 0, 0};
  std::vector<uint64_t> first[kInvalidClasses];
  void Add(int cls, uint64_t index) {
    ++count[cls];
    if (first[cls].size() < kFirst) first[cls].push_back(index);
  }
  void Merge(const InvalidStats& o);
  // the invalid ones: non-finite, negative (out of reach is not invalid)
  uint64_t Total() const { return count[0] + count[1] + count[2]; }
  uint64_t OutOfReach() const { return count[kInvalidOutside]; }
};

// Classifies one camera sample; returns -1 if it is valid.
int ClassifySample(const Record& r, const Bounds2i& croppedPixelBounds, Point2f radius);
// Classifies one splat (after v = L * weight) as pbrt-v3 Film::AddSplat does.
int ClassifySplat(const Record& r, float v[3], ColorSpace color);

}  // namespace pbrtfilm
