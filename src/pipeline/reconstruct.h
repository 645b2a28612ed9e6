// The pipeline, in the order pbrt-v3's SamplerIntegrator::Render runs it:
// read chunks -> bin to tiles -> AddSample per tile -> splats -> develop -> write.
#pragma once
#include <array>
#include <functional>
#include <memory>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "image/develop.h"
#include "film/engine_options.h"
#include "film/film.h"
#include "pipeline/reconstruct_options.h"
#include "pipeline/reconstruct_result.h"
#include "pipeline/sample_select.h"
#include "image/reference_error.h"
#include "pipeline/settings_resolve.h"
#include "image/image_writer.h"
#include "base/memory_budget.h"
#include "image/partial.h"
#include "dump/sample_reader.h"
#include "film/tile_scheduler.h"

namespace pbrtfilm {

// The crop window against the dump's resolution (it must cover a pixel).
void CheckCrop(const Header& dump, const std::array<float, 4>& crop);


// Record counts of binary dumps on regular files, read from the block headers.
struct DumpCounts {
  bool known = false;
  uint64_t samples = 0, splats = 0;
  // The film tiles the camera samples reach (ReachedTiles), when counted:
  // only those cost memory (tiles are faulted in on first touch).
  std::optional<uint64_t> reachedTiles;
};
DumpCounts ScanCounts(const std::vector<std::string>& inputs);
// The tiles of a film over `cpb` that the camera samples of the inputs reach
// with a footprint of `radius`, from one read of the dumps (any record with a
// finite pFilm counts, whatever its L: a bound on what the film touches);
// nullopt unless every input is a regular file (stdin and FIFOs are read once).
std::optional<uint64_t> ReachedTiles(const ReadOptions& o, const Bounds2i& cpb, Point2f radius);
// The peak memory a run will need: film planes (tile padding included),
// splat sums, chunks in flight, image, AOVs, write buffers.
MemoryEstimate EstimateMemory(const ReconstructOptions& o, const Header& h, const std::array<float, 4>& crop,
                              const DumpCounts& counts);

// Reads, accumulates and develops; writes nothing.
ReconstructResult Reconstruct(const ReconstructOptions& opts);
// Several films from one pass over the input (read, parsed, classified and
// listed once, by the widest footprint; each film's kernel accumulates the
// lists with its own filter and table: TileScheduler): the inputs, reading,
// thread and engine options of films[0] apply to all, and the films must
// share their crop and --invalid/--negative policies. Each film's result is
// bit-identical to its own Reconstruct.
std::vector<ReconstructResult> ReconstructFilms(const std::vector<ReconstructOptions>& films);
// The films resolved from the dump's header and settings, without reading a
// record (--dry-run; RunReconstructFilms writes nothing then).
std::vector<ReconstructResult> DryRunFilms(const std::vector<ReconstructOptions>& films);
// The error estimate from a film's half buffers (none with fewer than two
// camera samples in every pixel: a half is then empty).
ErrorEstimate HalfEstimate(const ReconstructResult& res, const Image& img);

int HardwareThreads();
uint64_t PeakRssBytes();

}  // namespace pbrtfilm

