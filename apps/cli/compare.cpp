// pbrtfilm compare A B: error metrics and a verdict (src/image/compare_verdict.h),
// and the difference images.
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands.h"
#include "image/compare_verdict.h"
#include "base/errors.h"
#include "options.h"
#include "base/output_file.h"

namespace pbrtfilm::cli {

namespace {

struct CompareArgs {
  std::string a, b;
  VerdictArgs verdict;
  double eps = 1e-2, diffScale = 1, heatmapMax = 0;
  std::string diffImage, diffSigned, diffHeatmap;
  bool json = false, quiet = false, fsync = false, heatmapLog = false;
};

void AddCompare(CLI::App& app, CompareArgs& c) {
  CLI::App* s = app.add_subcommand("compare", "Error metrics and a verdict between two images (B is the reference)");
  s->footer(std::string("\nVerdict: with no threshold option, any value that differs by more than 1e-6 fails (as "
                        "idiff). Only --fail-rmse/-relmse/-max/-psnr given: those judge alone. Each threshold "
                        "exceeded is named with its figure. Cannot judge (exit 4): an image unreadable, other sizes, "
                        "fewer than 3 channels, no value finite in both, a NaN/Inf in A the reference lacks. A and B "
                        "may be - (stdin, not both) or a pipe (<(...)).\n") + kExitCodes);
  s->add_option("A", c.a, "Image to test (- is stdin)")->required();
  s->add_option("B", c.b, "Reference image (- is stdin)")->required();
  AddVerdictOptions(s, c.verdict);
  s->add_option("--rel-eps", c.eps, "epsilon in relMSE = mean((A-B)^2 / (B^2 + eps)) (default 1e-2)");
  s->add_option("--diff-image", c.diffImage, "Write |A - B| (times --diff-scale) over the union of the data windows");
  s->add_option("--diff-signed", c.diffSigned, "Write A - B (times --diff-scale), signed: EXR, PFM or TIFF keep the sign");
  s->add_option("--diff-heatmap", c.diffHeatmap,
                "Write each pixel's largest |A - B| through the viridis colour map (EXR, PNG or TIFF; the scale is "
                "in its metadata, pbrtfilm:heatmap_*); magenta: a NaN/Inf of A that B lacks");
  s->add_option("--heatmap-max", c.heatmapMax, "The difference at the top of the heat map (default: the largest)");
  s->add_flag("--heatmap-log", c.heatmapLog, "Heat map on a log scale: six decades below --heatmap-max");
  s->add_option("--diff-scale", c.diffScale, "Scale of the --diff-image and --diff-signed images (default 1)");
  s->add_flag("--fsync", c.fsync, "fsync the difference images and their folder");
  s->add_flag("--json", c.json, "Print the metrics and the verdict as JSON (schema pbrtfilm-compare/2, docs/STATS.md)");
  s->add_flag("-q,--quiet", c.quiet, "No report on stdout (the exit status is the verdict; its reasons still go to "
                                     "stderr); --json still prints");
}

// compare's difference images, opened before the work.
struct DiffOutput {
  const char* option;
  std::string path;
  ImageFormat format;
  std::unique_ptr<OutputFile> file;
};

std::vector<DiffOutput> OpenDiffOutputs(const CompareArgs& c) {
  std::vector<DiffOutput> outs;
  std::vector<NamedPath> named;
  for (auto [opt, path] : {std::pair<const char*, std::string>{"--diff-image", c.diffImage},
                           {"--diff-signed", c.diffSigned}, {"--diff-heatmap", c.diffHeatmap}}) {
    if (path.empty()) continue;
    const ImageFormat f = FormatFromPath(path);
    if (std::string(opt) == "--diff-heatmap" && SpecOf(f).attributes == Attributes::None)
      throw UsageError(std::string("--diff-heatmap ") + path + ": " + SpecOf(f).label +
                       " cannot hold the map's scale; write EXR, PNG or TIFF");
    outs.push_back({opt, path, f, nullptr});
    named.push_back({opt, path});
  }
  CheckOutputPaths({c.a, c.b}, named);
  for (DiffOutput& o : outs) o.file = std::make_unique<OutputFile>(o.path, OutputOptions{c.fsync});
  return outs;
}

void WriteDiffOutputs(const CompareArgs& c, const CompareResult& r, std::vector<DiffOutput>& outs) {
  const DiffImageOptions o{c.diffScale, c.heatmapMax, c.heatmapLog};
  for (DiffOutput& d : outs) {
    const DiffKind kind = d.path == c.diffHeatmap ? DiffKind::Heatmap
                          : d.path == c.diffSigned ? DiffKind::Signed
                                                   : DiffKind::Abs;
    Metadata md;
    const Image img = DiffOutputImage(r, kind, o, d.format, c.a, c.b, md);
    WriteImage(*d.file, d.format, img, {}, md);
    d.file->Commit();
  }
}

int RunCompare(CompareArgs& c, CLI::App& sub) {
  const VerdictOptions vo = VerdictFromArgs(c.verdict, sub, true);
  if (sub.count("--rel-eps") && !(c.eps > 0 && std::isfinite(c.eps))) throw UsageError("--rel-eps must be a finite number > 0");
  if (sub.count("--diff-scale") && !std::isfinite(c.diffScale)) throw UsageError("--diff-scale must be finite");
  if (sub.count("--heatmap-max") && !(c.heatmapMax > 0 && std::isfinite(c.heatmapMax)))
    throw UsageError("--heatmap-max must be a finite number > 0");
  if ((sub.count("--heatmap-max") || c.heatmapLog) && c.diffHeatmap.empty())
    throw UsageError("--heatmap-max and --heatmap-log need --diff-heatmap");
  if (c.a == "-" && c.b == "-") throw UsageError("compare: A and B cannot both be stdin (-)");
  std::vector<DiffOutput> outs = OpenDiffOutputs(c);
  const JudgedComparison j = CompareAndJudge(c.a, c.b, vo, c.eps, !outs.empty());
  if (j.read) WriteDiffOutputs(c, j.result, outs);  // the difference is true whatever the verdict
  PrintVerdict(j.verdict, "compare");
  if (c.json)
    std::fputs(CompareJson(c.a, c.b, vo, j).c_str(), stdout);
  else if (!c.quiet && j.read)
    std::fputs(CompareLine(vo, j).c_str(), stdout);
  return j.verdict.ExitCode();
}

}  // namespace

std::unique_ptr<Command> MakeCompare() { return MakeCommand(AddCompare, RunCompare); }

}  // namespace pbrtfilm::cli
