// pbrtfilm bench: run time against error on the user's own dump. Every
// configuration of a cross product (filter and radius, filter table,
// precision, samples per pixel, threads) is reconstructed on its own, timed
// over N repeats, and measured against a reference: an image the user gives,
// or else the dump's own full image of the same configuration; the
// reference-free estimate from half buffers gives every row an error.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/reconstruct.h"

namespace pbrtfilm {

struct BenchConfig {
  FilterParams filter;
  int table = 16;                    // 0 = exact
  std::string precision = "double";  // double, float, pbrt-v3
  uint32_t spp = 0;                  // the first K camera samples of each pixel; 0 = all
  int threads = 1;
};

struct BenchOptions {
  ReconstructOptions base;  // inputs, policies, scales, crop (its filter, table and precision are replaced)
  std::vector<FilterParams> filters;
  std::vector<int> tables{16};
  std::vector<std::string> precisions{"double"};
  std::vector<uint32_t> spps{0};
  std::vector<int> threads;                // empty: all cores
  std::optional<FilterParams> recorded;    // the render's own filter (settings record or --pbrt-scene)
  std::optional<uint32_t> renderSpp;       // the render's samples per pixel, where known
  int repeat = 3;
  std::string reference;                   // an image; empty: the dump's full image
  double psnrPeak = 1;
  bool progress = false;                   // a bar on stderr
  void Validate() const;                   // throws UsageError naming the option
};

struct BenchRow {
  BenchConfig config;
  bool render = false;          // the render's own configuration
  std::vector<double> walls;    // seconds, one per repeat
  double wallMin = 0, wallMedian = 0;
  Timings phases;               // of the median run
  ErrorStats error;             // against the reference (have = false: none)
  std::string errorAgainst;     // "reference", "full dump image", or "" (none)
  std::optional<double> rmseEstimate, relMseEstimate;
  uint64_t samples = 0;         // camera samples the configuration used
  bool pareto = false;          // on the front of time against error
  double Error() const;         // RMSE against the reference, else the estimate; NaN if neither
};

struct BenchResult {
  std::vector<std::string> inputs;
  std::string reference;        // the image given, or ""
  std::string referenceNote;    // how the rows were measured, in words
  Point2i resolution;
  std::vector<BenchRow> rows;   // sorted by median wall time
  double psnrPeak = 1;
  int repeat = 1;
  std::optional<uint32_t> renderSpp;
  std::vector<std::string> skipped;  // combinations that cannot be made, and why
  std::vector<std::string> warnings; // "warning: ..." of the runs (reconstruct's), each once
};

BenchResult RunBench(const BenchOptions& o);

std::string BenchTable(const BenchResult& r);   // for a terminal
nlohmann::json BenchJson(const BenchResult& r); // schema pbrtfilm-bench/1 (docs/STATS.md)
std::string BenchCsv(const BenchResult& r);
// The plot (the bytes of a PNG drawn by gnuplot, through pipes: no file is
// made): error against time, and error against spp (log-log, one curve per
// filter configuration). Throws InputError naming `what` when gnuplot is
// missing or fails.
std::string BenchPlot(const BenchResult& r, const std::string& what);
// Throws InputError naming `png` unless gnuplot is on the PATH.
void CheckGnuplot(const std::string& png);

}  // namespace pbrtfilm
