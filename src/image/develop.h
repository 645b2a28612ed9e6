// Developing a film: pbrt-v3's Film::WriteImage over the accumulators, and
// the extra channels (AOVs) read from them.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "film/film.h"
#include "image/image.h"

namespace pbrtfilm {

struct DevelopOptions {
  float splatScale = 1.f;
  float scale = 1.f;
  int threads = 1;  // rows are developed in parallel; the result does not depend on it
};

struct DevelopStats {
  uint64_t zeroWeightPixels = 0;      // no sample reached them
  uint64_t negativeWeightPixels = 0;  // negative weight sum (negative lobes)
  uint64_t fragilePixels = 0;         // weight sum <= 0 or small against the sum of |w|
  uint64_t fragileRepaired = 0;       // --negative-lobes positive: developed from the positive part
  uint64_t fragileUnresolved = 0;     // ... but no positive weight reached them (written as 0)
  uint64_t overflowPixels = 0;        // --precision pbrt-v3: pbrt-v3's float sums overflowed (to inf or NaN);
                                      // the pixel is what pbrt-v3 writes (0 where its clamp meets a NaN)
};

// pbrt-v3 Film::WriteImage (film.cpp 169-211) per pixel:
//   out = scale * (max(0, M_xyz2rgb * M_rgb2xyz * sum / wsum) + splatScale * splats)
// with the division and clamp only when wsum != 0.
Image Develop(const Film& film, const DevelopOptions& opts, DevelopStats* stats = nullptr);
// Rows [y0, y1) of the developed image (image coordinates inside the cropped
// pixel bounds) into `out` (width * 3 floats per row), the same values as
// Develop; `stats` gets those rows' counts added. Tiles no record reached are
// not read (their pixels are 0 plus their splats).
void DevelopRows(const Film& film, const DevelopOptions& opts, int y0, int y1, float* out, DevelopStats* stats);

// Extra channels over croppedPixelBounds, row-major: "weight" (the filter
// weight sum), "count" (samples whose footprint reached the pixel), "variance"
// (of the pixel's luminance estimate, see docs/MERGING.md); the last two need
// the statistics planes.
std::vector<float> AovChannel(const Film& film, const std::string& name);

}  // namespace pbrtfilm
