// The options of a reconstruction, grouped by the stage that reads them
// (read, film, develop, write, report); ReconstructOptions::Validate checks
// them once.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "image/display_transform.h"
#include "film/engine_options.h"
#include "film/film.h"
#include "image/image_writer.h"
#include "dump/sample_reader.h"
#include "image/verdict.h"

namespace pbrtfilm {

// What happens to output pixels that come out NaN or infinite although every
// sample was finite (L = FLT_MAX with weight 2, +FLT_MAX and -FLT_MAX in one
// pixel, --scale 1e38): written as they are (counted and reported), set to 0,
// or an error.
enum class NonfinitePolicy { Keep, Zero, Error };
const char* NonfinitePolicyName(NonfinitePolicy p);

// Where a film setting came from (settings_resolve.h).
enum class SettingSource { Default, Dump, Scene, Option };
struct SettingOrigin {
  std::string setting;      // "filter", "crop_window", "max_sample_luminance", "scale", "splat_scale"
  SettingSource source = SettingSource::Default;
  std::string detail;       // the file or the options ("dump.bin", "--radius")
};

struct NonfiniteStats {
  uint64_t nan = 0, inf = 0;  // pixels with a NaN channel; with an infinite one (and no NaN)
  Point2i first;              // the first of them, in image coordinates
  bool zeroed = false;
};

// The options of a reconstruction, grouped by the stage that reads them.
// Validate() checks everything that can be checked without the dump, once;
// the stages read their group and copy nothing back.
struct ReadOptions {
  std::vector<std::string> inputs;            // "-" is stdin
  bool allowTruncated = false;
  int threads = 0;                            // 0 = all cores
  uint64_t memoryBytes = 64ull << 20;         // budget for chunks in flight
  size_t chunkRecords = 0;                    // 0 = from memoryBytes (tests set it)
  // When set, the records come from here instead of `inputs` (the public
  // API's in-memory reconstruction).
  std::function<std::unique_ptr<SampleSource>(const ReaderOptions&)> source;
};

struct FilmOptions {
  FilterParams filter;                        // default: pbrt-v3's box, radius 0.5
  int tableSize = 16;                         // 0 = exact evaluation
  std::optional<std::array<float, 4>> crop;   // overrides the dump's crop window
  float maxSampleLuminance = std::numeric_limits<float>::infinity();
  InvalidPolicy invalid = InvalidPolicy::Drop;
  InvalidPolicy negative = InvalidPolicy::Keep;
  LobePolicy lobes = LobePolicy::Pbrt;
  double lobeThreshold = 1e-2;
  bool floatAccumulation = false;             // --precision float
  bool pbrtReplay = false;                    // --precision pbrt-v3: pbrt-v3's float film, bit for bit (replay.h)
  // --spp K: the first K camera samples of each pixel in dump order, and a
  // K/N share of the splats (sample_select.h); 0 = every record. The films
  // of one run share it.
  uint32_t sppLimit = 0;
  // N, the dump's samples per pixel (the splats' share under sppLimit); 0 =
  // the dump's settings record's, if it records one.
  uint64_t dumpSpp = 0;
  // Accumulate the two half buffers (even / odd sample index within the
  // pixel) for the reference-free error estimate (ReconstructResult::
  // errorEstimate) without writing them; --aov half and --aov variance turn
  // them on too.
  bool halfBuffers = false;
  bool WantsHalves(const std::vector<std::string>& aovs) const {
    if (halfBuffers) return true;
    for (const std::string& a : aovs)
      if (a == "half" || a == "variance") return true;
    return false;
  }
};

struct DevelopSettings {
  float splatScale = 1.f;
  float scale = 1.f;
  NonfinitePolicy nonfinite = NonfinitePolicy::Keep;
  std::vector<std::string> aovs;              // extra channels: weight, count, variance, half
};

struct OutputSettings {
  std::string output;                         // "-" = stdout
  std::string format;                         // --format: overrides the extension ("" = from it)
  bool half = false;
  std::string exrCompression;                 // "" = none
  bool partial = false;                       // write the raw accumulators (docs/MERGING.md)
  bool fsync = false;                         // fsync each output and its folder before exit 0
  DisplayTransform display;                   // --exposure, --tonemap (display_transform.h)
  // RunReconstruct sets it: the result keeps the film undeveloped and the
  // writer develops it (film_output.h WriteFilm: band by band where it can,
  // so the whole image is never held).
  bool deferDevelop = false;
};

struct ReportSettings {
  bool quiet = false;
  bool progress = false;                      // progress bar on stderr (the CLI sets it on a terminal)
  std::string statsJson;                      // write run statistics here (schema pbrtfilm-stats/1); "-" = stdout
  bool dryRun = false;                        // validate, read the headers, estimate memory; write no image
  // --pbrt-scene: the scene file the settings came from, the resolution its
  // Film statement gives (checked against the dump's) and what it set.
  std::string sceneFile;
  std::optional<Point2i> sceneResolution;
  std::vector<std::string> sceneSettings;     // "filter mitchell ...", "splat scale 0.125 (...)"
  std::string reference;                      // --reference REF.exr|pfm: each film's error against it
  // Where each film setting came from, and the dump's own record (if any).
  std::vector<SettingOrigin> origins;
  std::shared_ptr<const RecordedSettings> dumpSettings;
  SettingSource Origin(const std::string& setting) const {
    for (const SettingOrigin& g : origins)
      if (g.setting == setting) return g.source;
    return SettingSource::Default;
  }
  // Whether the run looks at the records' extent for the findings
  // (settings_resolve.h): when the command resolved its settings and the
  // filter is the built-in default.
  bool GatherEvidence() const { return !origins.empty() && Origin("filter") == SettingSource::Default; }
  VerdictOptions verdict;                     // its thresholds (verdict.h); none: figures only
};

struct ReconstructOptions {
  ReadOptions read;
  FilmOptions film;
  DevelopSettings develop;
  OutputSettings write;
  ReportSettings report;
  // How the engine runs (kernel ISA, tile lists, fast paths; the pixels do
  // not depend on it): the CLI and the API fill it from the environment, once.
  EngineOptions engine;
  // Every option that can be checked without the dump (filter, table,
  // policies, crop values, scales, NaN anywhere, output format combinations):
  // throws UsageError naming the option.
  void Validate() const;
  bool WantsHalves() const { return film.WantsHalves(develop.aovs); }
};

// The writer's options of a run (its threads for the writer's bands).
WriteOptions WriteOptionsFor(const ReconstructOptions& o, int threads);

}  // namespace pbrtfilm
