// Where a run's film settings come from, in order: an option given on the
// command line, then the --pbrt-scene file and the dump's settings record
// (docs/SAMPLE_FORMAT.md), which must agree where both say something unless
// --prefer-settings names the one that wins, then the built-in defaults
// (pbrt-v3's box 0.5, splat scale 1, ...). Each resolved setting keeps its
// source for the summary, --stats-json and the image metadata; what the
// dumps show against settings that are only defaults is reported as
// findings (warnings).
#pragma once
#include <algorithm>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "dump/dump_settings.h"
#include "pipeline/reconstruct_options.h"

namespace pbrtfilm {

struct PbrtScene;

struct SettingsInputs {
  SettingsPtr dump;                 // the inputs' record (they agree), or null
  std::string dumpName;             // the first input, for messages
  const PbrtScene* scene = nullptr;  // --pbrt-scene
  std::string sceneFile;
  std::vector<std::string> given;   // the setting options given ("--filter", "--crop", ...)
  std::string prefer;               // --prefer-settings: "" (disagreement is an error), "scene" or "dump"
};

// Sets o's crop, luminance clamp, scale and splat scale (where no option
// gave them), the scene's resolution to check, and the report's origins and
// scene lines. Returns the filter the command's filter options build on (the
// scene's or the dump's), or nullopt for the built-in default. Throws
// InputError when the scene and the dump disagree (naming both values),
// UsageError when a splat scale is needed and known from nowhere.
std::optional<FilterParams> ResolveSettings(const SettingsInputs& in, ReconstructOptions& o);

// The options that state a film setting, in one list: the filter's
// (--filter, the radii, each filter parameter of filters.h and --sigma), then
// --crop, --max-sample-luminance, --scale, --splat-scale.
const std::vector<std::string>& SettingOptions();
bool IsFilterOption(const std::string& opt);

// The filter's origin once the command's filter options are applied: an
// option when one was given (on top of what it built on).
void SetFilterOrigin(ReconstructOptions& o, const std::vector<std::string>& given);

// The inputs' header (and settings record) before the run. Regular files
// are read again by the run; when some input is stdin or a FIFO, the stream
// is opened here once and handed to the run through read.source.
Header ProbeInputs(ReadOptions& read);

// What the records show against the settings the run assumed.
struct Evidence {
  uint64_t samples = 0, splats = 0;
  uint64_t outOfReach = 0;           // camera samples whose footprint reaches no pixel of the assumed film
  Point2f lo{0.f, 0.f}, hi{0.f, 0.f};  // extent of the finite camera samples' pFilm
  bool haveExtent = false;
  void Add(float x, float y) {
    if (!haveExtent) lo = hi = {x, y};
    lo = {std::min(lo.x, x), std::min(lo.y, y)};
    hi = {std::max(hi.x, x), std::max(hi.y, y)};
    haveExtent = true;
  }
};
// The warnings: splats with a built-in splat scale, and where the filter is
// the built-in default (the records' extent was gathered), samples that
// reach farther than it can use and samples that cover only part of an
// uncropped film. Each names the option that states the choice.
std::vector<std::string> Findings(const Evidence& e, const ReconstructOptions& o, const Header& h,
                                  const Bounds2i& croppedPixelBounds, const Bounds2i& sampleBounds);

const char* SettingSourceName(SettingSource s);

}  // namespace pbrtfilm
