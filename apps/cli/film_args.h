// The film and filter options of reconstruct, explain and bench: their
// arguments, the options they add, and how they become ReconstructOptions
// (the --pbrt-scene file and the dump's settings record resolved first).
#pragma once
#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "options.h"
#include "pipeline/reconstruct_options.h"

namespace pbrtfilm::cli {

struct ReconstructArgs {
  ReconstructOptions o;
  FilterArgs filter;
  std::string table = "16";
  std::vector<float> crop;
  std::string invalid = "drop";
  std::string negative = "keep";
  std::string lobes = "pbrt";
  std::string precision = "double";
  std::vector<std::string> aovs;
  std::string kernel = "auto";
  std::string nonfinite = "keep";
  double memoryMiB = 64;
  std::string scene;
  std::string prefer;                 // --prefer-settings
  std::vector<FilterParams> filters;  // the --filter / radius combinations
  std::vector<int> tables;            // --filter-table list (0 = exact)
  DisplayArgs display;                // --exposure, --tonemap (reconstruct only)
  // What the render itself used, where the scene or the dump's record says (bench)
  std::optional<FilterParams> recorded;
  std::optional<long long> renderSpp;
};

// The film and filter options, shared by reconstruct, explain and bench.
void AddFilmOptions(CLI::App* r, ReconstructArgs& a);
// Checks the options (before any input is opened), resolves the film
// settings against the --pbrt-scene file and the dump's settings record, and
// fills a.o, a.filters and a.tables.
void FinishReconstructArgs(ReconstructArgs& a, CLI::App& sub);
// The films of a reconstruct run: every --filter / radius combination times
// every --filter-table entry, each with its output name from the -o template
// ({filter}, {radius}, {xradius}, {yradius}, {table}).
std::vector<ReconstructOptions> ExpandFilms(const ReconstructArgs& a);

}  // namespace pbrtfilm::cli
