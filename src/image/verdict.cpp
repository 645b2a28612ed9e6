#include "image/verdict.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/errors.h"

namespace pbrtfilm {

bool PixelRule::Over(double a, double b) const {
  const double d = std::abs(a - b);
  return d > threshold && d > relative * 0.5 * (std::abs(a) + std::abs(b));
}

bool VerdictOptions::Active() const {
  const auto set = [](const PixelRule& r) { return r.on || std::isfinite(r.hard); };
  return set(rules.fail) || set(rules.warn) || !metrics.empty();
}

void ParseAllowance(const std::string& option, const std::string& text, double& count, double& share) {
  const bool percent = !text.empty() && text.back() == '%';
  const std::string num = percent ? text.substr(0, text.size() - 1) : text;
  char* end = nullptr;
  const double v = num.empty() ? NAN : std::strtod(num.c_str(), &end);
  if (num.empty() || *end != '\0' || !std::isfinite(v) || v < 0 || (percent && v > 100) ||
      (!percent && v != std::floor(v)))
    throw UsageError(option + " " + text + ": expected a pixel count (12) or a percentage of the pixels (0.5%)");
  if (percent)
    share = v / 100;
  else
    count = v;
}

namespace {

struct NumberOption {
  const char* name;
  double PixelRule::*field;  // or null: a metric (or --fail-percent, --psnr-peak)
  bool fail;
};
const NumberOption kPixelOptions[] = {
    {"--fail-threshold", &PixelRule::threshold, true}, {"--fail-relative", &PixelRule::relative, true},
    {"--hard-fail", &PixelRule::hard, true},           {"--warn-threshold", &PixelRule::threshold, false},
    {"--warn-relative", &PixelRule::relative, false},  {"--hard-warn", &PixelRule::hard, false}};
const std::pair<const char*, Metric> kMetrics[] = {{"rmse", Metric::Rmse},
                                                   {"relmse", Metric::RelMse},
                                                   {"max", Metric::MaxAbs},
                                                   {"psnr", Metric::Psnr}};

// --fail-rmse ... --warn-psnr: the limit, checked.
bool AddMetric(const std::string& name, double v, VerdictOptions& o) {
  for (const auto& m : kMetrics)
    for (bool fail : {true, false}) {
      if (name != std::string(fail ? "--fail-" : "--warn-") + m.first) continue;
      if (!std::isfinite(v) || (m.second != Metric::Psnr && v < 0))
        throw UsageError(name + " must be a finite number" + (m.second == Metric::Psnr ? "" : " >= 0"));
      o.metrics.push_back({name, m.second, v, fail});
      return true;
    }
  return false;
}

// The number options of the pixel rules (and --fail-percent, --psnr-peak).
void AddNumber(const std::string& name, double v, VerdictOptions& o, bool& failGiven, bool& warnGiven) {
  if (AddMetric(name, v, o)) return;
  if (name == "--psnr-peak") {
    if (!(v > 0 && std::isfinite(v))) throw UsageError("--psnr-peak must be a finite number > 0");
    o.psnrPeak = v;
    return;
  }
  if (name == "--fail-percent" || name == "--warn-percent") {
    if (!(v >= 0 && v <= 100)) throw UsageError(name + " must be in [0, 100]");
    PixelRule& r = name == "--fail-percent" ? o.rules.fail : o.rules.warn;
    r.allowShare = std::max(r.allowShare, v / 100);
    (name == "--fail-percent" ? failGiven : warnGiven) = true;
    return;
  }
  for (const NumberOption& p : kPixelOptions) {
    if (name != p.name) continue;
    const bool hard = p.field == &PixelRule::hard;
    if (std::isnan(v) || v < 0 || (!hard && !std::isfinite(v)) || (hard && v == 0))
      throw UsageError(name + (hard ? " must be a number > 0 (inf: none)" : " must be a finite number >= 0"));
    PixelRule& rule = p.fail ? o.rules.fail : o.rules.warn;
    rule.*p.field = v;
    if (!hard) (p.fail ? failGiven : warnGiven) = true;
    return;
  }
  throw UsageError("unknown threshold option " + name);
}

}  // namespace

VerdictOptions MakeVerdictOptions(const ThresholdArgs& args, bool defaultPixelTest) {
  VerdictOptions o;
  bool failGiven = false, warnGiven = false;
  for (const auto& [name, v] : args.numbers) AddNumber(name, v, o, failGiven, warnGiven);
  double count = 0, share = 0;
  if (!args.allowFailures.empty()) {
    ParseAllowance("--allow-failures", args.allowFailures, count, share);
    o.rules.fail.allowCount = count;
    o.rules.fail.allowShare = std::max(o.rules.fail.allowShare, share);
    failGiven = true;
  }
  count = share = 0;
  if (!args.allowWarnings.empty()) {
    ParseAllowance("--allow-warnings", args.allowWarnings, count, share);
    o.rules.warn.allowCount = count;
    o.rules.warn.allowShare = std::max(o.rules.warn.allowShare, share);
    warnGiven = true;
  }
  const bool failMetric = std::any_of(o.metrics.begin(), o.metrics.end(), [](const MetricLimit& m) { return m.fail; });
  o.rules.fail.on = failGiven || (defaultPixelTest && !failMetric);
  o.rules.warn.on = warnGiven;
  return o;
}

double DiffStats::Psnr(double peak) const {
  return rmse > 0 ? 20 * std::log10(peak / rmse) : std::numeric_limits<double>::infinity();
}

DiffAccumulator::DiffAccumulator(const PixelRules& rules, double relEps) : rules_(rules), eps_(relEps) {}

void DiffAccumulator::AddPixel(const float* a, const float* b, int channels, int x, int y) {
  bool fail = false, warn = false, hardFail = false, hardWarn = false;
  for (int c = 0; c < channels; ++c) {
    const float fa = a[c], fb = b[c];
    st_.nanA += std::isnan(fa);
    st_.infA += std::isinf(fa);
    st_.nanB += std::isnan(fb);
    st_.infB += std::isinf(fb);
    if (!std::isfinite(fa) || !std::isfinite(fb)) {
      const bool same = (std::isnan(fa) && std::isnan(fb)) || (std::isinf(fa) && fa == fb);
      if (!same && !std::isfinite(fa)) {  // a value A should not have: over every rule
        ++st_.mismatch;
        fail = warn = hardFail = hardWarn = true;
      }
      continue;
    }
    const double va = fa, vb = fb, d = std::abs(va - vb);
    ++st_.values;
    sumAbs_ += d;
    sumSq_ += d * d;
    sumRel_ += d * d / (vb * vb + eps_);
    if (d > st_.maxAbs) {
      st_.maxAbs = d;
      st_.maxX = x;
      st_.maxY = y;
      st_.maxC = c;
    }
    fail |= rules_.fail.on && rules_.fail.Over(va, vb);
    warn |= rules_.warn.on && rules_.warn.Over(va, vb);
    hardFail |= d > rules_.fail.hard;
    hardWarn |= d > rules_.warn.hard;
  }
  ++st_.pixels;
  st_.failing += fail;
  st_.warning += warn;
  st_.hardFailing += hardFail;
  st_.hardWarning += hardWarn;
}

DiffStats DiffAccumulator::Finish() const {
  DiffStats s = st_;
  if (s.values) {
    const long double n = (long double)s.values;
    s.meanAbs = double(sumAbs_ / n);
    s.rmse = double(std::sqrt(sumSq_ / n));
    s.relMse = double(sumRel_ / n);
  }
  return s;
}

const char* Verdict::Name() const {
  static const char* const names[] = {"pass", "warn", "fail", "cannot-judge"};
  return names[level];
}

int Verdict::ExitCode() const { return level == Fail ? kExitDiffer : level == CannotJudge ? kExitCannotJudge : kExitOk; }

const std::vector<std::string>& Verdict::Reasons() const {
  static const std::vector<std::string> none;
  return level == CannotJudge ? unjudged : level == Fail ? failed : level == Warn ? warned : none;
}

Verdict CannotJudge(const std::string& reason) {
  Verdict v;
  v.level = Verdict::CannotJudge;
  v.unjudged.push_back(reason);
  return v;
}

Verdict Worse(const Verdict& a, const Verdict& b) {
  Verdict v = a;
  v.level = std::max(a.level, b.level);
  v.failed.insert(v.failed.end(), b.failed.begin(), b.failed.end());
  v.warned.insert(v.warned.end(), b.warned.begin(), b.warned.end());
  v.unjudged.insert(v.unjudged.end(), b.unjudged.begin(), b.unjudged.end());
  return v;
}

namespace {

std::string Fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

// "--fail-threshold 1e-06 --fail-relative 0.01: 12 of 100 pixels (12%) over it, more than 5 allowed"
void JudgeRule(const PixelRule& r, bool fail, uint64_t over, uint64_t hardOver, uint64_t pixels,
               std::vector<std::string>& out) {
  const std::string side = fail ? "fail" : "warn";
  if (r.on) {
    const double allowed = std::max(r.allowCount, std::floor(r.allowShare * double(pixels)));
    if (double(over) > allowed) {
      std::string name = "--" + side + "-threshold " + Fmt("%g", r.threshold);
      if (r.relative > 0) name += " --" + side + "-relative " + Fmt("%g", r.relative);
      out.push_back(name + Fmt(": %.0f of %.0f pixels (%.4g%%) over it, more than %.0f allowed", double(over),
                               double(pixels), 100.0 * double(over) / double(std::max<uint64_t>(1, pixels)), allowed));
    }
  }
  if (hardOver) out.push_back("--hard-" + side + " " + Fmt("%g: %.0f pixels over it", r.hard, double(hardOver)));
}

}  // namespace

Verdict Judge(const DiffStats& s, const VerdictOptions& o) {
  Verdict v;
  if (!s.Comparable())
    return CannotJudge(Fmt("nothing comparable: no value is finite in both images (%.0f pixels; A %.0f NaN %.0f Inf, ",
                           double(s.pixels), double(s.nanA), double(s.infA)) +
                       Fmt("reference %.0f NaN %.0f Inf)", double(s.nanB), double(s.infB)));
  if (!o.Active()) return v;
  if (s.mismatch)
    return CannotJudge(Fmt("%.0f values are NaN or Inf in A where the reference has none (or another class)",
                           double(s.mismatch)));
  JudgeRule(o.rules.fail, true, s.failing, s.hardFailing, s.pixels, v.failed);
  JudgeRule(o.rules.warn, false, s.warning, s.hardWarning, s.pixels, v.warned);
  for (const MetricLimit& m : o.metrics) {
    const double value = m.metric == Metric::Rmse     ? s.rmse
                         : m.metric == Metric::RelMse ? s.relMse
                         : m.metric == Metric::MaxAbs ? s.maxAbs
                                                      : s.Psnr(o.psnrPeak);
    const bool over = m.metric == Metric::Psnr ? value < m.limit : value > m.limit;
    if (over)
      (m.fail ? v.failed : v.warned)
          .push_back(m.option + Fmt(" %g: %.6g ", m.limit, value) + (m.metric == Metric::Psnr ? "below it" : "above it"));
  }
  v.level = !v.failed.empty() ? Verdict::Fail : !v.warned.empty() ? Verdict::Warn : Verdict::Pass;
  return v;
}

}  // namespace pbrtfilm
