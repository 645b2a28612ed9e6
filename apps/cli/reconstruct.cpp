// pbrtfilm reconstruct: one or more films from sample dumps, judged against
// --reference when a threshold option is given.
#include <unistd.h>

#include <cstdio>

#include "commands.h"
#include "base/errors.h"
#include "film_args.h"
#include "options.h"
#include "pipeline/reconstruct.h"
#include "pipeline/run.h"
#include "pipeline/report.h"

namespace pbrtfilm::cli {

namespace {

void AddReconstruct(CLI::App& app, ReconstructArgs& a) {
  CLI::App* r = app.add_subcommand("reconstruct", "Reconstruct an image from one or more sample dumps");
  r->footer(kExitCodes);
  r->add_option("inputs", a.o.read.inputs, "Sample dumps (binary or JSON; - reads stdin); several are one stream")
      ->required();
  r->add_option("-o,--output", a.o.write.output,
                "Output image: " + FormatExtensions() + "; - is stdout (with --format); a FIFO or device is "
                "written to")
      ->required();
  r->add_option("--format", a.o.write.format, FormatNames() + ": overrides the extension (needed for -o -)");
  AddFilmOptions(r, a);
  r->add_option("--threads", a.o.read.threads, "Worker threads (default: all cores); the pixels are identical for any N")
      ->check(CLI::Range(1, 4096));
  r->add_option("--memory", a.memoryMiB, "MiB for sample chunks in flight (default 64); the film comes on top")
      ->check(CLI::Range(1.0, 1048576.0));
  r->add_option("--chunk-records", a.o.read.chunkRecords, "Records per chunk (overrides --memory; for testing)")
      ->check(CLI::Range(1, 1 << 30));
  r->add_option("--negative-lobes", a.lobes,
                "Pixels whose weight sum is near zero or negative (Mitchell, sinc): pbrt (default, keep pbrt-v3's "
                "result) or positive (develop them from the positive part of the filter)")
      ->check(CLI::IsMember({"pbrt", "positive"}));
  r->add_option("--lobe-threshold", a.o.film.lobeThreshold,
                "A pixel is fragile if sum w <= 0 or |sum w| < T * sum |w| (default 0.01)");
  r->add_option("--aov", a.aovs,
                "Extra EXR/TIFF channels, comma-separated: weight (filter weight sum), count (samples whose "
                "footprint reached the pixel), variance (of the pixel's luminance estimate, and per channel "
                "variance.R/G/B from the half buffers), half (half0.R ... half1.B: the means of the even and the "
                "odd samples of each pixel)")
      ->delimiter(',')
      ->check(CLI::IsMember({"weight", "count", "variance", "half"}));
  r->add_option("--spp", a.o.film.sppLimit,
                "Keep the first K camera samples of each pixel, in dump order, and a K/N share of the splats: the "
                "K-spp image (docs/ERROR_ESTIMATE.md)")
      ->check(CLI::Range(1u, 1u << 30));
  r->add_flag("--estimate-error", a.o.film.halfBuffers,
              "Estimate the image's error from its half buffers, without a reference (summary, --stats-json "
              "error_estimate; docs/ERROR_ESTIMATE.md)");
  r->add_option("--precision", a.precision,
                "double (default: exact, double sums, no colour round trip), float (per-pixel float sums, to measure "
                "what they cost) or pbrt-v3 (pbrt-v3's own float film replayed: its 16x16 FilmTiles, merge order, "
                "colour round trip; the image a pbrt-v3 render wrote, bit for bit)")
      ->check(CLI::IsMember({"double", "float", "pbrt-v3"}));
  r->add_flag("--partial", a.o.write.partial,
              "Write the raw accumulators (a partial film, EXR) for pbrtfilm merge instead of the image");
  r->add_flag("--half", a.o.write.half, "Write EXR as half float (overflow clamped to 65504 and counted)");
  r->add_option("--exr-compression", a.o.write.exrCompression, "EXR compression: none (default), zip, rle, zips, piz, pxr24, b44, b44a, dwaa, dwab");
  AddNonfiniteOption(r, a.nonfinite);
  AddDisplayOptions(r, a.display);
  r->add_flag("--fsync", a.o.write.fsync, "fsync the outputs and their folder before exiting 0 (durable across a power loss)");
  r->add_flag("--dry-run", a.o.report.dryRun,
              "Validate everything and read only the headers; print the resolved settings and the memory the run "
              "will need (--stats-json: estimated_peak_bytes); write no image");
  r->add_flag("-q,--quiet", a.o.report.quiet,
              "No summary and no progress bar on stderr (the bar shows only on a terminal); warnings are still printed");
  r->add_option("--stats-json", a.o.report.statsJson,
                "Write counts, timings per phase, throughput, memory and settings as JSON (- = stdout)");
  r->add_option("--reference", a.o.report.reference,
                "A reference image (EXR or PFM, e.g. a high-spp render of the scene): each film's RMSE, relMSE and "
                "max error against it in the summary and --stats-json (error). Rendering is the main job: without "
                "a threshold option the run exits 0 with the figures, unless nothing was comparable (exit 4); with "
                "one (compare's, below) each film is judged after its image is written (exit 3 on a failure)");
  r->add_option("--kernel", a.kernel, "Accumulate kernel: auto (default), portable or avx2")
      ->check(CLI::IsMember({"auto", "portable", "avx2"}));
}

// reconstruct --reference's thresholds: compare's options, none by default.
VerdictOptions ReconstructVerdict(const VerdictArgs& v, const CLI::App& sub, const std::string& reference) {
  const VerdictOptions vo = VerdictFromArgs(v, sub, false);
  if (reference.empty())
    for (const auto& kv : v.numbers)
      if (sub.count(kv.first)) throw UsageError(kv.first + " judges the image against --reference, which is not given");
  if (reference.empty() && (sub.count("--allow-failures") || sub.count("--allow-warnings")))
    throw UsageError("--allow-failures and --allow-warnings judge the image against --reference, which is not given");
  return vo;
}

// Each film judged against --reference (after its image was written); the
// worst verdict is the exit status, each film that fails or cannot be judged named.
int JudgeFilms(const std::vector<ReconstructResult>& rs, const std::vector<ReconstructOptions>& films) {
  Verdict worst;
  for (size_t k = 0; k < rs.size(); ++k) {
    const Verdict v = FilmVerdict(rs[k], films[k]);
    PrintVerdict(v, "reconstruct: " + films[k].write.output + " against " + films[k].report.reference);
    worst = Worse(worst, v);
  }
  return worst.ExitCode();
}

// reconstruct's arguments: the film's, and the thresholds of --reference (compare's).
struct ReconstructCommandArgs {
  ReconstructArgs film;
  VerdictArgs verdict;
};

void AddReconstructCommand(CLI::App& app, ReconstructCommandArgs& a) {
  AddReconstruct(app, a.film);
  AddVerdictOptions(app.get_subcommand("reconstruct"), a.verdict);
}

int RunReconstruct(ReconstructCommandArgs& args, CLI::App& sub) {
  ReconstructArgs& a = args.film;
  a.o.report.verdict = ReconstructVerdict(args.verdict, sub, a.o.report.reference);
  FinishReconstructArgs(a, sub);
  a.o.write.display = FinishDisplayOptions(a.display, sub);
  a.o.report.progress = !a.o.report.quiet && isatty(2);
  const std::vector<ReconstructOptions> films = ExpandFilms(a);
  std::vector<ReconstructResult> rs = RunReconstructFilms(films);
  for (size_t k = 1; k < rs.size(); ++k) rs[k].read.warnings.clear();  // the input's warnings once
  // -q drops the summary, never a warning
  for (size_t k = 0; k < rs.size(); ++k)
    for (auto& line : ReportLines(rs[k], films[k]))
      if (!a.o.report.quiet || line.rfind("warning: ", 0) == 0) std::fprintf(stderr, "pbrtfilm: %s\n", line.c_str());
  return JudgeFilms(rs, films);
}

}  // namespace

std::unique_ptr<Command> MakeReconstruct() { return MakeCommand(AddReconstructCommand, RunReconstruct); }

}  // namespace pbrtfilm::cli
