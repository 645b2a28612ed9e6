// The reconstruct command around the pipeline: its outputs checked and
// opened before the work, the films written, the stats document, the commits.
#include "pipeline/run.h"

#include "base/clock.h"
#include "base/errors.h"
#include "base/output_file.h"
#include "pipeline/film_output.h"
#include "pipeline/report.h"

namespace pbrtfilm {

ReconstructResult RunReconstruct(const ReconstructOptions& opts) { return std::move(RunReconstructFilms({opts})[0]); }

std::vector<ReconstructResult> RunReconstructFilms(const std::vector<ReconstructOptions>& filmsIn) {
  if (filmsIn.empty()) throw UsageError("no film to reconstruct");
  // Images without AOVs are developed band by band into their writer.
  std::vector<ReconstructOptions> films = filmsIn;
  const ReconstructOptions& opts = films[0];  // inputs, stats file, dry run, fsync: shared
  std::vector<NamedPath> outputs;
  for (const ReconstructOptions& f : films) {
    if (f.write.output.empty() && !opts.report.dryRun) throw UsageError("no output given (-o OUT)");
    if (!opts.report.dryRun) outputs.push_back({"output", f.write.output});
  }
  if (!opts.report.statsJson.empty()) outputs.push_back({"--stats-json", opts.report.statsJson});
  std::vector<std::string> inputs = opts.read.inputs;
  if (!opts.report.reference.empty()) inputs.push_back(opts.report.reference);  // never overwritten
  CheckOutputPaths(inputs, outputs);
  for (ReconstructOptions& f : films) {
    f.Validate();
    f.write.deferDevelop = !f.film.pbrtReplay;  // developed by WriteFilm, into the writer (the replay: its own image)
  }
  // Every output file is opened now: an unwritable place fails before the work,
  // and a signal during the work removes them.
  const OutputOptions oo{opts.write.fsync};
  std::vector<std::unique_ptr<OutputFile>> images;
  std::optional<OutputFile> stats;
  if (!opts.report.dryRun)
    for (const ReconstructOptions& f : films) images.push_back(std::make_unique<OutputFile>(f.write.output, oo));
  if (!opts.report.statsJson.empty()) stats.emplace(opts.report.statsJson, oo);
  if (opts.report.dryRun) {
    const std::vector<ReconstructResult> rs = DryRunFilms(films);
    if (stats) {
      stats->Write(StatsDocument(rs, films));
      stats->Commit();
    }
    return rs;
  }
  std::vector<ReconstructResult> rs = ReconstructFilms(films);
  for (size_t k = 0; k < rs.size(); ++k) {
    const ReconstructOptions& f = films[k];
    ReconstructResult& res = rs[k];
    const WriteOptions wo = WriteOptionsFor(f, res.threads);
    const ImageFormat fmt = OutputFormat(f.write.output, f.write.format);
    if (!res.film) {  // --precision pbrt-v3: the replay's image
      const auto t1 = Clock::now();
      res.write = WriteImage(*images[k], fmt, res.image, wo, MakeMetadata(res, f), res.aovs);
      res.timings.write = Seconds(t1, Clock::now());
    } else {
      FilmOutputJob job{fmt, wo, DevelopOptions{res.developSplatScale, f.develop.scale, res.threads},
                        f.develop.nonfinite, f.develop.aovs, f.write.partial, res.reference.get(),
                        f.report.reference, f.report.verdict.rules};
      if (!res.halves.empty()) {
        job.halves = &res.halves;
        job.halfWeights = &res.halfWeights;
      }
      const FilmOutputResult w = WriteFilm(*images[k], std::move(res.film), job, [&](const DevelopStats& d, const NonfiniteStats& n) {
        res.develop = d;
        res.nonfinite = n;
        return MakeMetadata(res, f);
      });
      res.write = w.write;
      res.error = w.error;
      if (!res.halves.empty()) {
        res.errorEstimate = w.estimate;
        if (std::min(res.spp.limit ? res.spp.limit : UINT32_MAX, res.spp.maxSamplesPerPixel) < 2)
          res.errorEstimate = HalfEstimate(res, Image{});
        res.halves.clear();
        res.halfWeights.clear();
      }
      res.timings.develop += w.developSeconds;
      res.timings.write = w.writeSeconds;
      res.timings.total += w.developSeconds;
      res.film.reset();
    }
    res.timings.total += res.timings.write;
    res.peakRssBytes = PeakRssBytes();
  }
  if (stats) stats->Write(StatsDocument(rs, films));
  // A stream (stdout) first: if it fails, no image appears either.
  if (stats && stats->InPlace()) stats->Commit();
  for (auto& img : images) img->Commit();
  if (stats) stats->Commit();
  return rs;
}

}  // namespace pbrtfilm
