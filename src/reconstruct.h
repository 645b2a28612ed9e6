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

#include "develop.h"
#include "engine_options.h"
#include "film.h"
#include "image_writer.h"
#include "memory_budget.h"
#include "partial.h"
#include "sample_reader.h"
#include "tile_scheduler.h"

namespace pbrtfilm {

// What happens to output pixels that come out NaN or infinite although every
// sample was finite (L = FLT_MAX with weight 2, +FLT_MAX and -FLT_MAX in one
// pixel, --scale 1e38): written as they are (counted and reported), set to 0,
// or an error.
enum class NonfinitePolicy { Keep, Zero, Error };
const char* NonfinitePolicyName(NonfinitePolicy p);

struct NonfiniteStats {
  uint64_t nan = 0, inf = 0;  // pixels with a NaN channel; with an infinite one (and no NaN)
  Point2i first;              // the first of them, in image coordinates
  bool zeroed = false;
};

struct ReconstructOptions {
  std::vector<std::string> inputs;  // "-" is stdin
  std::string output;                         // "-" = stdout
  std::string format;                         // --format: overrides the extension ("" = from it)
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
  std::string exrCompression;                 // "" = none
  bool allowTruncated = false;
  bool quiet = false;
  bool floatAccumulation = false;             // --precision float
  bool pbrtReplay = false;                    // --precision pbrt-v3: pbrt-v3's float film, bit for bit (replay.h)
  bool partial = false;                       // write the raw accumulators (docs/MERGING.md)
  bool progress = false;                      // progress bar on stderr (the CLI sets it on a terminal)
  std::string statsJson;                      // write run statistics here (schema pbrtfilm-stats/1); "-" = stdout
  NonfinitePolicy nonfinite = NonfinitePolicy::Keep;
  bool fsync = false;                         // fsync each output and its folder before exit 0
  bool dryRun = false;                        // validate, read the headers, estimate memory; write no image
  // --pbrt-scene: the scene file the settings came from, the resolution its
  // Film statement gives (checked against the dump's) and what it set.
  std::string sceneFile;
  std::optional<Point2i> sceneResolution;
  std::vector<std::string> sceneSettings;     // "filter mitchell ...", "splat scale 0.125 (...)"
  // RunReconstruct sets it for an image without AOVs: the image is developed
  // band by band into the writer (ReconstructResult::image stays empty; the
  // develop and non-finite counts come from a first pass over the film).
  bool streamImage = false;
  // When set, the records come from here instead of `inputs` (the public
  // API's in-memory reconstruction).
  std::function<std::unique_ptr<SampleSource>(const ReaderOptions&)> source;
  // How the engine runs (kernel ISA, tile lists, fast paths; the pixels do not
  // depend on it): the CLI and the API fill it from the environment.
  EngineOptions engine;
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
  NonfiniteStats nonfinite;
  MemoryEstimate estimate;     // --dry-run
  std::vector<InputInfo> inputs;                     // --partial: provenance
  std::vector<uint64_t> inputHashes, inputRecords;   // per input: RecordsHash and count of its records
  bool dryRun = false;
};

// Every option that can be checked without the dump (filter, table, policies,
// crop values, scales, NaN anywhere, output format combinations): throws
// UsageError naming the option.
void ValidateOptions(const ReconstructOptions& o);
// The crop window against the dump's resolution (it must cover a pixel).
void CheckCrop(const Header& dump, const std::array<float, 4>& crop);
WriteOptions WriteOptionsFor(const ReconstructOptions& o, int threads);
// Counts (and with Zero clears, with Error refuses) non-finite pixels.
NonfiniteStats ApplyNonfinitePolicy(Image& img, NonfinitePolicy policy, const std::string& output);

// The metadata keys and the warning line for non-finite output pixels.
void AddNonfiniteMetadata(Metadata& md, const NonfiniteStats& st);
std::string NonfiniteWarning(const NonfiniteStats& st, const std::string& policy);

// Record counts of binary dumps on regular files, read from the block headers.
struct DumpCounts {
  bool known = false;
  uint64_t samples = 0, splats = 0;
};
DumpCounts ScanCounts(const std::vector<std::string>& inputs);
// The peak memory a run will need: film planes (tile padding included),
// splat sums, chunks in flight, image, AOVs, write buffers.
MemoryEstimate EstimateMemory(const ReconstructOptions& o, const Header& h, const std::array<float, 4>& crop,
                              const DumpCounts& counts);

// Reads, accumulates and develops; writes nothing.
ReconstructResult Reconstruct(const ReconstructOptions& opts);
// Several films from one pass over the input (read and parsed once; each
// film classifies and splats it with its own filter and table): the inputs,
// reading and thread options of films[0] apply to all. Each film's result is
// bit-identical to its own Reconstruct.
std::vector<ReconstructResult> ReconstructFilms(const std::vector<ReconstructOptions>& films);
// The whole command: checks the output first, reconstructs, writes atomically.
ReconstructResult RunReconstruct(const ReconstructOptions& opts);
// The same for several films of one pass (ReconstructFilms): every output is
// checked and opened first; --stats-json (films[0]'s) holds one document with
// a "films" array.
std::vector<ReconstructResult> RunReconstructFilms(const std::vector<ReconstructOptions>& films);

// Human-readable report lines (counts, invalid samples) for stderr.
std::vector<std::string> ReportLines(const ReconstructResult& r, const ReconstructOptions& o);
// The --stats-json document (schema "pbrtfilm-stats/1", documented in docs/STATS.md).
std::string StatsJson(const ReconstructResult& r, const ReconstructOptions& o);
// The metadata stored in the output image.
Metadata MakeMetadata(const ReconstructResult& r, const ReconstructOptions& o);

int HardwareThreads();
uint64_t PeakRssBytes();

}  // namespace pbrtfilm
