#include "options.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <utility>

#include "base/errors.h"
#include "image/image_writer.h"
#include "pipeline/settings_resolve.h"

namespace pbrtfilm::cli {

void PrintWarnings(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) std::fprintf(stderr, "pbrtfilm: warning: %s\n", w.c_str());
}

std::string FilterNames() {
  std::string n;
  for (const FilterSpec& s : AllFilters())
    n += std::string(n.empty() ? "" : " | ") + s.name + (s.alias ? std::string(" (") + s.alias + ")" : "");
  return n;
}

std::string FormatExtensions() {
  std::string n;
  for (const FormatSpec& s : AllFormats())
    for (size_t k = 0; k < s.names.size(); ++k) n += std::string(n.empty() ? "" : k ? "/" : ", ") + "." + s.names[k];
  return n;
}

std::string FormatNames() {
  std::string n;
  for (const FormatSpec& s : AllFormats()) n += std::string(n.empty() ? "" : " | ") + s.names[0];
  return n;
}

void AddFilterOptions(CLI::App* r, FilterArgs& a) {
  r->add_option("--filter", a.filter,
                FilterNames() + "; default box, as pbrt-v3; a comma list makes several films");
  auto* rad = r->add_option("--radius", a.radius, "Filter radius in pixels, both axes (pbrt xwidth/ywidth)");
  auto* xr = r->add_option("--xradius", a.xradius, "Filter radius along x");
  auto* yr = r->add_option("--yradius", a.yradius, "Filter radius along y");
  xr->excludes(rad);
  yr->excludes(rad);
  for (const FilterSpec& s : AllFilters())
    for (const FilterParamSpec& p : s.params) {
      if (a.params.count(p.name)) continue;
      r->add_option(std::string("--") + p.name, a.params[p.name], p.help);
      if (p.fromPbrtV4) {  // pbrt-v4's form of the parameter (--sigma), right after it
        a.params[p.pbrtV4Name] = NAN;
        r->add_option(std::string("--") + p.pbrtV4Name, a.params[p.pbrtV4Name], p.pbrtV4Help)
            ->excludes(r->get_option(std::string("--") + p.name));
      }
    }
}

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  size_t b = 0;
  while (true) {
    const size_t e = s.find(',', b);
    out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}

std::vector<float> FloatList(const std::string& opt, const std::string& text) {
  std::vector<float> v;
  for (const std::string& t : SplitList(text)) {
    char* end = nullptr;
    errno = 0;
    const float x = std::strtof(t.c_str(), &end);
    if (t.empty() || *end) throw UsageError(opt + ": expected a number or a comma list of numbers, found \"" + text + "\"");
    if (errno == ERANGE)
      throw UsageError(opt + ": " + t + " is out of the range of a float (it would be " + FloatText(x) + ")");
    v.push_back(x);
  }
  return v;
}

namespace {

// A parameter option (--B) applies to the listed filters that have it.
void CheckParamOwners(const std::vector<FilterParams>& kinds, CLI::App& sub) {
  auto has = [&](FilterKind k) {
    for (const FilterParams& f : kinds)
      if (f.kind == k) return true;
    return false;
  };
  for (const std::string& opt : FilterParamOptions()) {
    if (!sub.count(opt)) continue;
    const FilterParamSpec* v4Form = FindPbrtV4Form(opt.substr(2));
    const std::string name = v4Form ? v4Form->name : opt.substr(2);
    bool listed = false;
    for (const FilterSpec& s : AllFilters()) listed |= FindParam(s.kind, name) && has(s.kind);
    if (!listed)
      throw UsageError(ParamOfOtherFilters(opt, name, std::string(FilterName(kinds[0].kind)) +
                                                          (kinds.size() > 1 ? " (nor the others listed)" : "")));
  }
}

// radii: --radius R,... (both axes), or --xradius X,... x --yradius Y,...;
// an empty one is the filter's own default.
std::vector<std::pair<std::optional<float>, std::optional<float>>> RadiusList(const FilterArgs& a, CLI::App& sub) {
  using R = std::optional<float>;
  std::vector<std::pair<R, R>> radii;
  if (sub.count("--radius")) {
    for (float r : FloatList("--radius", a.radius)) radii.push_back({r, r});
    return radii;
  }
  std::vector<R> xs = {R()}, ys = {R()};
  if (sub.count("--xradius")) xs.assign(1, R()), xs.clear();
  if (sub.count("--yradius")) ys.clear();
  if (sub.count("--xradius"))
    for (float x : FloatList("--xradius", a.xradius)) xs.push_back(x);
  if (sub.count("--yradius"))
    for (float y : FloatList("--yradius", a.yradius)) ys.push_back(y);
  for (const R& x : xs)
    for (const R& y : ys) radii.push_back({x, y});
  return radii;
}

}  // namespace

