// pbrtfilm's public API, part 3: two of the command line's tools in process,
// with its checks, messages and results: dealing dumps into shards for a
// farm (`pbrtfilm split`) and judging an image against a reference
// (`pbrtfilm compare`).
//
//   pbrtfilm::SplitReport s = pbrtfilm::SplitDump({"frame.bin"}, "out/shard", {4});
//   // s.shards: out/shard-0.bin ... out/shard-3.bin, each reconstructed with --partial, then merged
//
//   pbrtfilm::CompareSettings c;
//   c.failThreshold = 0.01;  c.failPercent = 1;     // pbrtfilm compare's options of the same names
//   pbrtfilm::ImageComparison r = pbrtfilm::CompareImageFiles("frame.exr", "reference.exr", c);
//   if (!r.pass) ...                                 // r.reasons says why, each with its figure
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pbrtfilm/dump.h"

namespace pbrtfilm {

// The options of `pbrtfilm split` (of the same names).
struct SplitSettings {
  int shards = 2;               // 1 .. 100000
  // Records per piece dealt round-robin when the total is not known in
  // advance (stdin, JSON dumps); binary files are cut into contiguous runs.
  size_t chunkRecords = 4096;
  int compress = 0;             // 0: plain blocks; 1 .. 19: compressed record blocks at this zstd level
  bool fsync = false;           // every shard and its folder
};
struct SplitReport {
  std::vector<std::string> shards;    // PREFIX-0.bin, PREFIX-1.bin, ... in order
  std::vector<uint64_t> records;      // records (camera samples and splats) in each
  uint64_t total = 0;                 // records read
  std::vector<std::string> warnings;  // the reader's
};
// Deals the records of the dumps (binary or JSON; several are one stream)
// into `settings.shards` binary dumps of equal record counts, each marked
// with which shard of how many it is and what it was cut from, so that
// `pbrtfilm merge` of their partial films is the image of the whole and
// knows a complete set. Throws Error (fewer records than shards: nothing is
// written; an output that is an input; bad input).
PBRTFILM_API SplitReport SplitDump(const std::vector<std::string>& inputs, const std::string& prefix,
                                   const SplitSettings& settings = {});

// The threshold options of `pbrtfilm compare` (of the same names; empty:
// not given). With none given, any value that differs by more than 1e-6
// fails (as OpenImageIO's idiff); only metric limits (failRmse, failRelmse,
// failMax, failPsnr) given: those judge alone.
struct CompareSettings {
  std::optional<double> failThreshold, failRelative, failPercent, hardFail;
  std::optional<double> failRmse, failRelmse, failMax, failPsnr;
  std::optional<double> warnThreshold, warnRelative, warnPercent, hardWarn;
  std::optional<double> warnRmse, warnRelmse, warnMax, warnPsnr;
  std::optional<double> psnrPeak;            // default 1
  std::string allowFailures, allowWarnings;  // a count ("12") or a share ("0.5%"); "" = not given
  double relEps = 1e-2;                      // epsilon of relMSE = mean((A-B)^2 / (B^2 + eps))
};
struct ImageComparison {
  std::string verdict;                      // "pass", "warn", "fail" or "cannot-judge"
  bool pass = false;                        // pass or warn
  int exitCode = 0;                         // pbrtfilm compare's: 0, 3 (fail), 4 (cannot judge)
  std::vector<std::string> reasons;         // of the verdict (none for a pass), each with its figure
  bool comparable = false;                  // some value is finite in both (else the figures are NaN)
  double rmse = NAN, relMse = NAN, maxAbs = NAN, meanAbs = NAN, psnr = NAN;
  int maxX = 0, maxY = 0, maxChannel = 0;   // where maxAbs is
  uint64_t pixels = 0, values = 0;          // pixels seen; values finite in both
  uint64_t pixelsFailing = 0, pixelsWarning = 0;  // over the fail / warn threshold test
  std::string json;                         // `pbrtfilm compare --json`'s report (schema pbrtfilm-compare/2)
};
// Compares image A (any format OpenImageIO reads) against the reference B
// over R, G, B and judges it. An image that cannot be judged (unreadable,
// another size, fewer than 3 channels) is the verdict "cannot-judge", not an
// exception. Throws Error on a bad threshold (naming it) or a partial film.
PBRTFILM_API ImageComparison CompareImageFiles(const std::string& a, const std::string& b,
                                               const CompareSettings& settings = {});

}  // namespace pbrtfilm
