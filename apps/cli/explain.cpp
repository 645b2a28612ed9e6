// pbrtfilm explain: the records that make a pixel's value (src/tools/explain.h).
#include <cstdio>

#include "commands.h"
#include "base/errors.h"
#include "tools/explain.h"
#include "film_args.h"
#include "options.h"

namespace pbrtfilm::cli {

namespace {

struct ExplainArgs {
  ReconstructArgs film;
  std::vector<int> pixels;  // x y pairs
  int top = 10, topPixels = 0;
  bool json = false;
};

void AddExplain(CLI::App& app, ExplainArgs& a) {
  CLI::App* s = app.add_subcommand(
      "explain", "Which records make a pixel's value: the top contributions (fireflies) with their file offsets");
  s->footer(kExitCodes);
  s->add_option("inputs", a.film.o.read.inputs, "Sample dumps (binary or JSON; - reads stdin); several are one stream")
      ->required();
  s->add_option("--pixel", a.pixels, "X Y: a pixel to explain, in image coordinates (may be given several times)")
      ->expected(2)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  s->add_option("--top", a.top, "Records listed per pixel (default 10)")->check(CLI::Range(1, 1000000));
  s->add_option("--top-pixels", a.topPixels,
                "Explain the N brightest pixels of the reconstruction (reads the dump twice; not from stdin)")
      ->check(CLI::Range(1, 100000));
  AddFilmOptions(s, a.film);
  s->add_flag("--json", a.json, "Print JSON (an object per pixel, an array for several)");
  s->add_flag("-q,--quiet", a.film.o.report.quiet, "Warnings only on stderr");
}

int RunExplain(ExplainArgs& a, CLI::App& sub) {
  FinishReconstructArgs(a.film, sub);
  if (a.film.filters.size() != 1 || a.film.tables.size() != 1)
    throw UsageError("explain takes one filter, radius and table (lists make several films on reconstruct)");
  ExplainOptions eo;
  eo.rec = a.film.o;
  eo.top = a.top;
  for (size_t i = 0; i + 1 < a.pixels.size(); i += 2) eo.pixels.push_back({a.pixels[i], a.pixels[i + 1]});
  if (a.topPixels) {
    const std::vector<Point2i> bright = BrightestPixels(eo.rec, a.topPixels);
    eo.pixels.insert(eo.pixels.end(), bright.begin(), bright.end());
  }
  // the report streams: each pixel's lines as soon as the pass is over and it is finished
  const bool array = a.json && eo.pixels.size() != 1;
  bool first = true;
  if (array) std::fputs("[\n", stdout);
  ExplainEach(eo, [&](PixelExplanation&& e) {
    const std::string part = a.json ? ExplainJsonPixel(e, array) : ExplainText(e);
    if (array && !first) std::fputs(",\n", stdout);
    std::fputs(part.c_str(), stdout);
    first = false;
  });
  if (array) std::fputs("\n]\n", stdout);
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeExplain() { return MakeCommand(AddExplain, RunExplain); }

}  // namespace pbrtfilm::cli