std::vector<FilterParams> FinishFilterList(const FilterArgs& a, CLI::App& sub, const FilterParams* base) {
  std::vector<FilterParams> kinds;
  if (base && !sub.count("--filter")) {
    kinds.push_back(*base);
  } else {
    for (const std::string& n : SplitList(a.filter)) kinds.push_back(DefaultFilterParams(ParseFilterKind(n)));
  }
  CheckParamOwners(kinds, sub);
  for (const FilterSpec& s : AllFilters())
    for (const FilterParamSpec& p : s.params) {
      if (!p.fromPbrtV4 || !sub.count(std::string("--") + p.pbrtV4Name)) continue;
      const float v = a.params.at(p.pbrtV4Name);  // --sigma
      if (!(v > 0) || !std::isfinite(v)) throw UsageError(std::string("--") + p.pbrtV4Name + " must be positive and finite");
    }
  const auto radii = RadiusList(a, sub);
  std::vector<FilterParams> out;
  for (FilterParams f : kinds) {
    for (const FilterParamSpec& p : SpecOf(f.kind).params) {
      if (sub.count(std::string("--") + p.name)) f.*p.field = a.params.at(p.name);
      if (p.fromPbrtV4 && sub.count(std::string("--") + p.pbrtV4Name))
        f.*p.field = p.fromPbrtV4(double(a.params.at(p.pbrtV4Name)));
    }
    for (const auto& r : radii) {
      FilterParams g = f;
      if (r.first) g.radius.x = *r.first;
      if (r.second) g.radius.y = *r.second;
      ValidateFilterParams(g);
      out.push_back(g);
    }
  }
  return out;
}

FilterParams FinishFilterArgs(const FilterArgs& a, CLI::App& sub, const FilterParams* base) {
  const std::vector<FilterParams> fs = FinishFilterList(a, sub, base);
  if (fs.size() != 1)
    throw UsageError(sub.get_name() + " takes one filter and one radius (lists make several films on reconstruct)");
  return fs[0];
}

std::vector<FilterParams> CheckFilterOptionsEarly(const FilterArgs& a, CLI::App& sub) {
  try {
    return FinishFilterList(a, sub);
  } catch (const UsageError&) {
    if (sub.count("--filter")) throw;
    for (const FilterSpec& spec : AllFilters()) {
      const FilterParams base = DefaultFilterParams(spec.kind);
      try {
        return FinishFilterList(a, sub, &base);
      } catch (const UsageError&) {
      }
    }
    throw;
  }
}

std::vector<std::string> GivenSettingOptions(CLI::App& sub) {
  std::vector<std::string> given;
  for (const std::string& opt : SettingOptions())
    if (const CLI::Option* o = sub.get_option_no_throw(opt); o && o->count()) given.push_back(opt);
  return given;
}

void AddNonfiniteOption(CLI::App* s, std::string& v) {
  s->add_option("--nonfinite", v,
                "Output pixels that come out NaN or Inf (from finite samples that overflow): keep (default; counted "
                "and reported), zero or error")
      ->check(CLI::IsMember({"keep", "zero", "error"}));
}

NonfinitePolicy ParseNonfinite(const std::string& v) {
  return v == "zero" ? NonfinitePolicy::Zero : v == "error" ? NonfinitePolicy::Error : NonfinitePolicy::Keep;
}

void AddCompressOptions(CLI::App* s, bool& compress, int& level, const std::string& help) {
  s->add_flag("--compress", compress, help);
  s->add_option("--compress-level", level, "zstd level of --compress (1 .. 19; default 3)")->check(CLI::Range(1, 19));
}

