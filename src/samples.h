// What a dump holds (shared/SAMPLE_FORMAT.md, version 1).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "color.h"
#include "geometry.h"

namespace pbrtfilm {

struct Header {
  uint32_t version = 1;
  Point2i fullResolution;                                 // pbrt xresolution, yresolution
  std::array<float, 4> cropWindow = {0.f, 1.f, 0.f, 1.f};  // x_min, x_max, y_min, y_max (NDC)
  ColorSpace color = ColorSpace::RGB;
};

// One record, exactly the 24-byte binary layout: f32 px, py, L0, L1, L2, weight.
// A camera sample goes through the filter; a splat goes to the pixel Floor(p).
struct Record {
  float px = 0, py = 0;
  float L[3] = {0, 0, 0};
  float weight = 1;
};
static_assert(sizeof(Record) == 24, "Record must match the dump layout");

// A bounded batch of records in dump order. Indices are 0-based positions of
// the first record of each kind in the whole input stream (all inputs together).
struct SampleChunk {
  std::vector<Record> samples;
  std::vector<Record> splats;
  uint64_t firstSample = 0;
  uint64_t firstSplat = 0;
  void Clear() {
    samples.clear();
    splats.clear();
  }
  size_t Size() const { return samples.size() + splats.size(); }
};

}  // namespace pbrtfilm
