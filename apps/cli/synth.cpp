// pbrtfilm synth: a dump of an analytic scene and/or its exactly filtered reference image.
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>

#include "commands.h"
#include "dump/dump_settings.h"
#include "base/errors.h"
#include "image/image_writer.h"
#include "options.h"
#include "base/output_file.h"
#include "pipeline/reconstruct.h"
#include "tools/synth.h"
#include "pbrtfilm/version.h"

namespace pbrtfilm::cli {

namespace {

struct SynthArgs {
  std::string scene, output, reference;
  std::vector<int> resolution = {128, 128};
  int spp = 16, order = 12, pad = 4;
  std::string sampling = "stratified", sampleOrder = "tile";
  uint32_t seed = 1;
  FilterArgs filter;
  bool checkQuadrature = false, quiet = false, fsync = false;
};

void AddSynth(CLI::App& app, SynthArgs& a) {
  CLI::App* s = app.add_subcommand("synth", "Write a dump of an analytic scene and/or its exactly filtered reference image");
  s->footer(kExitCodes);
  s->add_option("scene", a.scene, "constant | zoneplate | edge | hdrdisc")->required()
      ->check(CLI::IsMember({"constant", "zoneplate", "edge", "hdrdisc"}));
  s->add_option("-o,--output", a.output, "The sample dump to write (binary)");
  s->add_option("--reference", a.reference,
                "Also write the reference image for the --filter options (written, never compared: judge a "
                "reconstruction of the dump against it with reconstruct --reference and its thresholds)");
  s->add_option("--resolution", a.resolution, "W H (default 128 128)")->expected(2);
  s->add_option("--spp", a.spp, "Samples per pixel (default 16)")->check(CLI::Range(1, 1 << 20));
  s->add_option("--sampling", a.sampling, "stratified (jittered, default) or random")
      ->check(CLI::IsMember({"stratified", "random"}));
  s->add_option("--order", a.sampleOrder, "tile (default), scanline or random")
      ->check(CLI::IsMember({"tile", "scanline", "random"}));
  s->add_option("--seed", a.seed, "Random seed (default 1)");
  s->add_option("--pad", a.pad, "Sample pixels this far outside the image (default 4)")->check(CLI::Range(0, 64));
  s->add_option("--quadrature-order", a.order, "Gauss-Legendre points per smooth piece (default 12)")
      ->check(CLI::Range(2, 64));
  s->add_flag("--check-quadrature", a.checkQuadrature, "Print the reference's own error (vs twice the points)");
  s->add_flag("--fsync", a.fsync, "fsync the outputs and their folder before exiting 0");
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr");
  AddFilterOptions(s, a.filter);
}

int RunSynth(SynthArgs& a, CLI::App& sub) {
  if (a.output.empty() && a.reference.empty()) throw UsageError("synth: give -o DUMP and/or --reference IMAGE");
  SynthOptions o;
  o.scene.kind = ParseScene(a.scene);
  o.scene.resolution = {a.resolution[0], a.resolution[1]};
  o.spp = a.spp;
  o.stratified = a.sampling == "stratified";
  o.order = a.sampleOrder == "random" ? SampleOrder::Random : a.sampleOrder == "scanline" ? SampleOrder::Scanline : SampleOrder::Tile;
  o.seed = a.seed;
  o.pad = a.pad;
  const FilterParams f = FinishFilterArgs(a.filter, sub);
  ValidateFilterTable(f, 0);
  {  // the dump says what made it: the scene, its sampling and the film its reference is for
    SettingsValues v;
    v.renderer = "pbrtfilm synth";
    v.rendererVersion = PBRTFILM_VERSION;
    v.fullResolution = o.scene.resolution;
    v.cropWindow = std::array<float, 4>{0.f, 1.f, 0.f, 1.f};
    v.filterName = FilterName(f.kind);
    v.filterParameters = {{"xwidth", std::strtod(FloatText(f.radius.x).c_str(), nullptr)},
                          {"ywidth", std::strtod(FloatText(f.radius.y).c_str(), nullptr)}};
    for (const auto& [name, value] : FilterParamValues(f))
      v.filterParameters.push_back({name, std::strtod(FloatText(value).c_str(), nullptr)});
    v.splatScale = 1.f;
    v.splatScaleFrom = "synth writes no splats";
    v.scale = 1.f;
    v.maxSampleLuminance = std::numeric_limits<float>::infinity();
    v.samplesPerPixel = a.spp;
    v.sampler = a.sampling;
    v.integrator = "analytic " + a.scene;
    o.settings = std::make_shared<const RecordedSettings>(MakeSettings(v));
  }
  std::vector<NamedPath> outs;
  if (!a.output.empty()) outs.push_back({"dump", a.output});
  if (!a.reference.empty()) {
    ValidateWriteOptions(FormatFromPath(a.reference), {}, 0);
    outs.push_back({"--reference", a.reference});
  }
  CheckOutputPaths({}, outs);
  const OutputOptions oo{a.fsync};
  std::optional<OutputFile> ref;
  if (!a.reference.empty()) ref.emplace(a.reference, oo);  // opened before the (slow) work
  if (!a.output.empty()) {
    const uint64_t n = WriteSyntheticDump(a.output, o, oo);
    if (!a.quiet)
      std::fprintf(stderr, "pbrtfilm: %llu samples of %s -> %s\n", (unsigned long long)n, a.scene.c_str(), a.output.c_str());
  }
  if (ref) {
    Image img = ReferenceImage(o.scene, f, a.order, HardwareThreads());
    Metadata md;
    md.strings.push_back({"reference_scene", a.scene});
    md.strings.push_back({"filter", FilterName(f.kind)});
    md.floats.push_back({"filter_xradius", f.radius.x});
    md.floats.push_back({"filter_yradius", f.radius.y});
    md.strings.push_back({"quadrature", "piecewise Gauss-Legendre, " + std::to_string(a.order) + " points per smooth piece"});
    WriteImage(*ref, FormatFromPath(a.reference), img, {}, md);
    ref->Commit();
    if (a.checkQuadrature)
      std::printf("quadrature error (max |ref(%d) - ref(%d)|): %.3g\n", a.order, 2 * a.order,
                  ReferenceError(o.scene, f, a.order, HardwareThreads()));
  }
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeSynth() { return MakeCommand(AddSynth, RunSynth); }

}  // namespace pbrtfilm::cli
