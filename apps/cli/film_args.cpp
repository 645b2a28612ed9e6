#include "film_args.h"

#include <cstdio>
#include <cstdlib>
#include <map>

#include "film/accumulate_kernel.h"
#include "base/errors.h"
#include "base/output_file.h"
#include "scene/pbrt_scene.h"
#include "pipeline/reconstruct.h"
#include "pipeline/settings_resolve.h"

namespace pbrtfilm::cli {

void AddFilmOptions(CLI::App* r, ReconstructArgs& a) {
  AddFilterOptions(r, a.filter);
  r->add_option("--pbrt-scene", a.scene,
                "Take the film, filter and splat-scale settings from the pbrt scene the dump was rendered from "
                "(pbrt-v3 or pbrt-v4 syntax); options given here override it");
  r->add_option("--prefer-settings", a.prefer,
                "When the --pbrt-scene file and the dump's settings record disagree (an error by default): which "
                "one wins, scene or dump")
      ->check(CLI::IsMember({"scene", "dump"}));
  r->add_option("--filter-table", a.table, "Table bins per axis (default 16, pbrt-v3's) or 'exact'");
  r->add_option("--crop", a.crop, "Crop window x0 x1 y0 y1 in [0,1], overrides the dump's")->expected(4);
  r->add_option("--max-sample-luminance", a.o.film.maxSampleLuminance, "Clamp each sample's luminance (default inf)");
  r->add_option("--splat-scale", a.o.develop.splatScale, "Scale applied to splats (default 1)");
  r->add_option("--scale", a.o.develop.scale, "Scale applied to the whole image (default 1)");
  r->add_option("--invalid", a.invalid,
                "NaN/Inf samples: drop (default), zero (pbrt-v3's integrator: L = 0, weight kept) or error (records out "
                "of reach of the filter and crop are not invalid: counted, never an error)")
      ->check(CLI::IsMember({"drop", "zero", "error"}));
  r->add_option("--negative", a.negative,
                "Samples with a negative L channel or weight: keep (default, as pbrt-v3's film), drop, zero or error")
      ->check(CLI::IsMember({"keep", "drop", "zero", "error"}));
  r->add_flag("--allow-truncated", a.o.read.allowTruncated, "Accept a dump cut off inside a block, keep its complete records");
}

namespace {

// The film settings: options, then the --pbrt-scene file and the dump's
// settings record (read here, before the run), then the built-in defaults.
void ResolveFilmSettings(ReconstructArgs& a, CLI::App& sub) {
  std::optional<PbrtScene> sc;
  SettingsInputs in;
  if (!a.scene.empty()) {
    sc = ReadPbrtScene(a.scene);
    if (!a.o.report.quiet)
      for (const std::string& n : sc->notes) std::fprintf(stderr, "pbrtfilm: note: %s\n", n.c_str());
    in.scene = &*sc;
    in.sceneFile = a.scene;
  }
  if (!a.prefer.empty() && a.scene.empty()) throw UsageError("--prefer-settings needs --pbrt-scene");
  const Header h = ProbeInputs(a.o.read);
  in.dump = h.settings;
  in.dumpName = a.o.read.inputs.empty() ? std::string("the records") : a.o.read.inputs[0];
  in.given = GivenSettingOptions(sub);
  in.prefer = a.prefer;
  const std::optional<FilterParams> base = ResolveSettings(in, a.o);
  // the render's own filter, whatever the options say (the scene's when both
  // are given and --prefer-settings does not say dump: they agree otherwise)
  if (sc && a.prefer != "dump")
    a.recorded = sc->filter;
  else if (h.settings && h.settings->filter)
    a.recorded = *h.settings->filter;
  else if (sc)
    a.recorded = sc->filter;
  if (h.settings && h.settings->samplesPerPixel)
    a.renderSpp = *h.settings->samplesPerPixel;
  else if (sc)
    a.renderSpp = sc->samplesPerPixel;
  a.filters = FinishFilterList(a.filter, sub, base ? &*base : nullptr);
  a.o.film.filter = a.filters[0];
  SetFilterOrigin(a.o, in.given);
}

// The options that do not depend on the dump's settings.
void FinishOtherArgs(ReconstructArgs& a, CLI::App& sub) {
  a.tables.clear();
  for (const std::string& t : SplitList(a.table)) {
    if (t == "exact") {
      a.tables.push_back(0);
      continue;
    }
    char* end = nullptr;
    long n = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || *end || n < 1 || n > 65536)
      throw UsageError("--filter-table: expected 1..65536 or 'exact' (or a comma list of them), found \"" + a.table + "\"");
    a.tables.push_back(int(n));
  }
  a.o.film.tableSize = a.tables[0];
  if (!a.crop.empty()) a.o.film.crop = std::array<float, 4>{a.crop[0], a.crop[1], a.crop[2], a.crop[3]};
  auto policy = [](const std::string& p) {
    return p == "zero" ? InvalidPolicy::Zero : p == "error" ? InvalidPolicy::Error : p == "keep" ? InvalidPolicy::Keep : InvalidPolicy::Drop;
  };
  a.o.film.invalid = policy(a.invalid);
  a.o.film.negative = policy(a.negative);
  a.o.film.lobes = a.lobes == "positive" ? LobePolicy::Positive : LobePolicy::Pbrt;
  a.o.develop.aovs = a.aovs;
  a.o.film.floatAccumulation = a.precision == "float";
  a.o.film.pbrtReplay = a.precision == "pbrt-v3";
  if (!(a.memoryMiB >= 1 && a.memoryMiB <= 1048576)) throw UsageError("--memory must be in [1, 1048576] MiB");
  a.o.read.memoryBytes = uint64_t(a.memoryMiB * 1048576.0);
  a.o.develop.nonfinite = ParseNonfinite(a.nonfinite);
  if (a.o.read.chunkRecords && sub.count("--memory")) throw UsageError("--chunk-records and --memory contradict each other");
  a.o.engine = EngineOptions::FromEnvironment();  // PBRTFILM_KERNEL, _LISTING, _FAST_PATHS; --kernel overrides
  if (a.kernel != "auto") a.o.engine.kernel = RequireKernelIsa(a.kernel == "avx2" ? KernelIsa::AVX2 : KernelIsa::Portable);
}

// Everything that can be checked without the dump, before any input is
// opened (a FIFO may never be written): the filter options are checked
// again on top of the dump's filter once its record is read.
void CheckArgsBeforeInputs(ReconstructArgs a, CLI::App& sub) {
  a.filters = CheckFilterOptionsEarly(a.filter, sub);
  a.o.film.filter = a.filters[0];
  FinishOtherArgs(a, sub);
  // as RunReconstructFilms checks them: the paths first, then the options
  std::vector<std::string> inputs = a.o.read.inputs;
  if (!a.o.report.reference.empty()) inputs.push_back(a.o.report.reference);
  if (!a.scene.empty()) inputs.push_back(a.scene);  // --stats-json onto the scene file is refused too
  std::vector<NamedPath> outputs;
  if (!a.o.write.output.empty() && !a.o.report.dryRun) outputs.push_back({"output", a.o.write.output});
  if (!a.o.report.statsJson.empty()) outputs.push_back({"--stats-json", a.o.report.statsJson});
  CheckOutputPaths(inputs, outputs);
  a.o.Validate();
}

}  // namespace

