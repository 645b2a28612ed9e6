// The settings record of a dump (format version 2, docs/SAMPLE_FORMAT.md
// "Settings record"): what film recorded the samples. One JSON object, the
// payload of a binary block of kind 128 (the first block) or the "settings"
// key of a JSON dump. Every field is optional; fields this version does not
// know are kept (the text is carried byte for byte) and reported.
#pragma once
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/errors.h"  // FloatText
#include "filter/filters.h"
#include "base/geometry.h"

namespace pbrtfilm {

struct PbrtScene;

struct RecordedSettings {
  std::string text;                               // the record as read or written (a JSON object)
  std::string renderer, rendererVersion;          // "pbrt-v3", "3.0.0 13d871f"
  std::optional<Point2i> fullResolution;
  std::optional<std::array<float, 4>> cropWindow;
  std::optional<FilterParams> filter;             // with the dialect's defaults for what is not given
  std::string filterName;                         // as the renderer names it ("sinc" for pbrt-v4's Lanczos)
  std::optional<float> splatScale;
  std::string splatScaleFrom;                     // how the renderer derived it ("1 / 16 samples per pixel (bdpt)")
  std::optional<float> scale;
  std::optional<float> maxSampleLuminance;        // infinity: the record says "no clamp" (null)
  std::optional<long long> samplesPerPixel;
  std::string sampler, integrator, sceneFile;
  std::vector<std::string> unknown;               // fields this version does not know ("denoiser", "filter.zeta")
  // Filter parameters in the renderer's own names: pbrt-v4's (xradius,
  // yradius, sigma) when the renderer is pbrt-v4, else pbrt-v3's (xwidth,
  // ywidth, alpha); B, C, tau in both.
  bool PbrtV4Names() const { return renderer.rfind("pbrt-v4", 0) == 0; }
};
using SettingsPtr = std::shared_ptr<const RecordedSettings>;

// Parses and checks a settings record; `where` prefixes errors
// ("dump.bin:56: block 1: settings" or "dump.json: settings"), which then name
// the field ("...: filter.B: expected a number, found a string").
RecordedSettings ParseSettings(const std::string& text, const std::string& where);

// A record from the values (text filled in: keys in the documented order).
struct SettingsValues {
  std::string renderer, rendererVersion;
  std::optional<Point2i> fullResolution;
  std::optional<std::array<float, 4>> cropWindow;
  std::string filterName;                               // "" = no filter recorded
  std::vector<std::pair<std::string, double>> filterParameters;  // in the renderer's names
  std::optional<float> splatScale;
  std::string splatScaleFrom;
  std::optional<float> scale, maxSampleLuminance;       // maxSampleLuminance inf = no clamp
  std::optional<long long> samplesPerPixel;
  std::string sampler, integrator, sceneFile;
};
RecordedSettings MakeSettings(const SettingsValues& v);

// The record of a pbrt scene's Film, PixelFilter, Sampler and Integrator
// (pbrtfilm annotate): the renderer "pbrt-v3" or "pbrt-v4" by its syntax.
RecordedSettings SettingsFromScene(const PbrtScene& scene, const std::string& sceneFile);

// The first field in which two records differ, as "filter: mitchell ... vs
// gaussian ...", or "" when they agree on every field.
std::string FirstDifference(const RecordedSettings& a, const RecordedSettings& b);

// One line per field for reports: {"filter", "gaussian radius 2 x 2 alpha 2"}.
std::vector<std::pair<std::string, std::string>> SettingsLines(const RecordedSettings& s);

}  // namespace pbrtfilm
