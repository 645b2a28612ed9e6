// Partial films: the raw accumulators of a reconstruction, written so that
// several runs (shards of a dump, crop windows of a frame, machines of a farm)
// can be summed exactly and developed once (docs/MERGING.md).
//
// Container: OpenEXR, data window = croppedPixelBounds, display window = full
// resolution. Every accumulator plane (double) is stored as two float channels
// NAME.hi = float(x) and NAME.lo = float(x - hi), so hi + lo keeps 48 bits of x;
// merging sums them in double. Attributes record resolution, crop, filter and
// every parameter, policies, colour and counts ("pbrtfilm:partial" marks the
// file, schema pbrtfilm-partial/1).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "film.h"
#include "image_writer.h"

namespace pbrtfilm {

void WritePartial(const std::string& path, const Film& film, const Metadata& md, const WriteOptions& opts);
// The same into an OutputFile opened before the work; the caller commits it.
void WritePartial(OutputFile& out, const Film& film, const Metadata& md, const WriteOptions& opts);

struct MergeResult {
  std::shared_ptr<Film> film;
  Metadata metadata;       // of the first part, with counts summed
  uint64_t samples = 0, splats = 0;
  float splatScale = 1, scale = 1;
  int parts = 0;
};

// Reads and sums partial films; refuses incompatible ones with a clear error.
MergeResult MergePartials(const std::vector<std::string>& paths);

}  // namespace pbrtfilm
