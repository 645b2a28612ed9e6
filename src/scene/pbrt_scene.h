// The film and filter settings of a pbrt scene file (--pbrt-scene): the
// statements before WorldBegin, tokenised and parsed as pbrt-v3's parser does
// (src/core/parser.cpp): quoted strings with escapes, [ ] lists, # comments,
// statements over several lines, "type name" parameters with a single value or
// a list. The world block is not read (pbrt-v3 takes the film, filter, sampler
// and integrator from the statements before it), and neither are the files it
// includes. pbrt-v4 scenes (Film "rgb"/"gbuffer"/"spectral", xradius/yradius,
// sigma; "sinc" for the Lanczos-windowed sinc, as pbrt-v3) are read with pbrt-v4's names and defaults where the filter is
// the same function (docs/SCENE.md).
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "filter/filters.h"

namespace pbrtfilm {

// What is read of a scene: at most this much of each file (its statements up
// to WorldBegin must lie within it) and this much in all, Include files
// counted; Include nests at most 32 deep; only regular files are read.
constexpr uint64_t kMaxSceneFileBytes = uint64_t(256) << 20;
constexpr uint64_t kMaxSceneBytes = uint64_t(1) << 30;

struct PbrtScene {
  std::string file;
  int pbrtVersion = 3;                            // 4 when the scene uses pbrt-v4's names
  // Film
  int xresolution = 1280, yresolution = 720;      // pbrt's defaults
  bool haveResolution = false;                    // a Film statement named either
  std::optional<std::array<float, 4>> cropWindow; // x0 x1 y0 y1, ordered and clamped as pbrt-v3 does
  std::optional<float> maxSampleLuminance, scale;
  // PixelFilter: the filter with pbrt's defaults for its name and the scene's parameters
  FilterParams filter;
  bool haveFilter = false;                        // a PixelFilter statement (else pbrt's default box)
  std::string filterName = "box";                 // as written
  // Sampler and Integrator, for the splat scale pbrt passes to Film::WriteImage
  std::string sampler = "halton", integrator = "path";
  long long samplesPerPixel = 16;                 // after the sampler's own rounding
  std::optional<float> splatScale;                // empty: not known from the scene (mlt; bdpt of pbrt-v4)
  std::string splatScaleWhy;                      // how it was derived, or why it is unknown
  std::vector<std::string> notes;                 // "scene.pbrt:3: Film: \"string filename\" ignored ..."
};

// Parses the scene; throws InputError "FILE:LINE: message" for a file that
// cannot be read or a statement that cannot be parsed, or settings pbrtfilm
// cannot reproduce (sppm; pbrt-v4's maxcomponentvalue).
PbrtScene ReadPbrtScene(const std::string& path);
// The same from text in memory (tests); `name` is used in messages and
// Include paths resolve from its folder.
PbrtScene ParsePbrtScene(const std::string& text, const std::string& name);

struct ReconstructOptions;
// Sets the options from the scene alone (no dump record): ResolveSettings
// (settings_resolve.h) with the scene as the only source besides the options
// in `given`, and the filter set unless a filter option is in `given`.
void ApplyPbrtScene(const PbrtScene& scene, const std::string& file, const std::vector<std::string>& given,
                    ReconstructOptions& o);

}  // namespace pbrtfilm
