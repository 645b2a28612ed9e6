// pbrtfilm bench: time against error over a cross product of configurations (src/tools/bench.h).
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>

#include "tools/bench.h"
#include "commands.h"
#include "base/errors.h"
#include "film_args.h"
#include "options.h"
#include "base/output_file.h"

namespace pbrtfilm::cli {

namespace {

struct BenchArgs {
  ReconstructArgs film;
  std::string precision = "double", spp = "all", reference, json, csv, plot;
  std::vector<int> threads;
  int repeat = 3;
  double psnrPeak = 1;
  bool quiet = false;
};

void AddBench(CLI::App& app, BenchArgs& a) {
  CLI::App* s = app.add_subcommand(
      "bench", "Run time against error on your dump: every configuration of a cross product timed and measured");
  s->footer(std::string("\nEvery combination of --filter (and its radii), --filter-table, --precision, --spp and "
                        "--threads is reconstructed on its own, --repeat times (the median and min wall time, and "
                        "the phases), and measured against --reference: RMSE, relMSE, PSNR, max abs and where. "
                        "Without --reference the rows with fewer spp are measured against the dump's full image of "
                        "the same configuration, and every row gets the reference-free estimate from half buffers "
                        "(docs/STATS.md). The render's own configuration (from the dump's settings record or "
                        "--pbrt-scene) is always a row, marked R; rows on the Pareto front of time against error "
                        "are marked *. The table goes to stdout; --json, --csv and --plot (a PNG drawn by gnuplot) "
                        "for scripts and people.\n") +
            kExitCodes);
  s->add_option("inputs", a.film.o.read.inputs, "Sample dumps (binary or JSON; not stdin: each configuration reads them again)")
      ->required();
  AddFilmOptions(s, a.film);
  s->add_option("--precision", a.precision, "Comma list of double, float, pbrt-v3 (default double)");
  s->add_option("--spp", a.spp,
                "Comma list of samples per pixel: the first K camera samples of each pixel (reconstruct --spp), "
                "or all (default all)");
  s->add_option("--threads", a.threads, "Comma list of worker thread counts (default: all cores)")
      ->delimiter(',')
      ->check(CLI::Range(1, 4096));
  s->add_option("--repeat", a.repeat, "Runs of each configuration (default 3): the median and the min are reported")
      ->check(CLI::Range(1, 1000));
  s->add_option("--reference", a.reference, "The converged image (EXR or PFM): each row's error against it");
  s->add_option("--psnr-peak", a.psnrPeak, "The peak of PSNR (default 1)");
  s->add_option("--json", a.json, "Write the rows as JSON (schema pbrtfilm-bench/1, docs/STATS.md; - = stdout)");
  s->add_option("--csv", a.csv, "Write the rows as CSV (- = stdout)");
  s->add_option("--plot", a.plot, "Draw error against time and against spp, log-log, into this PNG (gnuplot)");
  s->add_flag("-q,--quiet", a.quiet, "No table on stdout and no progress bar");
}

int RunBenchCommand(BenchArgs& a, CLI::App& sub) {
  for (const std::string& in : a.film.o.read.inputs) {
    if (in == "-") throw UsageError("bench reads its inputs once per configuration: give files, not stdin (-)");
    struct stat st {};
    if (::stat(in.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
      throw UsageError(in + ": bench reads its inputs once per configuration: give a regular file (not a FIFO, "
                            "device or folder)");
  }
  for (const char* opt : {"--json", "--csv", "--plot", "--reference", "--pbrt-scene"})
    if (sub.count(opt) && sub.get_option(opt)->as<std::string>().empty()) throw UsageError(std::string(opt) + ": an empty path");
  if (!(a.psnrPeak > 0 && std::isfinite(a.psnrPeak))) throw UsageError("--psnr-peak must be a finite number > 0");
  if (a.plot == "-") throw UsageError("--plot needs a file name (a PNG), not stdout");
  std::vector<NamedPath> outputs;
  for (const auto& [name, path] : {std::pair<const char*, std::string>{"--json", a.json}, {"--csv", a.csv}, {"--plot", a.plot}})
    if (!path.empty()) outputs.push_back({name, path});
  std::vector<std::string> inputs = a.film.o.read.inputs;
  for (const std::string* in : {&a.reference, &a.film.scene})
    if (!in->empty()) inputs.push_back(*in);
  CheckOutputPaths(inputs, outputs);
  if (!a.plot.empty()) CheckGnuplot(a.plot);  // before the work, not after it
  a.film.o.report.quiet = true;
  FinishReconstructArgs(a.film, sub);
  BenchOptions o;
  o.base = a.film.o;
  o.filters = a.film.filters;
  o.tables = a.film.tables;
  o.precisions = SplitList(a.precision);
  o.spps.clear();
  for (const std::string& k : SplitList(a.spp)) {
    if (k == "all") {
      if (std::find(o.spps.begin(), o.spps.end(), 0u) == o.spps.end()) o.spps.push_back(0);
      continue;
    }
    char* end = nullptr;
    const long v = std::strtol(k.c_str(), &end, 10);
    if (k.empty() || *end || v < 1 || v > (1L << 30))  // reconstruct --spp's range
      throw UsageError("--spp: expected 1 .. 1073741824 or all (or a comma list of them), found \"" + a.spp + "\"");
    if (std::find(o.spps.begin(), o.spps.end(), uint32_t(v)) == o.spps.end()) o.spps.push_back(uint32_t(v));
  }
  for (int t : a.threads)
    if (std::find(o.threads.begin(), o.threads.end(), t) == o.threads.end()) o.threads.push_back(t);
  if (a.film.recorded) o.recorded = a.film.recorded;
  if (a.film.renderSpp && *a.film.renderSpp > 0 && *a.film.renderSpp < (1LL << 32))
    o.renderSpp = uint32_t(*a.film.renderSpp);
  o.repeat = a.repeat;
  o.reference = a.reference;
  o.psnrPeak = a.psnrPeak;
  o.progress = !a.quiet && isatty(2);
  // The outputs are opened before the work (a folder that is not there fails
  // now, not after it) and appear whole, after it (OutputFile: symbolic
  // links, FIFOs and devices are written as such, never replaced).
  std::optional<OutputFile> json, csv, plot;
  if (!a.plot.empty()) plot.emplace(a.plot);
  if (!a.json.empty()) json.emplace(a.json);
  if (!a.csv.empty()) csv.emplace(a.csv);
  const BenchResult r = RunBench(o);
  for (const std::string& w : r.warnings) std::fprintf(stderr, "pbrtfilm: %s\n", w.c_str());
  if (plot) plot->Write(BenchPlot(r, a.plot));
  if (json) json->Write(BenchJson(r).dump(2) + "\n");
  if (csv) csv->Write(BenchCsv(r));
  for (auto* f : {&plot, &json, &csv})
    if (*f) (*f)->Commit();
  // the table on stdout, unless a document goes there
  if (!a.quiet && a.json != "-" && a.csv != "-") std::fputs(BenchTable(r).c_str(), stdout);
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeBench() { return MakeCommand(AddBench, RunBenchCommand); }

}  // namespace pbrtfilm::cli
