// The pipeline, in the order pbrt-v3's SamplerIntegrator::Render runs it:
// read chunks -> bin to tiles -> AddSample per tile -> splats -> develop -> write.
#pragma once
#include <array>
#include <memory>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "film.h"
#include "image_writer.h"
#include "sample_reader.h"
#include "tile_scheduler.h"

namespace pbrtfilm {

struct ReconstructOptions {
  std::vector<std::string> inputs;  // "-" is stdin
  std::string output;
  FilterParams filter;                        // default: pbrt-v3's box, radius 0.5
  int tableSize = 16;                         // 0 = exact evaluation
  std::optional<std::array<float, 4>> crop;   // overrides the dump's crop window
  float maxSampleLuminance = std::numeric_limits<float>::infinity();
  float splatScale = 1.f;
  float scale = 1.f;
  int threads = 0;                            // 0 = all cores
  uint64_t memoryBytes = 64ull << 20;         // budget for chunks in flight
  size_t chunkRecords = 0;                    // 0 = from memoryBytes (tests set it)
  InvalidPolicy invalid = InvalidPolicy::Drop;
  InvalidPolicy negative = InvalidPolicy::Keep;
  LobePolicy lobes = LobePolicy::Pbrt;
  double lobeThreshold = 1e-2;
  std::vector<std::string> aovs;              // extra channels: "weight"
  bool half = false;
  std::string exrCompression = "none";
  bool allowTruncated = false;
  bool quiet = false;
  bool floatAccumulation = false;             // --precision float
  bool partial = false;                       // write the raw accumulators (docs/MERGING.md)
  bool progress = false;                      // progress bar on stderr (the CLI sets it on a terminal)
  std::string statsJson;                      // write run statistics here (schema pbrtfilm-stats/1)
};

struct Timings {
  double setup = 0;    // open inputs, read headers, allocate the film
  double read = 0;     // seconds spent reading (by a worker, overlapping the splat phase)
  double splat = 0;    // binning + splatting
  double develop = 0;
  double write = 0;
  double total = 0;
};

struct ReconstructResult {
  Header header;
  FilmSettings settings;
  Bounds2i croppedPixelBounds, sampleBounds;
  Image image;
  SchedulerStats stats;
  DevelopStats develop;
  ReadStats read;
  WriteStats write;
  Timings timings;
  int threads = 1;
  size_t chunkRecords = 0;
  uint64_t peakRssBytes = 0;
  uint64_t filmBytes = 0;
  std::string kernel;
  std::vector<std::pair<std::string, std::vector<float>>> aovs;
  std::shared_ptr<Film> film;  // the accumulators, kept for --partial
};

// Reads, accumulates and develops; writes nothing.
ReconstructResult Reconstruct(const ReconstructOptions& opts);
// The whole command: checks the output first, reconstructs, writes atomically.
ReconstructResult RunReconstruct(const ReconstructOptions& opts);

// Human-readable report lines (counts, invalid samples) for stderr.
std::vector<std::string> ReportLines(const ReconstructResult& r, const ReconstructOptions& o);
// The --stats-json document (schema "pbrtfilm-stats/1", documented in docs/STATS.md).
std::string StatsJson(const ReconstructResult& r, const ReconstructOptions& o);
// The metadata stored in the output image.
Metadata MakeMetadata(const ReconstructResult& r, const ReconstructOptions& o);

int HardwareThreads();
uint64_t PeakRssBytes();

}  // namespace pbrtfilm
