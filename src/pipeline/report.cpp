#include "pipeline/report.h"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "pipeline/json_util.h"
#include "base/memory_budget.h"
#include "image/partial.h"
#include "dump/dump_settings.h"
#include "pbrtfilm/version.h"

namespace pbrtfilm {

void AddNonfiniteMetadata(Metadata& md, const NonfiniteStats& st) {
  md.strings.push_back({"nonfinite_nan_pixels", std::to_string(st.nan)});
  md.strings.push_back({"nonfinite_inf_pixels", std::to_string(st.inf)});
}


std::string NonfiniteWarning(const NonfiniteStats& st, const std::string& policy) {
  const uint64_t n = st.nan + st.inf;
  return std::to_string(n) + " output pixel" + (n == 1 ? " is" : "s are") + " non-finite although every sample was " +
         "finite (overflow): NaN " + std::to_string(st.nan) + ", Inf " + std::to_string(st.inf) + ", first at (" +
         std::to_string(st.first.x) + ", " + std::to_string(st.first.y) + "); " +
         (st.zeroed ? "written as 0 (--nonfinite zero)" : "written as they are (--nonfinite " + policy + ")");
}


static nlohmann::json Num(float v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}



Verdict FilmVerdict(const ReconstructResult& r, const ReconstructOptions& o) {
  return r.error.have ? Judge(r.error.diff, o.report.verdict) : Verdict{};
}

// Half buffers: the reference-free estimate (sample_select.h), null without them.
static nlohmann::json EstimateJson(const ReconstructResult& r, const ReconstructOptions& o) {
  using json = nlohmann::json;
  if (!o.WantsHalves() || o.film.pbrtReplay || o.write.partial) return nullptr;
  const ErrorEstimate& e = r.errorEstimate;
  return {{"estimator", "half-buffers"},
          {"mse", e.have ? json(e.mse) : json(nullptr)},
          {"rmse", e.have ? json(e.rmse) : json(nullptr)},
          {"rel_mse", e.have ? json(e.relMse) : json(nullptr)},
          {"values", e.values},
          {"nonfinite_values", e.nonfinite},
          {"pixels_half_empty", e.pixelsHalfEmpty},
          {"unavailable", e.have ? json(nullptr) : json(e.unavailable)}};
}

// --spp K: what the selection kept, null without it.
static nlohmann::json SppJson(const ReconstructResult& r) {
  using json = nlohmann::json;
  if (!r.spp.limit) return nullptr;
  return {{"limit", r.spp.limit},
          {"dump_spp", r.spp.dumpSpp ? json(r.spp.dumpSpp) : json(nullptr)},
          {"max_samples_per_pixel", r.spp.maxSamplesPerPixel},
          {"samples_left_out", r.spp.samplesLeftOut},
          {"splats_left_out", r.spp.splatsLeftOut},
          {"samples_unindexed", r.spp.unindexed},
          {"splat_scale_factor", r.spp.splatScaleFactor},
          {"splat_scale", r.developSplatScale}};
}

// --reference: the figures (null where nothing was comparable) and the verdict.
static nlohmann::json ErrorJson(const ReconstructResult& r, const ReconstructOptions& o) {
  using json = nlohmann::json;
  if (!r.error.have) return nullptr;
  const ErrorStats& e = r.error;
  const bool c = e.Comparable();
  const Verdict v = FilmVerdict(r, o);
  return {{"reference", e.reference},
          {"rmse", c ? json(e.rmse) : json(nullptr)},
          {"rel_mse", c ? json(e.relMse) : json(nullptr)},
          {"max_abs", c ? json(e.maxAbs) : json(nullptr)},
          {"max_at", c ? json({e.maxX, e.maxY}) : json(nullptr)},
          {"values", e.values},
          {"nonfinite_values", e.nonfinite},
          {"nonfinite_mismatch", e.diff.mismatch},
          {"pixels_failing", o.report.verdict.rules.fail.on ? json(e.diff.failing) : json(nullptr)},
          {"pixels_warning", o.report.verdict.rules.warn.on ? json(e.diff.warning) : json(nullptr)},
          {"verdict", v.Name()},
          {"reasons", v.Reasons()}};
}

const char* const kStatsSchema = "pbrtfilm-stats/1";

std::string StatsJson(const ReconstructResult& r, const ReconstructOptions& o) {
  using nlohmann::json;
  const FilterParams& f = o.film.filter;
  json filter = {{"name", FilterName(f.kind)}, {"xradius", f.radius.x}, {"yradius", f.radius.y}};
  for (auto& [name, value] : FilterParamValues(f)) filter[name] = value;
  const double busy = r.timings.total > 0 ? r.timings.total : 1;
  json j = {
      {"schema", kStatsSchema},
      {"version", PBRTFILM_VERSION},
      {"inputs", o.read.inputs},
      {"output", o.write.output},
      {"settings",
       {{"filter", filter},
        {"filter_table", o.film.tableSize == 0 ? json("exact") : json(o.film.tableSize)},
        {"crop_window", r.settings.crop},
        {"max_sample_luminance", Num(o.film.maxSampleLuminance)},
        {"splat_scale", o.develop.splatScale},
        {"scale", o.develop.scale},
        {"invalid", InvalidPolicyName(o.film.invalid)},
        {"negative", InvalidPolicyName(o.film.negative)},
        {"negative_lobes", LobePolicyName(o.film.lobes)},
        {"precision", o.film.pbrtReplay ? "pbrt-v3" : o.film.floatAccumulation ? "float" : "double"},
        {"lobe_threshold", o.film.lobeThreshold},
        {"aov", o.develop.aovs},
        {"threads", r.threads},
        {"chunk_records", r.chunkRecords},
        {"kernel", r.kernel},
        {"half", o.write.half},
        {"exr_compression", o.write.exrCompression.empty() ? std::string("none") : o.write.exrCompression},
        {"nonfinite", NonfinitePolicyName(o.develop.nonfinite)},
        {"fsync", o.write.fsync},
        {"dry_run", o.report.dryRun},
        {"scene", o.report.sceneFile.empty() ? json(nullptr) : json({{"file", o.report.sceneFile}, {"settings", o.report.sceneSettings}})}}},
      {"image",
       {{"full_resolution", {r.header.fullResolution.x, r.header.fullResolution.y}},
        {"color", ColorSpaceName(r.header.color)},
        {"cropped_pixel_bounds", BoundsJson(r.croppedPixelBounds)},
        {"sample_bounds", BoundsJson(r.sampleBounds)}}},
      {"counts",
       {{"samples", r.stats.samples},
        {"splats", r.stats.splats},
        {"samples_invalid", InvalidJson(r.stats.sampleInvalid)},
        {"splats_invalid", InvalidJson(r.stats.splatInvalid)},
        {"samples_zeroed", r.stats.samplesZeroed},
        {"samples_out_of_reach", r.stats.sampleInvalid.OutOfReach()},
        {"splats_outside_crop", r.stats.splatsOutside},
        {"zero_weight_pixels", r.develop.zeroWeightPixels},
        {"negative_weight_pixels", r.develop.negativeWeightPixels},
        {"fragile_pixels", r.develop.fragilePixels},
        {"fragile_repaired", r.develop.fragileRepaired},
        {"fragile_unresolved", r.develop.fragileUnresolved},
        {"overflow_pixels", r.develop.overflowPixels},
        {"truncated_records_lost", r.read.truncatedRecordsLost},
        {"blocks", r.read.blocks},
        {"half_overflow", r.write.halfOverflow},
        {"nan_written_as_zero", r.write.nanWritten},
        {"nonfinite_nan_pixels", r.nonfinite.nan},
        {"nonfinite_inf_pixels", r.nonfinite.inf}}},
      {"timings_s",
       {{"setup", r.timings.setup},
        {"read", r.timings.read},
        {"bin", r.stats.binSeconds},
        {"accumulate", r.stats.accumulateSeconds},
        {"splat", r.stats.accumulateSeconds},  // the old name of "accumulate", kept for existing scripts
        {"splats", r.stats.splatsSeconds},
        {"develop", r.timings.develop},
        {"write", r.timings.write},
        {"total", r.timings.total}}},
      {"throughput",
       {{"bytes_read", r.read.bytes},
        {"records_per_second", double(r.stats.samples + r.stats.splats) / busy},
        {"megabytes_per_second", double(r.read.bytes) / 1e6 / busy}}},
      {"error", ErrorJson(r, o)},
      {"error_estimate", EstimateJson(r, o)},
      {"spp", SppJson(r)},
      {"memory", {{"peak_rss_bytes", r.peakRssBytes}, {"film_bytes", r.filmBytes},
                  {"chunk_bytes", uint64_t(r.chunkRecords) * sizeof(Record)},
                  {"estimated_peak_bytes", r.estimate.Total()}}},
      {"warnings", r.read.warnings}};
  j["settings_sources"] = SettingsSourcesJson(o);
  j["dump_settings"] = o.report.dumpSettings ? json::parse(o.report.dumpSettings->text) : json(nullptr);
  j["findings"] = SettingsFindings(r, o);
  return j.dump(2) + "\n";
}

nlohmann::json SettingsSourcesJson(const ReconstructOptions& o) {
  nlohmann::json j = nlohmann::json::object();
  for (const SettingOrigin& g : o.report.origins) {
    nlohmann::json e = {{"source", SettingSourceName(g.source)}};
    if (!g.detail.empty()) e["from"] = g.detail;
    j[g.setting] = e;
  }
  return j;
}

std::vector<std::string> SettingsFindings(const ReconstructResult& r, const ReconstructOptions& o) {
  if (o.report.origins.empty() || r.dryRun || o.film.pbrtReplay) return {};
  Evidence e = r.evidence;
  e.samples = r.stats.samples;
  e.splats = r.stats.splats;
  e.outOfReach = r.stats.sampleInvalid.OutOfReach();
  return Findings(e, o, r.header, r.croppedPixelBounds, r.sampleBounds);
}

// "filter gaussian radius 2 x 2 alpha 2 (dump a.bin), ...": each setting and where it came from.
static std::string SettingsLine(const ReconstructResult& r, const ReconstructOptions& o) {
  std::string l = "settings:";
  for (const SettingOrigin& g : o.report.origins) {
    std::string v;
    if (g.setting == "filter") v = "filter " + DescribeFilter(o.film.filter);
    if (g.setting == "crop_window") {
      const auto& c = r.settings.crop;
      v = "crop window " + FloatText(c[0]) + " " + FloatText(c[1]) + " " + FloatText(c[2]) + " " + FloatText(c[3]);
    }
    if (g.setting == "max_sample_luminance") v = "max sample luminance " + FloatText(o.film.maxSampleLuminance);
    if (g.setting == "scale") v = "scale " + FloatText(o.develop.scale);
    if (g.setting == "splat_scale") v = "splat scale " + FloatText(o.develop.splatScale);
    l += (l.size() > 9 ? "; " : " ") + v + " (" + SettingSourceName(g.source) + (g.detail.empty() ? "" : " " + g.detail) + ")";
  }
  return l;
}

static std::string InvalidSummary(const char* what, const InvalidStats& s) {
  std::ostringstream o;
  o << s.Total() << " invalid " << what << ":";
  for (int c = 0; c < kInvalidOutside; ++c) {
    if (!s.count[c]) continue;
    o << " " << InvalidClassName(c) << " " << s.count[c] << " (first at";
    for (uint64_t i : s.first[c]) o << " " << i;
    o << ")";
  }
  return o.str();
}

std::vector<std::string> ReportLines(const ReconstructResult& r, const ReconstructOptions& o) {
  std::vector<std::string> lines;
  for (auto& w : r.read.warnings) lines.push_back("warning: " + w);
  if (r.stats.sampleInvalid.Total())
    lines.push_back("warning: " + InvalidSummary("camera samples", r.stats.sampleInvalid) + "; --invalid " +
                    InvalidPolicyName(o.film.invalid) + ", --negative " + InvalidPolicyName(o.film.negative) + " (" +
                    std::to_string(r.stats.samplesZeroed) + " kept with L = 0)");
  if (r.stats.splatInvalid.Total())
    lines.push_back("warning: " + InvalidSummary("splats", r.stats.splatInvalid) + " (dropped, as pbrt-v3 does)");
  if (r.develop.fragilePixels)
    lines.push_back("warning: " + std::to_string(r.develop.fragilePixels) +
                    " pixels have a weight sum near zero or negative (negative filter lobes); " +
                    (o.film.lobes == LobePolicy::Positive
                         ? std::to_string(r.develop.fragileRepaired) + " developed from the positive part of the filter, " +
                               std::to_string(r.develop.fragileUnresolved) + " had no positive weight (written as 0)"
                         : std::string("kept as pbrt-v3 does (--negative-lobes positive repairs them)")));
  if (r.develop.overflowPixels)
    lines.push_back("warning: " + std::to_string(r.develop.overflowPixels) +
                    " pixels overflowed pbrt-v3's float sums (inf or NaN); written as pbrt-v3 writes them "
                    "(0 where its clamp meets a NaN); the default precision sums them exactly");
  if (r.write.halfOverflow)
    lines.push_back("warning: " + std::to_string(r.write.halfOverflow) + " values above 65504 clamped for half output");
  if (r.nonfinite.nan + r.nonfinite.inf)
    lines.push_back("warning: " + NonfiniteWarning(r.nonfinite, NonfinitePolicyName(o.develop.nonfinite)));
  if (r.write.nanWritten)
    lines.push_back("warning: " + std::to_string(r.write.nanWritten) + " NaN values written as 0");
  if (r.dryRun) {
    std::ostringstream d;
    d << "dry run: " << r.header.fullResolution.x << " x " << r.header.fullResolution.y << ", "
      << ColorSpaceName(r.header.color) << ", crop [" << r.settings.crop[0] << " " << r.settings.crop[1] << " "
      << r.settings.crop[2] << " " << r.settings.crop[3] << "] -> pixels x [" << r.croppedPixelBounds.pMin.x << ", "
      << r.croppedPixelBounds.pMax.x << ") y [" << r.croppedPixelBounds.pMin.y << ", " << r.croppedPixelBounds.pMax.y
      << "), sample bounds x [" << r.sampleBounds.pMin.x << ", " << r.sampleBounds.pMax.x << ") y ["
      << r.sampleBounds.pMin.y << ", " << r.sampleBounds.pMax.y << "); " << FilterName(o.film.filter.kind) << " radius "
      << o.film.filter.radius.x << " x " << o.film.filter.radius.y << ", table "
      << (o.film.tableSize ? std::to_string(o.film.tableSize) : std::string("exact")) << ", " << r.threads << " threads";
    lines.push_back(d.str());
    if (!o.report.sceneFile.empty()) {
      std::string l = "dry run: settings from " + o.report.sceneFile + ":";
      for (size_t i = 0; i < o.report.sceneSettings.size(); ++i) l += (i ? "; " : " ") + o.report.sceneSettings[i];
      lines.push_back(l);
    }
    lines.push_back("dry run: estimated peak memory " + FormatBytes(r.estimate.Total()) + " (process " +
                    FormatBytes(r.estimate.baseline) + " + " + r.estimate.Describe() + "); this process may use " +
                    FormatBytes(ProcessMemoryLimit().bytes) + "; nothing written");
    return lines;
  }
  if (!o.report.sceneFile.empty()) {
    std::string l = "settings from " + o.report.sceneFile + ":";
    for (size_t i = 0; i < o.report.sceneSettings.size(); ++i) l += (i ? "; " : " ") + o.report.sceneSettings[i];
    lines.push_back(l);
  }
  if (!o.report.origins.empty()) lines.push_back(SettingsLine(r, o));
  for (const std::string& f : SettingsFindings(r, o)) lines.push_back("warning: " + f);
  std::ostringstream s;
  s << r.stats.samples << " camera sample" << (r.stats.samples == 1 ? "" : "s");
  if (r.stats.sampleInvalid.OutOfReach())
    s << " (" << r.stats.sampleInvalid.OutOfReach() << " out of reach of this filter and crop)";
  s << ", " << r.stats.splats << " splat" << (r.stats.splats == 1 ? "" : "s") << " -> " << o.write.output << " ("
    << (o.write.partial ? "partial film " : "") << r.croppedPixelBounds.Width() << " x " << r.croppedPixelBounds.Height()
    << " of " << r.header.fullResolution.x << " x "
    << r.header.fullResolution.y << ", " << FilterName(o.film.filter.kind) << ", " << r.threads << " threads, "
    << r.timings.total << " s)";
  lines.push_back(s.str());
  if (r.error.have) {
    std::ostringstream e;
    if (r.error.Comparable())
      e << "error against " << r.error.reference << ": RMSE " << r.error.rmse << ", relMSE " << r.error.relMse
        << ", max " << r.error.maxAbs << " at (" << r.error.maxX << ", " << r.error.maxY << ")";
    else
      e << "error against " << r.error.reference << ": none (nothing comparable)";
    if (r.error.nonfinite) e << "; " << r.error.nonfinite << " non-finite values not compared";
    lines.push_back(e.str());
  }
  if (r.spp.limit) {
    std::ostringstream e;
    e << "--spp " << r.spp.limit << ": the first " << r.spp.limit << " camera samples of each pixel ("
      << r.spp.samplesLeftOut << " left out; the dump has up to " << r.spp.maxSamplesPerPixel << " per pixel)";
    if (r.stats.splats || r.spp.splatsLeftOut)
      e << ", " << r.stats.splats << " of " << (r.stats.splats + r.spp.splatsLeftOut) << " splats at splat scale "
        << r.developSplatScale;
    lines.push_back(e.str());
  }
  if (o.WantsHalves() && !o.film.pbrtReplay && !o.write.partial) {
    const ErrorEstimate& e = r.errorEstimate;
    std::ostringstream t;
    if (e.have)
      t << "error estimate (half buffers, no reference): RMSE " << e.rmse << ", relMSE " << e.relMse;
    else
      t << "error estimate (half buffers): none (" << e.unavailable << ")";
    lines.push_back(t.str());
  }
  return lines;
}

Metadata MakeMetadata(const ReconstructResult& r, const ReconstructOptions& o) {
  Metadata md;
  const FilterParams& f = o.film.filter;
  md.strings.push_back({"version", PBRTFILM_VERSION});
  md.strings.push_back({"filter", FilterName(f.kind)});
  for (auto& kv : FilterMetadataFloats(f)) md.floats.push_back(kv);
  md.strings.push_back({"filter_table", o.film.tableSize == 0 ? std::string("exact") : std::to_string(o.film.tableSize)});
  md.strings.push_back({"color", ColorSpaceName(r.header.color)});
  md.floats.push_back({"max_sample_luminance", o.film.maxSampleLuminance});
  md.floats.push_back({"splat_scale", o.develop.splatScale});
  md.floats.push_back({"scale", o.develop.scale});
  md.strings.push_back({"precision", o.film.pbrtReplay ? "pbrt-v3" : o.film.floatAccumulation ? "float" : "double"});
  md.strings.push_back({"invalid_policy", InvalidPolicyName(o.film.invalid)});
  md.strings.push_back({"negative_policy", InvalidPolicyName(o.film.negative)});
  md.strings.push_back({"samples", std::to_string(r.stats.samples)});
  md.strings.push_back({"splats", std::to_string(r.stats.splats)});
  md.strings.push_back({"rejected_samples", std::to_string(r.stats.sampleInvalid.Total())});
  md.strings.push_back({"rejected_splats", std::to_string(r.stats.splatInvalid.Total())});
  for (int c = 0; c < kInvalidOutside; ++c)
    md.strings.push_back({std::string("invalid_") + InvalidClassName(c),
                          std::to_string(r.stats.sampleInvalid.count[c] + r.stats.splatInvalid.count[c])});
  md.strings.push_back({"out_of_reach_samples", std::to_string(r.stats.sampleInvalid.OutOfReach())});
  md.strings.push_back({"zero_weight_pixels", std::to_string(r.develop.zeroWeightPixels)});
  md.strings.push_back({"negative_weight_pixels", std::to_string(r.develop.negativeWeightPixels)});
  md.strings.push_back({"fragile_pixels", std::to_string(r.develop.fragilePixels)});
  md.strings.push_back({"negative_lobes_policy", LobePolicyName(o.film.lobes)});
  md.strings.push_back({"nonfinite_policy", NonfinitePolicyName(o.develop.nonfinite)});
  md.floats.push_back({"lobe_threshold", float(o.film.lobeThreshold)});
  if (!o.report.origins.empty()) md.strings.push_back({"settings_sources", SettingsSourcesJson(o).dump()});
  if (o.report.dumpSettings) md.strings.push_back({"dump_settings", o.report.dumpSettings->text});
  if (!o.report.sceneFile.empty()) {
    md.strings.push_back({"scene", o.report.sceneFile});
    std::string all;
    for (size_t i = 0; i < o.report.sceneSettings.size(); ++i) all += (i ? "; " : "") + o.report.sceneSettings[i];
    md.strings.push_back({"scene_settings", all});
  }
  if (o.write.partial) {
    std::vector<SourceComponent> comps;
    for (size_t i = 0; i < r.inputs.size(); ++i)
      comps.push_back({r.inputs[i].name, r.inputs[i].bytes, r.inputRecords[i], r.inputHashes[i],
                       r.croppedPixelBounds, r.inputs[i].split});
    md.strings.push_back({"provenance", ProvenanceJson(comps)});
  }
  AddNonfiniteMetadata(md, r.nonfinite);
  std::ostringstream crop;
  crop << r.settings.crop[0] << " " << r.settings.crop[1] << " " << r.settings.crop[2] << " " << r.settings.crop[3];
  md.strings.push_back({"crop_window", crop.str()});
  return md;
}


std::string StatsDocument(const std::vector<ReconstructResult>& rs, const std::vector<ReconstructOptions>& films) {
  if (rs.size() == 1) return StatsJson(rs[0], films[0]);
  nlohmann::json all = {{"schema", kStatsSchema}, {"version", PBRTFILM_VERSION}, {"inputs", films[0].read.inputs}};
  all["films"] = nlohmann::json::array();
  for (size_t k = 0; k < rs.size(); ++k) all["films"].push_back(nlohmann::json::parse(StatsJson(rs[k], films[k])));
  return all.dump(2) + "\n";
}

}  // namespace pbrtfilm
