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

#include "film/film.h"
#include "image/image_writer.h"
#include "dump/sample_reader.h"

namespace pbrtfilm {

void WritePartial(const std::string& path, const Film& film, const Metadata& md, const WriteOptions& opts);
// The same into an OutputFile opened before the work; the caller commits it.
void WritePartial(OutputFile& out, const Film& film, const Metadata& md, const WriteOptions& opts);

// Where a partial film's records came from (the "pbrtfilm:provenance"
// attribute, JSON of schema pbrtfilm-provenance/1): one component per input
// of the run (a merged partial keeps the components of all its parts), with
// the order-independent hash and count of the records it consumed, the pixels
// it covers, and for a shard of `pbrtfilm split` which one of how many of what.
struct SourceComponent {
  std::string name;
  uint64_t bytes = 0, records = 0, hash = 0;
  Bounds2i window;
  SplitInfo split;
};
std::string ProvenanceJson(const std::vector<SourceComponent>& comps);

struct MergeOptions {
  bool allowDuplicates = false;  // merge parts that hold the same records over the same pixels
  bool requireComplete = false;  // an incomplete shard set is an error, not a warning
};

struct MergeResult {
  std::shared_ptr<Film> film;
  Metadata metadata;       // of the first part, with counts summed
  uint64_t samples = 0, splats = 0;
  float splatScale = 1, scale = 1;
  int parts = 0;
  std::vector<std::string> warnings;  // incomplete shard sets, parts without provenance
};

// Reads and sums partial films; refuses incompatible ones with a clear error.
// Refuses parts that hold the same records over overlapping pixels (a part
// merged twice, a shard and the dump it was cut from, shards of two different
// splits), unless opts.allowDuplicates; says when a shard set is incomplete.
MergeResult MergePartials(const std::vector<std::string>& paths, const MergeOptions& opts = {});

}  // namespace pbrtfilm
