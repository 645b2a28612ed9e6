// The developed image (develop.h, and the replay of pbrt-v3's film): what the
// writers take.
#pragma once
#include <vector>

#include "base/geometry.h"
#include "dump/samples.h"

namespace pbrtfilm {

// croppedPixelBounds of the full frame, row-major, RGB float.
struct Image {
  Point2i fullResolution;
  Bounds2i dataWindow;
  std::vector<float, DefaultInitAllocator<float>> rgb;  // every value written by its producer
  int Width() const { return dataWindow.Width(); }
  int Height() const { return dataWindow.Height(); }
};

}  // namespace pbrtfilm
