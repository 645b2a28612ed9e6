#include "image/compare_verdict.h"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "base/errors.h"

namespace pbrtfilm {

JudgedComparison CompareAndJudge(const std::string& a, const std::string& b, const VerdictOptions& vo, double relEps,
                                 bool keepPixels) {
  JudgedComparison j;
  try {
    j.result = CompareImages(a, b, CompareOptions{relEps, vo.rules, keepPixels});
    j.verdict = Judge(j.result.stats, vo);
    j.read = true;
  } catch (const CannotJudgeError& e) {
    j.verdict = CannotJudge(e.what());
    j.read = false;
  }
  return j;
}

namespace {

nlohmann::json RuleJson(const PixelRule& r) {
  if (!r.on && !std::isfinite(r.hard)) return nullptr;
  return {{"threshold", r.on ? nlohmann::json(r.threshold) : nlohmann::json(nullptr)},
          {"relative", r.relative},
          {"allow_count", r.allowCount},
          {"allow_share", r.allowShare},
          {"hard", std::isfinite(r.hard) ? nlohmann::json(r.hard) : nlohmann::json(nullptr)}};
}

}  // namespace

std::string CompareJson(const std::string& a, const std::string& b, const VerdictOptions& vo, const JudgedComparison& jc) {
  using json = nlohmann::json;
  const CompareResult& r = jc.result;
  const Verdict& v = jc.verdict;
  const bool read = jc.read;
  const DiffStats& d = r.stats;
  const bool ok = read && d.Comparable();
  const auto fig = [&](double x) { return ok && std::isfinite(x) ? json(x) : json(nullptr); };
  const auto count = [&](bool on, uint64_t n) { return read && on ? json(n) : json(nullptr); };
  json j = {{"schema", "pbrtfilm-compare/2"}, {"a", InputName(a)}, {"b", InputName(b)},
            {"rmse", fig(d.rmse)}, {"relmse", fig(d.relMse)}, {"max_abs", fig(d.maxAbs)},
            {"max_at", ok ? json({d.maxX, d.maxY, d.maxC}) : json(nullptr)}, {"mean_abs", fig(d.meanAbs)},
            {"psnr", fig(d.Psnr(vo.psnrPeak))}, {"psnr_peak", vo.psnrPeak}, {"values", d.values},
            {"pixels", d.pixels},
            {"channels", read ? json({r.channelsA, r.channelsB}) : json(nullptr)},
            {"nonfinite", read ? json({{"nan_a", d.nanA}, {"inf_a", d.infA}, {"nan_b", d.nanB}, {"inf_b", d.infB},
                                       {"mismatch", d.mismatch}})
                               : json(nullptr)},
            {"same_data_window", read ? json(r.sameDataWindow) : json(nullptr)},
            {"pixels_failing", count(vo.rules.fail.on, d.failing)},
            {"pixels_warning", count(vo.rules.warn.on, d.warning)},
            {"pixels_over_hard_fail", count(std::isfinite(vo.rules.fail.hard), d.hardFailing)},
            {"pixels_over_hard_warn", count(std::isfinite(vo.rules.warn.hard), d.hardWarning)},
            {"thresholds", {{"fail", RuleJson(vo.rules.fail)}, {"warn", RuleJson(vo.rules.warn)}}},
            {"failed", v.failed}, {"warned", v.warned}, {"verdict", v.Name()}, {"reasons", v.Reasons()},
            {"pass", v.level == Verdict::Pass || v.level == Verdict::Warn}};
  if (read && vo.rules.fail.on) j["pixels_over_fail_threshold"] = d.failing;
  if (read && vo.rules.warn.on) j["pixels_over_warn_threshold"] = d.warning;
  return j.dump(2) + "\n";
}

std::string CompareLine(const VerdictOptions& vo, const JudgedComparison& j) {
  const CompareResult& r = j.result;
  const Verdict& v = j.verdict;
  const DiffStats& d = r.stats;
  std::string notes;
  if (!r.sameDataWindow) notes += ", data windows differ";
  if (r.channelsA != r.channelsB)
    notes += ", channels differ: A has " + std::to_string(r.channelsA) + ", B " + std::to_string(r.channelsB) +
             " (R, G, B compared)";
  std::string extra;
  if (d.nanA + d.infA + d.nanB + d.infB)
    extra = "  non-finite: A " + std::to_string(d.nanA) + " NaN " + std::to_string(d.infA) + " Inf, B " +
            std::to_string(d.nanB) + " NaN " + std::to_string(d.infB) + " Inf, " + std::to_string(d.mismatch) +
            " not in B";
  char buf[128];
  if (vo.rules.fail.on) {
    std::snprintf(buf, sizeof buf, "  %llu of %llu pixels over %g", (unsigned long long)d.failing,
                  (unsigned long long)d.pixels, vo.rules.fail.threshold);
    extra += buf;
  }
  std::string verdict = v.level == Verdict::Pass ? "PASS" : v.level == Verdict::Warn ? "WARN" : v.level == Verdict::Fail ? "FAIL" : "CANNOT JUDGE";
  for (size_t i = 0; i < v.Reasons().size(); ++i) verdict += (i ? "; " : " (") + v.Reasons()[i];
  if (!v.Reasons().empty()) verdict += ")";
  std::string line(512 + notes.size() + extra.size() + verdict.size(), '\0');
  int n;
  if (d.Comparable())
    n = std::snprintf(&line[0], line.size(),
                      "RMSE %.6g  relMSE %.6g  max abs %.6g at (%d, %d) channel %d  mean abs %.6g  PSNR %.4g dB  "
                      "(%llu values%s)%s  %s\n",
                      d.rmse, d.relMse, d.maxAbs, d.maxX, d.maxY, d.maxC, d.meanAbs, d.Psnr(vo.psnrPeak),
                      (unsigned long long)d.values, notes.c_str(), extra.c_str(), verdict.c_str());
  else
    n = std::snprintf(&line[0], line.size(), "no figures: nothing comparable (0 values of %llu pixels%s)%s  %s\n",
                      (unsigned long long)d.pixels, notes.c_str(), extra.c_str(), verdict.c_str());
  line.resize(n > 0 ? size_t(n) : 0);
  return line;
}

Image DiffOutputImage(const CompareResult& r, DiffKind kind, const DiffImageOptions& o, ImageFormat format,
                      const std::string& a, const std::string& b, Metadata& md) {
  md.strings.push_back({"diff_of", InputName(a) + " - " + InputName(b)});
  if (kind != DiffKind::Heatmap) {
    const bool signedDiff = kind == DiffKind::Signed;
    md.strings.push_back({"diff_kind", signedDiff ? "A - B" : "|A - B|"});
    md.floats.push_back({"diff_scale", float(o.scale)});
    return signedDiff ? SignedDiffImage(r, o.scale) : AbsDiffImage(r, o.scale);
  }
  Heatmap h = HeatmapImage(r, o.heatmapMax, o.heatmapLog);
  md.strings.push_back({"heatmap_colormap", "viridis"});
  md.strings.push_back({"heatmap_of", "max over R, G, B of |A - B|; magenta: NaN/Inf in A that B lacks"});
  md.strings.push_back({"heatmap_scale", h.log ? "log10" : "linear"});
  if (SpecOf(format).attributes == Attributes::Text) {  // PNG keeps text only
    char top[32], bottom[32];
    std::snprintf(top, sizeof top, "%.9g", h.top);
    std::snprintf(bottom, sizeof bottom, "%.9g", h.bottom);
    md.strings.push_back({"heatmap_max", top});
    md.strings.push_back({"heatmap_min", bottom});
  } else {
    md.floats.push_back({"heatmap_max", float(h.top)});
    md.floats.push_back({"heatmap_min", float(h.bottom)});
  }
  return std::move(h.image);
}

}  // namespace pbrtfilm