void FinishReconstructArgs(ReconstructArgs& a, CLI::App& sub) {
  CheckArgsBeforeInputs(a, sub);
  ResolveFilmSettings(a, sub);
  FinishOtherArgs(a, sub);
}

std::vector<ReconstructOptions> ExpandFilms(const ReconstructArgs& a) {
  std::vector<ReconstructOptions> films;
  for (const FilterParams& f : a.filters)
    for (int table : a.tables) {
      ReconstructOptions o = a.o;
      o.film.filter = f;
      o.film.tableSize = table;
      const std::string rx = FloatText(f.radius.x), ry = FloatText(f.radius.y);
      const std::map<std::string, std::string> subst = {{"{filter}", FilterName(f.kind)},
                                                        {"{radius}", rx == ry ? rx : rx + "x" + ry},
                                                        {"{xradius}", rx},
                                                        {"{yradius}", ry},
                                                        {"{table}", table ? std::to_string(table) : "exact"}};
      std::string out;
      for (size_t i = 0; i < o.write.output.size();) {
        bool done = false;
        for (const auto& kv : subst)
          if (o.write.output.compare(i, kv.first.size(), kv.first) == 0) {
            out += kv.second;
            i += kv.first.size();
            done = true;
            break;
          }
        if (!done) out += o.write.output[i++];
      }
      o.write.output = out;
      for (std::string& line : o.report.sceneSettings)
        if (line.rfind("filter ", 0) == 0 && a.filters.size() > 1) line = "filter " + DescribeFilter(f);
      films.push_back(o);
    }
  if (films.size() > 1) {
    std::map<std::string, size_t> seen;
    for (size_t k = 0; k < films.size(); ++k) {
      auto [it, fresh] = seen.insert({films[k].write.output, k});
      if (!fresh)
        throw UsageError(std::to_string(films.size()) + " films, but -o \"" + a.o.write.output + "\" gives two of them the name \"" +
                         films[k].write.output + "\": put {filter}, {radius}, {xradius}, {yradius} or {table} in it");
    }
  }
  return films;
}

}  // namespace pbrtfilm::cli
