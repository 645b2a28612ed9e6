// Verdicts: an image judged against a reference by thresholds, as a
// regression script needs it (compare, reconstruct --reference):
//   pass, warn (exit 0, printed), fail (exit 3), cannot judge (exit 4).
//
// The per-value test is OpenImageIO idiff's: a value of A is over a rule when
//   |A - B| > threshold  and  |A - B| > relative * (|A| + |B|) / 2
// (relative 0, the default, leaves the absolute test alone). A pixel is over
// when one of its channels is. A rule fails when more pixels are over it than
// it allows (a count, or a share of the pixels: the larger of the two), or
// when one value exceeds its hard limit, whatever the count.
#pragma once
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace pbrtfilm {

// One side (fail or warn) of the per-pixel test.
struct PixelRule {
  bool on = false;                  // the threshold test applies
  double threshold = 1e-6;          // absolute (idiff's default)
  double relative = 0;              // 0: none
  double allowCount = 0;            // pixels allowed over it
  double allowShare = 0;            // share of the pixels allowed over it, in [0, 1]
  double hard = std::numeric_limits<double>::infinity();  // any value over it: over, whatever the count
  bool Over(double a, double b) const;  // the value pair is over the threshold test
};
struct PixelRules {
  PixelRule fail, warn;
};

enum class Metric { Rmse, RelMse, MaxAbs, Psnr };
struct MetricLimit {
  std::string option;  // "--fail-rmse"
  Metric metric;
  double limit;
  bool fail;  // else a warning
};

struct VerdictOptions {
  PixelRules rules;
  std::vector<MetricLimit> metrics;
  double psnrPeak = 1;
  // A threshold was asked for (or is a default): a NaN/Inf in A that the
  // reference lacks makes the image unjudgeable. Without one, only an image
  // with nothing comparable is (reconstruct --reference without thresholds).
  bool Active() const;
};

// The threshold options as given on a command line: (option, value) for each
// number given, and the --allow-failures / --allow-warnings text ("N" or "P%").
struct ThresholdArgs {
  std::vector<std::pair<std::string, double>> numbers;  // --fail-rmse ... --hard-warn, --fail-percent, --psnr-peak
  std::string allowFailures, allowWarnings;             // "" when not given
};
// Checks them (UsageError naming the option) and builds the options.
// defaultPixelTest: the fail rule applies with idiff's 1e-6 unless only
// metric thresholds (--fail-rmse/-relmse/-max/-psnr) are given (compare);
// otherwise it applies only when one of its options is given (reconstruct).
VerdictOptions MakeVerdictOptions(const ThresholdArgs& args, bool defaultPixelTest);
// "12" -> count 12, "0.5%" -> share 0.005; throws UsageError naming `option`.
void ParseAllowance(const std::string& option, const std::string& text, double& count, double& share);

// The figures of A against B over the values finite in both, and the pixels
// over each rule.
struct DiffStats {
  uint64_t pixels = 0, values = 0;  // pixels seen; values finite in both (the figures' count)
  uint64_t nanA = 0, infA = 0, nanB = 0, infB = 0;
  uint64_t mismatch = 0;            // non-finite in A where B is finite or of another class
  uint64_t failing = 0, warning = 0;        // pixels over the fail / warn threshold test
  uint64_t hardFailing = 0, hardWarning = 0;  // pixels with a value over --hard-fail / --hard-warn
  double meanAbs = 0, rmse = 0, relMse = 0, maxAbs = 0;
  int maxX = 0, maxY = 0, maxC = 0;
  bool Comparable() const { return values > 0; }
  double Psnr(double peak) const;  // infinite when RMSE is 0
};

// Adds pixels of A and B one at a time, in any order that is the same run to
// run (the sums are in that order).
class DiffAccumulator {
 public:
  explicit DiffAccumulator(const PixelRules& rules = {}, double relEps = 1e-2);
  void AddPixel(const float* a, const float* b, int channels, int x, int y);
  DiffStats Finish() const;

 private:
  PixelRules rules_;
  double eps_;
  long double sumAbs_ = 0, sumSq_ = 0, sumRel_ = 0;
  DiffStats st_;
};

struct Verdict {
  enum Level { Pass = 0, Warn = 1, Fail = 2, CannotJudge = 3 };
  Level level = Pass;
  std::vector<std::string> failed, warned, unjudged;  // reasons, each with its figure
  const char* Name() const;          // "pass", "warn", "fail", "cannot-judge"
  int ExitCode() const;              // 0, 0, 3, 4
  const std::vector<std::string>& Reasons() const;  // of the level (none for pass)
};
Verdict Judge(const DiffStats& s, const VerdictOptions& o);
Verdict CannotJudge(const std::string& reason);
// The worse of the two (for several films), their reasons kept.
Verdict Worse(const Verdict& a, const Verdict& b);

}  // namespace pbrtfilm