void AddVerdictOptions(CLI::App* s, VerdictArgs& v) {
  const char* group = "Thresholds (exit 3 on a failure, a warning prints and exits 0)";
  const std::pair<const char*, const char*> numbers[] = {
      {"--fail-threshold", "A value fails if |A-B| exceeds this (and --fail-relative); a pixel if one of its channels "
                           "does (default 1e-6 for compare, as idiff)"},
      {"--fail-relative", "A value fails only if also |A-B| > this * (|A|+|B|)/2 (idiff's -failrelative; default 0)"},
      {"--fail-percent", "Percent of the pixels allowed to fail (idiff's -failpercent; default 0)"},
      {"--hard-fail", "Fail if any one value differs by more than this, whatever --allow-failures says"},
      {"--fail-rmse", "Fail if RMSE exceeds this"},
      {"--fail-relmse", "Fail if relative MSE exceeds this"},
      {"--fail-max", "Fail if the largest absolute difference exceeds this"},
      {"--fail-psnr", "Fail if PSNR (dB, see --psnr-peak) is below this"},
      {"--warn-threshold", "A value warns if |A-B| exceeds this (and --warn-relative); default 1e-6 once a "
                           "--warn-threshold/-relative/-percent or --allow-warnings is given"},
      {"--warn-relative", "A value warns only if also |A-B| > this * (|A|+|B|)/2"},
      {"--warn-percent", "Percent of the pixels allowed to warn (default 0)"},
      {"--hard-warn", "Warn if any one value differs by more than this"},
      {"--warn-rmse", "Warn if RMSE exceeds this"},
      {"--warn-relmse", "Warn if relative MSE exceeds this"},
      {"--warn-max", "Warn if the largest absolute difference exceeds this"},
      {"--warn-psnr", "Warn if PSNR is below this"},
      {"--psnr-peak", "PSNR = 20 log10(peak / RMSE) (default 1; OpenImageIO's idiff uses 1 too)"}};
  for (const auto& [name, help] : numbers) s->add_option(name, v.numbers[name], help)->group(group);
  s->add_option("--allow-failures", v.allowFailures,
                "Pixels allowed to fail: a count (12) or a share (0.5%); the larger of it and --fail-percent")
      ->group(group);
  s->add_option("--allow-warnings", v.allowWarnings, "Pixels allowed to warn: a count or a share (0.5%)")->group(group);
}

VerdictOptions VerdictFromArgs(const VerdictArgs& v, const CLI::App& sub, bool defaultPixelTest) {
  ThresholdArgs t;
  for (const auto& [name, value] : v.numbers)
    if (sub.count(name)) t.numbers.push_back({name, value});
  if (sub.count("--allow-failures")) t.allowFailures = v.allowFailures.empty() ? " " : v.allowFailures;
  if (sub.count("--allow-warnings")) t.allowWarnings = v.allowWarnings.empty() ? " " : v.allowWarnings;
  return MakeVerdictOptions(t, defaultPixelTest);
}

void PrintVerdict(const Verdict& v, const std::string& what) {
  for (const std::string& w : v.warned) std::fprintf(stderr, "pbrtfilm: warning: %s: %s\n", what.c_str(), w.c_str());
  if (v.level == Verdict::Fail)
    for (const std::string& f : v.failed) std::fprintf(stderr, "pbrtfilm: FAIL: %s: %s\n", what.c_str(), f.c_str());
  for (const std::string& u : v.unjudged)
    std::fprintf(stderr, "pbrtfilm: cannot judge: %s: %s\n", what.c_str(), u.c_str());
}

void AddDisplayOptions(CLI::App* s, DisplayArgs& a) {
  s->add_option("--exposure", a.exposure,
                "Multiply the developed image by 2^STOPS before it is encoded (any format; recorded as "
                "pbrtfilm:exposure)");
  s->add_option("--tonemap", a.tonemap,
                "Tone curve before the sRGB encoding of 8-bit output (PNG): clamp (default: values above 1 clip), "
                "reinhard (x / (1 + x)) or aces (a filmic curve); recorded as pbrtfilm:tonemap")
      ->check(CLI::IsMember({"clamp", "reinhard", "aces"}));
}

DisplayTransform FinishDisplayOptions(const DisplayArgs& a, const CLI::App& sub) {
  DisplayTransform d;
  d.exposure = a.exposure;
  d.tonemap = ParseTonemap(a.tonemap);
  d.exposureGiven = sub.count("--exposure") > 0;
  d.tonemapGiven = sub.count("--tonemap") > 0;
  return d;
}

void AddDevelopOptions(CLI::App* s, DevelopArgs& d) {
  s->add_option("--format", d.format, FormatNames() + ": overrides the extension (needed for -o -)");
  s->add_option("--aov", d.aovs, "Extra channels: weight, count, variance")
      ->delimiter(',')
      ->check(CLI::IsMember({"weight", "count", "variance"}));
  s->add_flag("--half", d.half, "Half-float EXR output");
  s->add_option("--threads", d.threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 4096));
  s->add_option("--exr-compression", d.exrCompression, "EXR compression (default none)");
  AddNonfiniteOption(s, d.nonfinite);
  AddDisplayOptions(s, d.display);
  s->add_flag("--fsync", d.fsync, "fsync the output and its folder before exiting 0 (durable across a power loss)");
  s->add_flag("-q,--quiet", d.quiet, "No summary on stderr (warnings are still printed)");
}

}  // namespace pbrtfilm::cli
