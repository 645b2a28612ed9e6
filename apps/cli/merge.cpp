// pbrtfilm merge PART... and develop PARTIAL: partial films summed exactly (src/image/partial.h) and developed.
#include <cstdio>

#include "commands.h"
#include "base/errors.h"
#include "pipeline/film_output.h"
#include "options.h"
#include "base/output_file.h"
#include "image/partial.h"
#include "pipeline/reconstruct.h"
#include "pipeline/report.h"

namespace pbrtfilm::cli {

namespace {

struct MergeArgs {
  std::vector<std::string> parts;
  std::string output;
  bool partial = false, allowDuplicates = false, requireComplete = false;
  DevelopArgs d;  // the output and how it is developed
};

void AddMerge(CLI::App& app, MergeArgs& m) {
  CLI::App* s = app.add_subcommand("merge", "Sum partial films (reconstruct --partial) exactly and develop them");
  s->footer(kExitCodes);
  s->add_option("parts", m.parts, "Partial films (EXR written by reconstruct --partial or merge --partial)")->required();
  s->add_option("-o,--output", m.output, "Output image, or a merged partial film with --partial; - is stdout")->required();
  s->add_flag("--partial", m.partial, "Write the merged accumulators instead of the image");
  s->add_flag("--allow-duplicates", m.allowDuplicates,
              "Merge parts that hold the same records over the same pixels (refused by default: they would count twice)");
  s->add_flag("--require-complete", m.requireComplete,
              "An incomplete set of split shards is an error (default: a warning)");
  AddDevelopOptions(s, m.d);
}

void AddDevelop(CLI::App& app, MergeArgs& m) {
  CLI::App* s = app.add_subcommand("develop", "Develop one partial film (reconstruct --partial) into an image");
  s->footer(kExitCodes);
  s->add_option("partial", m.parts, "A partial film (EXR written by reconstruct --partial or merge --partial)")
      ->required()
      ->expected(1);
  s->add_option("-o,--output", m.output, "Output image; - is stdout (with --format)")->required();
  AddDevelopOptions(s, m.d);
}

// merge PART... -o OUT, and develop PARTIAL -o OUT (one part, always an image).
int RunMerge(const MergeArgs& m, const CLI::App& sub, bool develop) {
  const ImageFormat fmt = OutputFormat(m.output, m.d.format);
  if (m.partial && fmt != ImageFormat::EXR) throw UsageError("--partial writes an EXR, not " + m.output);
  if (m.partial && (m.d.half || !m.d.aovs.empty()))
    throw UsageError("--partial keeps every accumulator in full precision; --half and --aov do not apply");
  const int threads = m.d.threads > 0 ? m.d.threads : HardwareThreads();
  WriteOptions wo;
  wo.half = m.d.half;
  wo.threads = threads;
  wo.exrCompression = m.d.exrCompression;
  wo.output.fsync = m.d.fsync;
  wo.display = FinishDisplayOptions(m.d.display, sub);
  if (m.partial && wo.display.Given())
    throw UsageError("--exposure and --tonemap apply to a developed image, not to a merged partial film (--partial)");
  ValidateWriteOptions(fmt, wo, m.d.aovs.size());
  CheckOutputPaths(m.parts, {{"output", m.output}});
  OutputFile out(m.output, wo.output);
  MergeResult r = MergePartials(m.parts, MergeOptions{m.allowDuplicates, m.requireComplete});
  PrintWarnings(r.warnings);
  const FilmOutputJob job{fmt, wo, DevelopOptions{r.splatScale, r.scale, threads}, ParseNonfinite(m.d.nonfinite), m.d.aovs,
                          m.partial, nullptr, "", {}};
  const FilmOutputResult w = WriteFilm(out, r.film, job, [&](const DevelopStats& st, const NonfiniteStats& nf) {
    Metadata md = r.metadata;
    if (!m.partial) {
      md.strings.push_back({"fragile_pixels", std::to_string(st.fragilePixels)});
      AddNonfiniteMetadata(md, nf);
    }
    return md;
  });
  const NonfiniteStats& nf = w.nonfinite;
  out.Commit();
  if (nf.nan + nf.inf) std::fprintf(stderr, "pbrtfilm: warning: %s\n", NonfiniteWarning(nf, m.d.nonfinite).c_str());
  if (!m.d.quiet) {
    const Bounds2i b = r.film->GetCroppedPixelBounds();
    const std::string what = develop ? "developed partial film " + m.parts[0]
                                     : "merged " + std::to_string(r.parts) + " partial films";
    std::fprintf(stderr, "pbrtfilm: %s (%llu camera samples, %llu splats) -> %s (x [%d, %d) y [%d, %d))\n",
                 what.c_str(), (unsigned long long)r.samples, (unsigned long long)r.splats, m.output.c_str(), b.pMin.x,
                 b.pMax.x, b.pMin.y, b.pMax.y);
  }
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeMerge() {
  return MakeCommand<MergeArgs>(AddMerge, [](MergeArgs& m, CLI::App& sub) { return RunMerge(m, sub, false); });
}
std::unique_ptr<Command> MakeDevelop() {
  return MakeCommand<MergeArgs>(AddDevelop, [](MergeArgs& m, CLI::App& sub) { return RunMerge(m, sub, true); });
}

}  // namespace pbrtfilm::cli
