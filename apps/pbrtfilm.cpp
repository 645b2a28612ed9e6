// pbrtfilm: turns a dump of renderer samples into the image pbrt-v3's film
// would have written. Each subcommand fills a params struct and calls the
// library; every error path returns a documented exit code:
//   0 success, 1 bad input or I/O error, 2 usage error.
#include <CLI/CLI.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <functional>
#include <cerrno>
#include <cmath>
#include <map>
#include <sstream>
#include <cstdio>
#include <iostream>
#include <limits>
#include <optional>

#include <nlohmann/json.hpp>

#include "errors.h"
#include "output_file.h"
#include "memory_budget.h"
#include "develop.h"
#include "docgen.h"
#include "dump_writer.h"
#include "engine_options.h"
#include "explain.h"
#include "info.h"
#include "synth.h"
#include "partial.h"
#include "film_output.h"
#include "pbrt_scene.h"
#include "reconstruct.h"
#include "report.h"
#include "annotate.h"
#include "bench.h"
#include "settings_resolve.h"
#include "compare.h"
#include "verdict.h"
#include "accumulate_kernel.h"
#include "cli_extras.h"
#include "image_info.h"
#include "pbrtfilm/version.h"

using namespace pbrtfilm;

namespace {

const char* kExitCodes =
    "\nExit codes: 0 success (a pass, or warnings only), 1 bad input or I/O error (the message names the\n"
    "file and the byte offset or JSON path), 2 usage error (bad or contradictory options), 3 fail: the\n"
    "images differ beyond a threshold (compare, reconstruct --reference), 4 cannot judge: an image\n"
    "unreadable, of another size or without R, G, B, nothing comparable (no value finite in both), or a\n"
    "NaN/Inf in A where the reference has none.\n";


// The filter options, shared by reconstruct and synth.
struct FilterArgs {
  std::string filter = "box";          // a comma list on reconstruct (several films)
  std::string radius, xradius, yradius;  // comma lists of numbers
  std::map<std::string, float> params;  // --NAME for each filter parameter (filters.h AllFilters)
  float sigma = NAN;
};

// "box | triangle | ... | sinc (lanczos)", from the filter table.
std::string FilterNames() {
  std::string n;
  for (const FilterSpec& s : AllFilters())
    n += std::string(n.empty() ? "" : " | ") + s.name + (s.alias ? std::string(" (") + s.alias + ")" : "");
  return n;
}

// ".exr, .pfm, .png, .tif/.tiff, .hdr", from the format table.
std::string FormatExtensions() {
  std::string n;
  for (const FormatSpec& s : AllFormats())
    for (size_t k = 0; k < s.names.size(); ++k) n += std::string(n.empty() ? "" : k ? "/" : ", ") + "." + s.names[k];
  return n;
}

// "exr | pfm | png | tif | hdr", from the format table.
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
      if (std::string(p.name) == "alpha")
        r->add_option("--sigma", a.sigma, "Gaussian standard deviation, pbrt-v4's parameter: alpha = 1 / (2 sigma^2)")
            ->excludes(r->get_option("--alpha"));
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

// The filters from the options: the combinations of the --filter and radius
// lists (one without lists); without --filter, `base` (a scene's). A
// parameter (--B) applies to the listed filters that have it.
std::vector<FilterParams> FinishFilterList(const FilterArgs& a, CLI::App& sub, const FilterParams* base = nullptr) {
  std::vector<FilterParams> kinds;
  if (base && !sub.count("--filter")) {
    kinds.push_back(*base);
  } else {
    for (const std::string& n : SplitList(a.filter)) kinds.push_back(DefaultFilterParams(ParseFilterKind(n)));
  }
  auto has = [&](FilterKind k) {
    for (const FilterParams& f : kinds)
      if (f.kind == k) return true;
    return false;
  };
  // a parameter option applies to the listed filters that have it
  for (const std::string& opt : FilterParamOptions()) {
    if (!sub.count(opt)) continue;
    const std::string name = opt == "--sigma" ? "alpha" : opt.substr(2);
    std::string owners;
    bool listed = false;
    for (const FilterSpec& s : AllFilters())
      if (FindParam(s.kind, name)) {
        owners += std::string(owners.empty() ? "" : " or ") + s.name;
        listed |= has(s.kind);
      }
    if (!listed)
      throw UsageError(opt + " applies to the " + owners + " filter, not " + FilterName(kinds[0].kind) +
                       (kinds.size() > 1 ? " (nor the others listed)" : ""));
  }
  if (sub.count("--sigma") && (!(a.sigma > 0) || !std::isfinite(a.sigma)))
    throw UsageError("--sigma must be positive and finite");
  // radii: --radius R,... (both axes), or --xradius X,... x --yradius Y,...
  using R = std::optional<float>;  // empty: the filter's own default
  std::vector<std::pair<R, R>> radii;
  if (sub.count("--radius")) {
    for (float r : FloatList("--radius", a.radius)) radii.push_back({r, r});
  } else {
    std::vector<R> xs = {R()}, ys = {R()};
    if (sub.count("--xradius")) xs.assign(1, R()), xs.clear();
    if (sub.count("--yradius")) ys.clear();
    if (sub.count("--xradius"))
      for (float x : FloatList("--xradius", a.xradius)) xs.push_back(x);
    if (sub.count("--yradius"))
      for (float y : FloatList("--yradius", a.yradius)) ys.push_back(y);
    for (const R& x : xs)
      for (const R& y : ys) radii.push_back({x, y});
  }
  std::vector<FilterParams> out;
  for (FilterParams f : kinds) {
    for (const FilterParamSpec& p : SpecOf(f.kind).params)
      if (sub.count(std::string("--") + p.name)) f.*p.field = a.params.at(p.name);
    if (f.kind == FilterKind::Gaussian && sub.count("--sigma"))
      f.alpha = float(1.0 / (2.0 * double(a.sigma) * double(a.sigma)));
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

// One filter (synth, info).
FilterParams FinishFilterArgs(const FilterArgs& a, CLI::App& sub, const FilterParams* base = nullptr) {
  const std::vector<FilterParams> fs = FinishFilterList(a, sub, base);
  if (fs.size() != 1)
    throw UsageError(sub.get_name() + " takes one filter and one radius (lists make several films on reconstruct)");
  return fs[0];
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

// The threshold options of every command that judges an image against a
// reference (compare, reconstruct --reference): one group, one meaning
// (src/verdict.h).
struct VerdictArgs {
  std::map<std::string, double> numbers;  // by option name
  std::string allowFailures, allowWarnings;
};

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

// The options given, checked (UsageError naming the option).
VerdictOptions VerdictFromArgs(const VerdictArgs& v, const CLI::App& sub, bool defaultPixelTest) {
  ThresholdArgs t;
  for (const auto& [name, value] : v.numbers)
    if (sub.count(name)) t.numbers.push_back({name, value});
  if (sub.count("--allow-failures")) t.allowFailures = v.allowFailures.empty() ? " " : v.allowFailures;
  if (sub.count("--allow-warnings")) t.allowWarnings = v.allowWarnings.empty() ? " " : v.allowWarnings;
  return MakeVerdictOptions(t, defaultPixelTest);
}

// Prints a verdict's reasons on stderr (also under -q): warnings, failures,
// what could not be judged, each prefixed with `what`.
void PrintVerdict(const Verdict& v, const std::string& what) {
  for (const std::string& w : v.warned) std::fprintf(stderr, "pbrtfilm: warning: %s: %s\n", what.c_str(), w.c_str());
  if (v.level == Verdict::Fail)
    for (const std::string& f : v.failed) std::fprintf(stderr, "pbrtfilm: FAIL: %s: %s\n", what.c_str(), f.c_str());
  for (const std::string& u : v.unjudged)
    std::fprintf(stderr, "pbrtfilm: cannot judge: %s: %s\n", what.c_str(), u.c_str());
}

struct CompareArgs {
  std::string a, b;
  VerdictArgs verdict;
  double eps = 1e-2, diffScale = 1, heatmapMax = 0;
  std::string diffImage, diffSigned, diffHeatmap;
  bool json = false, quiet = false, fsync = false, heatmapLog = false;
};

void AddCompare(CLI::App& app, CompareArgs& c) {
  CLI::App* s = app.add_subcommand("compare", "Error metrics and a verdict between two images (B is the reference)");
  s->footer(std::string("\nVerdict: with no threshold option, any value that differs by more than 1e-6 fails (as "
                        "idiff). Only --fail-rmse/-relmse/-max/-psnr given: those judge alone. Each threshold "
                        "exceeded is named with its figure. Cannot judge (exit 4): an image unreadable, other sizes, "
                        "fewer than 3 channels, no value finite in both, a NaN/Inf in A the reference lacks. A and B "
                        "may be - (stdin, not both) or a pipe (<(...)).\n") + kExitCodes);
  s->add_option("A", c.a, "Image to test (- is stdin)")->required();
  s->add_option("B", c.b, "Reference image (- is stdin)")->required();
  AddVerdictOptions(s, c.verdict);
  s->add_option("--rel-eps", c.eps, "epsilon in relMSE = mean((A-B)^2 / (B^2 + eps)) (default 1e-2)");
  s->add_option("--diff-image", c.diffImage, "Write |A - B| (times --diff-scale) over the union of the data windows");
  s->add_option("--diff-signed", c.diffSigned, "Write A - B (times --diff-scale), signed: EXR, PFM or TIFF keep the sign");
  s->add_option("--diff-heatmap", c.diffHeatmap,
                "Write each pixel's largest |A - B| through the viridis colour map (EXR, PNG or TIFF; the scale is "
                "in its metadata, pbrtfilm:heatmap_*); magenta: a NaN/Inf of A that B lacks");
  s->add_option("--heatmap-max", c.heatmapMax, "The difference at the top of the heat map (default: the largest)");
  s->add_flag("--heatmap-log", c.heatmapLog, "Heat map on a log scale: six decades below --heatmap-max");
  s->add_option("--diff-scale", c.diffScale, "Scale of the --diff-image and --diff-signed images (default 1)");
  s->add_flag("--fsync", c.fsync, "fsync the difference images and their folder");
  s->add_flag("--json", c.json, "Print the metrics and the verdict as JSON (schema pbrtfilm-compare/2, docs/STATS.md)");
  s->add_flag("-q,--quiet", c.quiet, "No report on stdout (the exit status is the verdict; its reasons still go to "
                                     "stderr); --json still prints");
}

struct MergeArgs {
  std::vector<std::string> parts;
  std::string output;
  bool partial = false, half = false, quiet = false, fsync = false;
  bool allowDuplicates = false, requireComplete = false;
  std::vector<std::string> aovs;
  int threads = 0;
  std::string exrCompression, nonfinite = "keep", format;
  DisplayArgs display;
};

// The options merge and develop share: the output and how it is developed.
void AddDevelopOptions(CLI::App* s, MergeArgs& m) {
  s->add_option("--format", m.format, FormatNames() + ": overrides the extension (needed for -o -)");
  s->add_option("--aov", m.aovs, "Extra channels: weight, count, variance")
      ->delimiter(',')
      ->check(CLI::IsMember({"weight", "count", "variance"}));
  s->add_flag("--half", m.half, "Half-float EXR output");
  s->add_option("--threads", m.threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 4096));
  s->add_option("--exr-compression", m.exrCompression, "EXR compression (default none)");
  AddNonfiniteOption(s, m.nonfinite);
  AddDisplayOptions(s, m.display);
  s->add_flag("--fsync", m.fsync, "fsync the output and its folder before exiting 0 (durable across a power loss)");
  s->add_flag("-q,--quiet", m.quiet, "No summary on stderr (warnings are still printed)");
}

void AddMerge(CLI::App& app, MergeArgs& m) {
  CLI::App* s = app.add_subcommand("merge", "Sum partial films (reconstruct --partial) exactly and develop them");
  s->footer(kExitCodes);
  s->add_option("parts", m.parts, "Partial films (EXR written by reconstruct --partial or merge --partial)")->required();
  s->add_option("-o,--output", m.output, "Output image, or a merged partial film with --partial; - is stdout")->required();
  s->add_flag("--partial", m.partial, "Write the merged accumulators instead of the image");
  s->add_flag("--allow-duplicates", m.allowDuplicates,
              "Merge parts that hold the same records over the same pixels (refused by default: they would count twice)");
  s->add_flag("--require-complete", m.requireComplete,
              "An incomplete set of split shards is an error (default: a warning)");
  AddDevelopOptions(s, m);
}

void AddDevelop(CLI::App& app, MergeArgs& m) {
  CLI::App* s = app.add_subcommand("develop", "Develop one partial film (reconstruct --partial) into an image");
  s->footer(kExitCodes);
  s->add_option("partial", m.parts, "A partial film (EXR written by reconstruct --partial or merge --partial)")
      ->required()
      ->expected(1);
  s->add_option("-o,--output", m.output, "Output image; - is stdout (with --format)")->required();
  AddDevelopOptions(s, m);
}

// merge PART... -o OUT, and develop PARTIAL -o OUT (one part, always an image).
int RunMerge(const MergeArgs& m, const CLI::App& sub, bool develop) {
  const ImageFormat fmt = OutputFormat(m.output, m.format);
  if (m.partial && fmt != ImageFormat::EXR) throw UsageError("--partial writes an EXR, not " + m.output);
  if (m.partial && (m.half || !m.aovs.empty()))
    throw UsageError("--partial keeps every accumulator in full precision; --half and --aov do not apply");
  const int threads = m.threads > 0 ? m.threads : HardwareThreads();
  WriteOptions wo;
  wo.half = m.half;
  wo.threads = threads;
  wo.exrCompression = m.exrCompression;
  wo.output.fsync = m.fsync;
  wo.display = FinishDisplayOptions(m.display, sub);
  if (m.partial && wo.display.Given())
    throw UsageError("--exposure and --tonemap apply to a developed image, not to a merged partial film (--partial)");
  ValidateWriteOptions(fmt, wo, m.aovs.size());
  CheckOutputPaths(m.parts, {{"output", m.output}});
  OutputFile out(m.output, wo.output);
  MergeResult r = MergePartials(m.parts, MergeOptions{m.allowDuplicates, m.requireComplete});
  for (auto& w : r.warnings) std::fprintf(stderr, "pbrtfilm: warning: %s\n", w.c_str());
  const FilmOutputJob job{fmt, wo, DevelopOptions{r.splatScale, r.scale, threads}, ParseNonfinite(m.nonfinite), m.aovs,
                          m.partial, nullptr, "", {}};
  const FilmOutputResult w = WriteFilm(out, r.film, job, [&](const DevelopStats& st, const NonfiniteStats& nf) {
    Metadata md = r.metadata;
    if (!m.partial) {
      md.strings.push_back({"fragile_pixels", std::to_string(st.fragilePixels)});
      AddNonfiniteMetadata(md, nf);
    }
    return md;
  });
  const NonfiniteStats& nf = w.nonfinite;
  out.Commit();
  if (nf.nan + nf.inf) std::fprintf(stderr, "pbrtfilm: warning: %s\n", NonfiniteWarning(nf, m.nonfinite).c_str());
  if (!m.quiet) {
    const Bounds2i b = r.film->GetCroppedPixelBounds();
    const std::string what = develop ? "developed partial film " + m.parts[0]
                                     : "merged " + std::to_string(r.parts) + " partial films";
    std::fprintf(stderr, "pbrtfilm: %s (%llu camera samples, %llu splats) -> %s (x [%d, %d) y [%d, %d))\n",
                 what.c_str(), (unsigned long long)r.samples, (unsigned long long)r.splats, m.output.c_str(), b.pMin.x,
                 b.pMax.x, b.pMin.y, b.pMax.y);
  }
  return kExitOk;
}

struct SplitArgs {
  std::vector<std::string> inputs;
  std::string prefix;
  int n = 2;
  size_t chunk = 4096;
  bool quiet = false, fsync = false, compress = false;
  int level = kDefaultPackLevel;
};

void AddSplit(CLI::App& app, SplitArgs& a) {
  CLI::App* s = app.add_subcommand("split", "Split dumps into N binary shards of equal record counts, for merge");
  s->footer(kExitCodes);
  s->add_option("inputs", a.inputs, "Sample dumps (binary or JSON; - reads stdin)")->required();
  s->add_option("-n,--shards", a.n, "Number of shards (default 2)")->check(CLI::Range(1, 100000));
  s->add_option("-o,--output", a.prefix, "Shards are written as PREFIX-0.bin, PREFIX-1.bin, ...")->required();
  s->add_option("--chunk-records", a.chunk,
                "Records per piece dealt round-robin when the total is not known in advance (stdin, JSON; default "
                "4096); binary files are cut into N contiguous runs of equal size")
      ->check(CLI::Range(1, 1 << 30));
  s->add_flag("--fsync", a.fsync, "fsync every shard and its folder before exiting 0");
  s->add_flag("--compress", a.compress,
              "Write the shards' records as compressed record blocks (format version 2, kind 3: byte planes and "
              "zstd, lossless; docs/SAMPLE_FORMAT.md)");
  s->add_option("--compress-level", a.level, "zstd level of --compress (1 .. 19; default 3)")->check(CLI::Range(1, 19));
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr (warnings are still printed)");
}

int RunSplit(const SplitArgs& a) {
  // PREFIX names files: PREFIX-0.bin ... (not stdout, a device or a folder)
  struct stat ps {};
  if (a.prefix == "-" || a.prefix.empty() || a.prefix.back() == '/')
    throw UsageError("split: -o \"" + a.prefix + "\": the shards are files PREFIX-0.bin, PREFIX-1.bin, ...: give a "
                     "prefix such as shard or out/shard");
  if (::stat(a.prefix.c_str(), &ps) == 0 && !S_ISREG(ps.st_mode))
    throw UsageError("split: -o " + a.prefix + ": is " + (S_ISDIR(ps.st_mode) ? "a folder" : "a device or a FIFO") +
                     "; the shards are files " + a.prefix + "-0.bin ...: give a prefix such as " +
                     (S_ISDIR(ps.st_mode) ? a.prefix + "/shard" : std::string("shard")));
  std::vector<NamedPath> shards;
  for (int i = 0; i < a.n; ++i) shards.push_back({"shard", a.prefix + "-" + std::to_string(i) + ".bin"});
  CheckOutputPaths(a.inputs, shards);
  ReaderOptions ro;
  ro.chunkRecords = a.chunk;
  auto src = OpenDumps(a.inputs, ro);
  // Every shard records which of how many it is and the hash of the whole
  // input (filled in at the end), so that merge can tell a complete shard set
  // from an incomplete one and a shard from the dump it was cut from.
  Header h = src->GetHeader();
  h.split = SplitInfo{true, 0, uint32_t(a.n), 0, 0};
  std::vector<std::unique_ptr<BinaryDumpWriter>> out;
  for (auto& sh : shards) {
    out.push_back(std::make_unique<BinaryDumpWriter>(sh.path, h, OutputOptions{a.fsync}));
    if (a.compress) out.back()->SetCompression(a.level);
  }
  // Records are dealt, not chunks. With the total T known (binary files, from
  // their block headers) shard s gets the records [ceil(s T / N), ceil((s+1) T / N))
  // in dump order. Otherwise (stdin, JSON) pieces go round-robin, one record
  // per shard in the first round and twice as many each round up to
  // --chunk-records: every shard is within one piece of T / N and none is
  // empty when there are at least N records.
  const DumpCounts known = ScanCounts(a.inputs);
  const uint64_t total = known.known ? known.samples + known.splats : 0;
  if (known.known && total < uint64_t(a.n))
    throw UsageError("split: " + std::to_string(total) + " record" + (total == 1 ? "" : "s") + " cannot make " +
                     std::to_string(a.n) + " non-empty shards");
  size_t shard = 0;
  uint64_t piece = 1, left = 1;  // round-robin state
  // The shard of the next record and how many records from there stay in it.
  auto nextRun = [&](uint64_t index) -> std::pair<size_t, uint64_t> {
    if (known.known) {
      const uint64_t s = std::min<uint64_t>(uint64_t(a.n) - 1, index * uint64_t(a.n) / total);
      return {size_t(s), ((s + 1) * total + uint64_t(a.n) - 1) / uint64_t(a.n) - index};
    }
    if (left == 0) {
      if (++shard == out.size()) {
        shard = 0;
        piece = std::min<uint64_t>(piece * 2, a.chunk);
      }
      left = piece;
    }
    return {shard, left};
  };
  std::vector<uint64_t> perShard(out.size(), 0);
  SampleChunk c;
  uint64_t records = 0, hash = 0;
  while (src->Next(c)) {
    // the chunk's records in order: its samples, then its splats
    for (int kind = 1; kind <= 2; ++kind) {
      const RecordVector& v = kind == 1 ? c.samples : c.splats;
      for (size_t i = 0; i < v.size();) {
        const auto run = nextRun(records + i);
        const size_t n = size_t(std::min<uint64_t>(v.size() - i, run.second));
        out[run.first]->WriteBlock(uint32_t(kind), v.data() + i, n);
        perShard[run.first] += n;
        if (!known.known) left -= n;
        i += n;
      }
      records += v.size();
    }
    hash += ChunkHash(c);
  }
  for (size_t i = 0; i < out.size(); ++i)
    if (perShard[i] == 0)
      throw InputError("split: shard " + std::to_string(i) + " would be empty (" + std::to_string(records) +
                       " records for " + std::to_string(a.n) + " shards); nothing written");
  for (size_t i = 0; i < out.size(); ++i) {
    out[i]->SetSplit(SplitInfo{true, uint32_t(i), uint32_t(a.n), hash, records});
    out[i]->Close();
  }
  for (auto& wmsg : src->Stats().warnings) std::fprintf(stderr, "pbrtfilm: warning: %s\n", wmsg.c_str());
  if (!a.quiet)
    std::fprintf(stderr, "pbrtfilm: %llu records -> %d shards %s-*.bin\n", (unsigned long long)records, a.n,
                 a.prefix.c_str());
  return kExitOk;
}

struct AnnotateArgs {
  AnnotateOptions o;
  bool quiet = false, compress = false;
  int level = kDefaultPackLevel;
};

void AddAnnotate(CLI::App& app, AnnotateArgs& a) {
  CLI::App* s = app.add_subcommand(
      "annotate", "Copy a dump with the settings of the scene it was rendered from (a self-describing dump)");
  s->footer(std::string("\nThe copy is format version 2 with a settings record (docs/SAMPLE_FORMAT.md) read from the "
                        "scene's Film, PixelFilter, Sampler and Integrator; its records are the input's, byte for byte "
                        "and block for block (with --compress: in compressed blocks). reconstruct, explain, info and merge then need no filter options.\n\n"
                        "Examples:\n  pbrtfilm annotate data/example.bin --pbrt-scene data/example.pbrt -o example-v2.bin\n"
                        "  pbrtfilm reconstruct example-v2.bin -o example.exr\n") +
            kExitCodes);
  s->add_option("input", a.o.input, "The dump (binary or JSON; - reads stdin)")->required();
  s->add_option("--pbrt-scene", a.o.scene, "The pbrt-v3 or pbrt-v4 scene file the dump was rendered from")->required();
  s->add_option("-o,--output", a.o.output, "The annotated dump (binary)")->required();
  s->add_flag("--replace", a.o.replace,
              "The input already records settings that differ from the scene's: write the scene's (else an error)");
  s->add_flag("--fsync", a.o.fsync, "fsync the output and its folder before exiting 0");
  s->add_flag("--compress", a.compress,
              "Write the records as compressed record blocks (kind 3: byte planes and zstd, lossless; the same records "
              "in the same blocks)");
  s->add_option("--compress-level", a.level, "zstd level of --compress (1 .. 19; default 3)")->check(CLI::Range(1, 19));
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr (warnings are still printed)");
}

int RunAnnotate(const AnnotateArgs& a) {
  if (a.o.output == "-") throw UsageError("annotate: -o - is not supported: give a file name");
  CheckOutputPaths({a.o.input, a.o.scene}, {{"output", a.o.output}});
  AnnotateOptions o = a.o;
  if (a.compress) o.compress = a.level;
  const AnnotateResult r = Annotate(o);
  for (auto& w : r.warnings) std::fprintf(stderr, "pbrtfilm: warning: %s\n", w.c_str());
  if (!r.replaced.empty()) std::fprintf(stderr, "pbrtfilm: warning: replaced the dump's settings: %s\n", r.replaced.c_str());
  if (!a.quiet) {
    std::string l;
    for (const auto& [k, v] : SettingsLines(r.settings)) l += (l.empty() ? "" : "; ") + k + " " + v;
    std::fprintf(stderr, "pbrtfilm: %llu camera samples, %llu splats in %llu blocks -> %s (settings: %s)\n",
                 (unsigned long long)r.samples, (unsigned long long)r.splats, (unsigned long long)r.blocks,
                 a.o.output.c_str(), l.c_str());
  }
  return kExitOk;
}

struct CompressArgs {
  CompressOptions o;
  bool quiet = false, plain = false;
};

void AddCompress(CLI::App& app, CompressArgs& a) {
  CLI::App* s = app.add_subcommand("compress", "Copy a dump with every block compressed (lossless, 2-4x smaller)");
  s->footer(std::string("\nThe copy is binary format version 2 whose blocks are compressed record blocks (kind 3, "
                        "docs/SAMPLE_FORMAT.md): each block's records as 24 byte planes, compressed with zstd. The "
                        "records come back bit for bit, block for block, with the settings record and the shard "
                        "extension, so every image made from the copy is the input's. The input may be any dump, "
                        "gzip or zstd streams included; --plain writes plain blocks (for readers that do not know "
                        "kind 3). Every command reads the copy (and gzip and zstd streams) directly.\n\n"
                        "Examples:\n  pbrtfilm compress data/example.bin -o example-z.bin\n"
                        "  pbrtfilm compress example-z.bin --plain -o example-plain.bin\n") +
            kExitCodes);
  s->add_option("input", a.o.input, "The dump (binary or JSON, gzip or zstd streams too; - reads stdin)")->required();
  s->add_option("-o,--output", a.o.output, "The compressed dump (binary)")->required();
  s->add_option("--level", a.o.level, "zstd level (1 .. 19; default 3, bench/COMPRESSION.md)")->check(CLI::Range(1, 19));
  s->add_flag("--plain", a.plain, "Write plain blocks instead (decompress a compressed dump)");
  s->add_flag("--fsync", a.o.fsync, "fsync the output and its folder before exiting 0");
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr (warnings are still printed)");
}

int RunCompress(const CompressArgs& a) {
  if (a.o.output == "-") throw UsageError("compress: -o - is not supported: give a file name");
  CheckOutputPaths({a.o.input}, {{"output", a.o.output}});
  CompressOptions o = a.o;
  if (a.plain) o.level = 0;
  const CompressResult r = CompressDump(o);
  for (auto& w : r.warnings) std::fprintf(stderr, "pbrtfilm: warning: %s\n", w.c_str());
  if (!a.quiet) {
    struct stat st {};
    const uint64_t out = ::stat(a.o.output.c_str(), &st) == 0 ? uint64_t(st.st_size) : 0;
    std::fprintf(stderr, "pbrtfilm: %llu camera samples, %llu splats in %llu blocks, %llu bytes -> %s, %llu bytes (%.2fx)\n",
                 (unsigned long long)r.samples, (unsigned long long)r.splats, (unsigned long long)r.blocks,
                 (unsigned long long)r.bytesIn, a.o.output.c_str(), (unsigned long long)out,
                 out ? double(r.bytesIn) / double(out) : 0.0);
  }
  return kExitOk;
}

struct SynthArgs {
  std::string scene, output, reference;
  std::vector<int> resolution = {128, 128};
  int spp = 16, order = 12, pad = 4;
  std::string sampling = "stratified", sampleOrder = "tile";
  uint32_t seed = 1;
  FilterArgs filter;
  bool checkQuadrature = false, quiet = false, fsync = false;
};

void AddSynth(CLI::App& app, SynthArgs& a) {
  CLI::App* s = app.add_subcommand("synth", "Write a dump of an analytic scene and/or its exactly filtered reference image");
  s->footer(kExitCodes);
  s->add_option("scene", a.scene, "constant | zoneplate | edge | hdrdisc")->required()
      ->check(CLI::IsMember({"constant", "zoneplate", "edge", "hdrdisc"}));
  s->add_option("-o,--output", a.output, "The sample dump to write (binary)");
  s->add_option("--reference", a.reference,
                "Also write the reference image for the --filter options (written, never compared: judge a "
                "reconstruction of the dump against it with reconstruct --reference and its thresholds)");
  s->add_option("--resolution", a.resolution, "W H (default 128 128)")->expected(2);
  s->add_option("--spp", a.spp, "Samples per pixel (default 16)")->check(CLI::Range(1, 1 << 20));
  s->add_option("--sampling", a.sampling, "stratified (jittered, default) or random")
      ->check(CLI::IsMember({"stratified", "random"}));
  s->add_option("--order", a.sampleOrder, "tile (default), scanline or random")
      ->check(CLI::IsMember({"tile", "scanline", "random"}));
  s->add_option("--seed", a.seed, "Random seed (default 1)");
  s->add_option("--pad", a.pad, "Sample pixels this far outside the image (default 4)")->check(CLI::Range(0, 64));
  s->add_option("--quadrature-order", a.order, "Gauss-Legendre points per smooth piece (default 12)")
      ->check(CLI::Range(2, 64));
  s->add_flag("--check-quadrature", a.checkQuadrature, "Print the reference's own error (vs twice the points)");
  s->add_flag("--fsync", a.fsync, "fsync the outputs and their folder before exiting 0");
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr");
  AddFilterOptions(s, a.filter);
}

int RunSynth(SynthArgs& a, CLI::App& sub) {
  if (a.output.empty() && a.reference.empty()) throw UsageError("synth: give -o DUMP and/or --reference IMAGE");
  SynthOptions o;
  o.scene.kind = ParseScene(a.scene);
  o.scene.resolution = {a.resolution[0], a.resolution[1]};
  o.spp = a.spp;
  o.stratified = a.sampling == "stratified";
  o.order = a.sampleOrder == "random" ? SampleOrder::Random : a.sampleOrder == "scanline" ? SampleOrder::Scanline : SampleOrder::Tile;
  o.seed = a.seed;
  o.pad = a.pad;
  const FilterParams f = FinishFilterArgs(a.filter, sub);
  ValidateFilterTable(f, 0);
  {  // the dump says what made it: the scene, its sampling and the film its reference is for
    SettingsValues v;
    v.renderer = "pbrtfilm synth";
    v.rendererVersion = PBRTFILM_VERSION;
    v.fullResolution = o.scene.resolution;
    v.cropWindow = std::array<float, 4>{0.f, 1.f, 0.f, 1.f};
    v.filterName = FilterName(f.kind);
    v.filterParameters = {{"xwidth", std::strtod(FloatText(f.radius.x).c_str(), nullptr)},
                          {"ywidth", std::strtod(FloatText(f.radius.y).c_str(), nullptr)}};
    for (const auto& [name, value] : FilterParamValues(f))
      v.filterParameters.push_back({name, std::strtod(FloatText(value).c_str(), nullptr)});
    v.splatScale = 1.f;
    v.splatScaleFrom = "synth writes no splats";
    v.scale = 1.f;
    v.maxSampleLuminance = std::numeric_limits<float>::infinity();
    v.samplesPerPixel = a.spp;
    v.sampler = a.sampling;
    v.integrator = "analytic " + a.scene;
    o.settings = std::make_shared<const RecordedSettings>(MakeSettings(v));
  }
  std::vector<NamedPath> outs;
  if (!a.output.empty()) outs.push_back({"dump", a.output});
  if (!a.reference.empty()) {
    ValidateWriteOptions(FormatFromPath(a.reference), {}, 0);
    outs.push_back({"--reference", a.reference});
  }
  CheckOutputPaths({}, outs);
  const OutputOptions oo{a.fsync};
  std::optional<OutputFile> ref;
  if (!a.reference.empty()) ref.emplace(a.reference, oo);  // opened before the (slow) work
  if (!a.output.empty()) {
    const uint64_t n = WriteSyntheticDump(a.output, o, oo);
    if (!a.quiet)
      std::fprintf(stderr, "pbrtfilm: %llu samples of %s -> %s\n", (unsigned long long)n, a.scene.c_str(), a.output.c_str());
  }
  if (ref) {
    Image img = ReferenceImage(o.scene, f, a.order, HardwareThreads());
    Metadata md;
    md.strings.push_back({"reference_scene", a.scene});
    md.strings.push_back({"filter", FilterName(f.kind)});
    md.floats.push_back({"filter_xradius", f.radius.x});
    md.floats.push_back({"filter_yradius", f.radius.y});
    md.strings.push_back({"quadrature", "piecewise Gauss-Legendre, " + std::to_string(a.order) + " points per smooth piece"});
    WriteImage(*ref, FormatFromPath(a.reference), img, {}, md);
    ref->Commit();
    if (a.checkQuadrature)
      std::printf("quadrature error (max |ref(%d) - ref(%d)|): %.3g\n", a.order, 2 * a.order,
                  ReferenceError(o.scene, f, a.order, HardwareThreads()));
  }
  return kExitOk;
}

std::vector<std::string> GivenSettingOptions(CLI::App& sub);

// The filter options checked before any input is read. Without --filter the
// dump's filter is the base (--alpha is fine if it is a gaussian): an error
// now only if no filter could take these options.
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

struct InfoArgs {
  std::vector<std::string> inputs;
  FilterArgs filter;
  bool json = false, allowTruncated = false, quiet = false, total = false;
};

void AddInfo(CLI::App& app, InfoArgs& a) {
  CLI::App* s = app.add_subcommand(
      "info", "Describe dumps (header, counts, ranges, invalid records, coverage) or images (statistics, as oiiotool --stats)");
  s->footer(kExitCodes);
  s->add_option("inputs", a.inputs,
                "Sample dumps (binary or JSON; - reads stdin) or images (EXR, PFM, PNG, TIFF, HDR...; told apart by "
                "their content): one report each")
      ->required();
  AddFilterOptions(s, a.filter);  // the filter whose sample bounds the coverage and out-of-reach counts use
  s->add_flag("--total", a.total, "One report for all inputs read as one stream (as reconstruct reads them; dumps only)");
  s->add_flag("--json", a.json,
              "Print JSON (schema pbrtfilm-info/1 for a dump, pbrtfilm-image-info/1 for an image; an array of them for "
              "several inputs) instead of text");
  s->add_flag("--allow-truncated", a.allowTruncated, "Accept a dump cut off inside a block");
  s->add_flag("-q,--quiet", a.quiet, "No report on stdout: only check the inputs (exit status); warnings still go to stderr");
}

// One report of info: a dump's (or several dumps' read as one) or an image's.
struct InfoReport {
  std::optional<DumpInfo> dump;
  nlohmann::json image;
  std::string Json() const { return dump ? InfoJson(*dump) : image.dump(2) + "\n"; }
  std::string Text() const { return dump ? InfoText(*dump) : ImageInfoText(image); }
};

// An input's report: an image when its content is not a dump's and
// OpenImageIO reads it; else the dump reader's (and its error).
InfoReport ReportOf(const std::vector<std::string>& inputs, const ReaderOptions& ro,
                    const std::function<InfoFilter(const Header&)>& filterFor) {
  InfoReport r;
  if (inputs.size() == 1 && !LooksLikeDump(inputs[0]))
    if (std::optional<nlohmann::json> img = ReadImageInfo(inputs[0])) {
      r.image = std::move(*img);
      return r;
    }
  r.dump = ComputeInfo(inputs, ro, filterFor);
  return r;
}

int RunInfo(InfoArgs& a, CLI::App& sub) {
  if (CheckFilterOptionsEarly(a.filter, sub).size() != 1)  // the options are checked before any input is read
    throw UsageError("info takes one filter and one radius (lists make several films on reconstruct)");
  // The filter of the dump's settings record unless an option gives one.
  auto filterFor = [&](const Header& h) {
    const FilterParams* base = h.settings && h.settings->filter ? &*h.settings->filter : nullptr;
    InfoFilter f{FinishFilterArgs(a.filter, sub, base), "built-in default"};
    const bool option = !GivenSettingOptions(sub).empty();
    if (base) f.source = std::string("dump") + (option ? " + options" : "");
    else if (option) f.source = "option";
    return f;
  };
  ReaderOptions ro;
  ro.allowTruncated = a.allowTruncated;
  if (a.total && a.inputs.size() > 1)
    for (const std::string& in : a.inputs)
      if (!LooksLikeDump(in)) throw UsageError("info --total reads dumps as one stream; " + in + " is not a dump");
  std::vector<InfoReport> reports;
  if (a.total || a.inputs.size() == 1)
    reports.push_back(ReportOf(a.inputs, ro, filterFor));
  else
    for (const std::string& in : a.inputs) reports.push_back(ReportOf({in}, ro, filterFor));
  if (a.json) {
    if (reports.size() == 1) {
      std::fputs(reports[0].Json().c_str(), stdout);
    } else {
      std::string all = "[\n";
      for (size_t i = 0; i < reports.size(); ++i) {
        std::string one = reports[i].Json();
        one.pop_back();  // the newline
        all += one + (i + 1 < reports.size() ? ",\n" : "\n");
      }
      std::fputs((all + "]\n").c_str(), stdout);
    }
  } else if (!a.quiet) {
    for (size_t i = 0; i < reports.size(); ++i) std::fputs(((i ? "\n" : "") + reports[i].Text()).c_str(), stdout);
  } else {
    for (const InfoReport& r : reports)
      if (r.dump) {
        for (auto& w : r.dump->warnings) std::fprintf(stderr, "pbrtfilm: warning: %s\n", w.c_str());
        for (auto& w : r.dump->findings) std::fprintf(stderr, "pbrtfilm: warning: %s\n", w.c_str());
      }
  }
  return kExitOk;
}

// compare's difference images, opened before the work.
struct DiffOutput {
  const char* option;
  std::string path;
  ImageFormat format;
  std::unique_ptr<OutputFile> file;
};

std::vector<DiffOutput> OpenDiffOutputs(const CompareArgs& c) {
  std::vector<DiffOutput> outs;
  std::vector<NamedPath> named;
  for (auto [opt, path] : {std::pair<const char*, std::string>{"--diff-image", c.diffImage},
                           {"--diff-signed", c.diffSigned}, {"--diff-heatmap", c.diffHeatmap}}) {
    if (path.empty()) continue;
    const ImageFormat f = FormatFromPath(path);
    if (std::string(opt) == "--diff-heatmap" && (f == ImageFormat::PFM || f == ImageFormat::HDR))
      throw UsageError(std::string("--diff-heatmap ") + path + ": " + SpecOf(f).label +
                       " cannot hold the map's scale; write EXR, PNG or TIFF");
    outs.push_back({opt, path, f, nullptr});
    named.push_back({opt, path});
  }
  CheckOutputPaths({c.a, c.b}, named);
  for (DiffOutput& o : outs) o.file = std::make_unique<OutputFile>(o.path, OutputOptions{c.fsync});
  return outs;
}

void WriteDiffOutputs(const CompareArgs& c, const CompareResult& r, std::vector<DiffOutput>& outs) {
  for (DiffOutput& o : outs) {
    Metadata md;
    md.strings.push_back({"diff_of", InputName(c.a) + " - " + InputName(c.b)});
    Image img;
    if (o.path == c.diffHeatmap) {
      Heatmap h = HeatmapImage(r, c.heatmapMax, c.heatmapLog);
      md.strings.push_back({"heatmap_colormap", "viridis"});
      md.strings.push_back({"heatmap_of", "max over R, G, B of |A - B|; magenta: NaN/Inf in A that B lacks"});
      md.strings.push_back({"heatmap_scale", h.log ? "log10" : "linear"});
      if (o.format == ImageFormat::PNG) {  // PNG keeps text only
        char top[32], bottom[32];
        std::snprintf(top, sizeof top, "%.9g", h.top);
        std::snprintf(bottom, sizeof bottom, "%.9g", h.bottom);
        md.strings.push_back({"heatmap_max", top});
        md.strings.push_back({"heatmap_min", bottom});
      } else {
        md.floats.push_back({"heatmap_max", float(h.top)});
        md.floats.push_back({"heatmap_min", float(h.bottom)});
      }
      img = std::move(h.image);
    } else {
      const bool signedDiff = o.path == c.diffSigned;
      md.strings.push_back({"diff_kind", signedDiff ? "A - B" : "|A - B|"});
      md.floats.push_back({"diff_scale", float(c.diffScale)});
      img = signedDiff ? SignedDiffImage(r, c.diffScale) : AbsDiffImage(r, c.diffScale);
    }
    WriteImage(*o.file, o.format, img, {}, md);
    o.file->Commit();
  }
}

nlohmann::json RuleJson(const PixelRule& r) {
  if (!r.on && !std::isfinite(r.hard)) return nullptr;
  return {{"threshold", r.on ? nlohmann::json(r.threshold) : nlohmann::json(nullptr)},
          {"relative", r.relative},
          {"allow_count", r.allowCount},
          {"allow_share", r.allowShare},
          {"hard", std::isfinite(r.hard) ? nlohmann::json(r.hard) : nlohmann::json(nullptr)}};
}

// schema pbrtfilm-compare/2 (docs/STATS.md); `read`: the images were read.
nlohmann::json CompareJson(const CompareArgs& c, const VerdictOptions& vo, const CompareResult& r, bool read,
                           const Verdict& v) {
  using json = nlohmann::json;
  const DiffStats& d = r.stats;
  const bool ok = read && d.Comparable();
  const auto fig = [&](double x) { return ok && std::isfinite(x) ? json(x) : json(nullptr); };
  const auto count = [&](bool on, uint64_t n) { return read && on ? json(n) : json(nullptr); };
  json j = {{"schema", "pbrtfilm-compare/2"}, {"a", InputName(c.a)}, {"b", InputName(c.b)},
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
  return j;
}

void PrintCompareLine(const VerdictOptions& vo, const CompareResult& r, const Verdict& v) {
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
  if (d.Comparable())
    std::printf("RMSE %.6g  relMSE %.6g  max abs %.6g at (%d, %d) channel %d  mean abs %.6g  PSNR %.4g dB  "
                "(%llu values%s)%s  %s\n",
                d.rmse, d.relMse, d.maxAbs, d.maxX, d.maxY, d.maxC, d.meanAbs, d.Psnr(vo.psnrPeak),
                (unsigned long long)d.values, notes.c_str(), extra.c_str(), verdict.c_str());
  else
    std::printf("no figures: nothing comparable (0 values of %llu pixels%s)%s  %s\n", (unsigned long long)d.pixels,
                notes.c_str(), extra.c_str(), verdict.c_str());
}

// reconstruct --reference's thresholds: compare's options, none by default.
VerdictOptions ReconstructVerdict(const VerdictArgs& v, const CLI::App& sub, const std::string& reference) {
  const VerdictOptions vo = VerdictFromArgs(v, sub, false);
  if (reference.empty())
    for (const auto& kv : v.numbers)
      if (sub.count(kv.first)) throw UsageError(kv.first + " judges the image against --reference, which is not given");
  if (reference.empty() && (sub.count("--allow-failures") || sub.count("--allow-warnings")))
    throw UsageError("--allow-failures and --allow-warnings judge the image against --reference, which is not given");
  return vo;
}

// Each film judged against --reference (after its image was written); the
// worst verdict is the exit status, each film that fails or cannot be judged named.
int JudgeFilms(const std::vector<ReconstructResult>& rs, const std::vector<ReconstructOptions>& films) {
  Verdict worst;
  for (size_t k = 0; k < rs.size(); ++k) {
    const Verdict v = FilmVerdict(rs[k], films[k]);
    PrintVerdict(v, "reconstruct: " + films[k].write.output + " against " + films[k].report.reference);
    worst = Worse(worst, v);
  }
  return worst.ExitCode();
}

int RunCompare(const CompareArgs& c, CLI::App& sub) {
  const VerdictOptions vo = VerdictFromArgs(c.verdict, sub, true);
  if (sub.count("--rel-eps") && !(c.eps > 0 && std::isfinite(c.eps))) throw UsageError("--rel-eps must be a finite number > 0");
  if (sub.count("--diff-scale") && !std::isfinite(c.diffScale)) throw UsageError("--diff-scale must be finite");
  if (sub.count("--heatmap-max") && !(c.heatmapMax > 0 && std::isfinite(c.heatmapMax)))
    throw UsageError("--heatmap-max must be a finite number > 0");
  if ((sub.count("--heatmap-max") || c.heatmapLog) && c.diffHeatmap.empty())
    throw UsageError("--heatmap-max and --heatmap-log need --diff-heatmap");
  if (c.a == "-" && c.b == "-") throw UsageError("compare: A and B cannot both be stdin (-)");
  std::vector<DiffOutput> outs = OpenDiffOutputs(c);
  CompareResult r;
  Verdict v;
  bool read = true;
  try {
    r = CompareImages(c.a, c.b, CompareOptions{c.eps, vo.rules, !outs.empty()});
    v = Judge(r.stats, vo);
  } catch (const CannotJudgeError& e) {
    v = CannotJudge(e.what());
    read = false;
  }
  if (read) WriteDiffOutputs(c, r, outs);  // the difference is true whatever the verdict
  PrintVerdict(v, "compare");
  if (c.json)
    std::fputs((CompareJson(c, vo, r, read, v).dump(2) + "\n").c_str(), stdout);
  else if (!c.quiet && read)
    PrintCompareLine(vo, r, v);
  return v.ExitCode();
}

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

// The film and filter options, shared by reconstruct and explain.
void AddFilmOptions(CLI::App* r, ReconstructArgs& a) {
  AddFilterOptions(r, a.filter);
  r->add_option("--pbrt-scene", a.scene,
                "Take the film, filter and splat-scale settings from the pbrt scene the dump was rendered from "
                "(pbrt-v3 or pbrt-v4 syntax); options given here override it");
  r->add_option("--prefer-settings", a.prefer,
                "When the --pbrt-scene file and the dump's settings record disagree (an error by default): which "
                "one wins, scene or dump")
      ->check(CLI::IsMember({"scene", "dump"}));
  r->add_option("--filter-table", a.table, "Table bins per axis (default 16, pbrt-v3's) or 'exact'");
  r->add_option("--crop", a.crop, "Crop window x0 x1 y0 y1 in [0,1], overrides the dump's")->expected(4);
  r->add_option("--max-sample-luminance", a.o.film.maxSampleLuminance, "Clamp each sample's luminance (default inf)");
  r->add_option("--splat-scale", a.o.develop.splatScale, "Scale applied to splats (default 1)");
  r->add_option("--scale", a.o.develop.scale, "Scale applied to the whole image (default 1)");
  r->add_option("--invalid", a.invalid,
                "NaN/Inf samples: drop (default), zero (pbrt-v3's integrator: L = 0, weight kept) or error (records out "
                "of reach of the filter and crop are not invalid: counted, never an error)")
      ->check(CLI::IsMember({"drop", "zero", "error"}));
  r->add_option("--negative", a.negative,
                "Samples with a negative L channel or weight: keep (default, as pbrt-v3's film), drop, zero or error")
      ->check(CLI::IsMember({"keep", "drop", "zero", "error"}));
  r->add_flag("--allow-truncated", a.o.read.allowTruncated, "Accept a dump cut off inside a block, keep its complete records");
}

void AddReconstruct(CLI::App& app, ReconstructArgs& a) {
  CLI::App* r = app.add_subcommand("reconstruct", "Reconstruct an image from one or more sample dumps");
  r->footer(kExitCodes);
  r->add_option("inputs", a.o.read.inputs, "Sample dumps (binary or JSON; - reads stdin); several are one stream")
      ->required();
  r->add_option("-o,--output", a.o.write.output,
                "Output image: " + FormatExtensions() + "; - is stdout (with --format); a FIFO or device is "
                "written to")
      ->required();
  r->add_option("--format", a.o.write.format, FormatNames() + ": overrides the extension (needed for -o -)");
  AddFilmOptions(r, a);
  r->add_option("--threads", a.o.read.threads, "Worker threads (default: all cores); the pixels are identical for any N")
      ->check(CLI::Range(1, 4096));
  r->add_option("--memory", a.memoryMiB, "MiB for sample chunks in flight (default 64); the film comes on top")
      ->check(CLI::Range(1.0, 1048576.0));
  r->add_option("--chunk-records", a.o.read.chunkRecords, "Records per chunk (overrides --memory; for testing)")
      ->check(CLI::Range(1, 1 << 30));
  r->add_option("--negative-lobes", a.lobes,
                "Pixels whose weight sum is near zero or negative (Mitchell, sinc): pbrt (default, keep pbrt-v3's "
                "result) or positive (develop them from the positive part of the filter)")
      ->check(CLI::IsMember({"pbrt", "positive"}));
  r->add_option("--lobe-threshold", a.o.film.lobeThreshold,
                "A pixel is fragile if sum w <= 0 or |sum w| < T * sum |w| (default 0.01)");
  r->add_option("--aov", a.aovs,
                "Extra EXR/TIFF channels, comma-separated: weight (filter weight sum), count (samples whose "
                "footprint reached the pixel), variance (of the pixel's luminance estimate, and per channel "
                "variance.R/G/B from the half buffers), half (half0.R ... half1.B: the means of the even and the "
                "odd samples of each pixel)")
      ->delimiter(',')
      ->check(CLI::IsMember({"weight", "count", "variance", "half"}));
  r->add_option("--spp", a.o.film.sppLimit,
                "Keep the first K camera samples of each pixel, in dump order, and a K/N share of the splats: the "
                "K-spp image (docs/ERROR_ESTIMATE.md)")
      ->check(CLI::Range(1u, 1u << 30));
  r->add_flag("--estimate-error", a.o.film.halfBuffers,
              "Estimate the image's error from its half buffers, without a reference (summary, --stats-json "
              "error_estimate; docs/ERROR_ESTIMATE.md)");
  r->add_option("--precision", a.precision,
                "double (default: exact, double sums, no colour round trip), float (per-pixel float sums, to measure "
                "what they cost) or pbrt-v3 (pbrt-v3's own float film replayed: its 16x16 FilmTiles, merge order, "
                "colour round trip; the image a pbrt-v3 render wrote, bit for bit)")
      ->check(CLI::IsMember({"double", "float", "pbrt-v3"}));
  r->add_flag("--partial", a.o.write.partial,
              "Write the raw accumulators (a partial film, EXR) for pbrtfilm merge instead of the image");
  r->add_flag("--half", a.o.write.half, "Write EXR as half float (overflow clamped to 65504 and counted)");
  r->add_option("--exr-compression", a.o.write.exrCompression, "EXR compression: none (default), zip, rle, zips, piz, pxr24, b44, b44a, dwaa, dwab");
  AddNonfiniteOption(r, a.nonfinite);
  AddDisplayOptions(r, a.display);
  r->add_flag("--fsync", a.o.write.fsync, "fsync the outputs and their folder before exiting 0 (durable across a power loss)");
  r->add_flag("--dry-run", a.o.report.dryRun,
              "Validate everything and read only the headers; print the resolved settings and the memory the run "
              "will need (--stats-json: estimated_peak_bytes); write no image");
  r->add_flag("-q,--quiet", a.o.report.quiet,
              "No summary and no progress bar on stderr (the bar shows only on a terminal); warnings are still printed");
  r->add_option("--stats-json", a.o.report.statsJson,
                "Write counts, timings per phase, throughput, memory and settings as JSON (- = stdout)");
  r->add_option("--reference", a.o.report.reference,
                "A reference image (EXR or PFM, e.g. a high-spp render of the scene): each film's RMSE, relMSE and "
                "max error against it in the summary and --stats-json (error). Rendering is the main job: without "
                "a threshold option the run exits 0 with the figures, unless nothing was comparable (exit 4); with "
                "one (compare's, below) each film is judged after its image is written (exit 3 on a failure)");
  r->add_option("--kernel", a.kernel, "Accumulate kernel: auto (default), portable or avx2")
      ->check(CLI::IsMember({"auto", "portable", "avx2"}));
}

// The options given on the command line that state a film setting.
std::vector<std::string> GivenSettingOptions(CLI::App& sub) {
  std::vector<std::string> given;
  for (const std::string& opt : SettingOptions())
    if (const CLI::Option* o = sub.get_option_no_throw(opt); o && o->count()) given.push_back(opt);
  return given;
}

// The film settings: options, then the --pbrt-scene file and the dump's
// settings record (read here, before the run), then the built-in defaults.
void ResolveFilmSettings(ReconstructArgs& a, CLI::App& sub) {
  std::optional<PbrtScene> sc;
  SettingsInputs in;
  if (!a.scene.empty()) {
    sc = ReadPbrtScene(a.scene);
    if (!a.o.report.quiet)
      for (const std::string& n : sc->notes) std::fprintf(stderr, "pbrtfilm: note: %s\n", n.c_str());
    in.scene = &*sc;
    in.sceneFile = a.scene;
  }
  if (!a.prefer.empty() && a.scene.empty()) throw UsageError("--prefer-settings needs --pbrt-scene");
  const Header h = ProbeInputs(a.o.read);
  in.dump = h.settings;
  in.dumpName = a.o.read.inputs.empty() ? std::string("the records") : a.o.read.inputs[0];
  in.given = GivenSettingOptions(sub);
  in.prefer = a.prefer;
  const std::optional<FilterParams> base = ResolveSettings(in, a.o);
  // the render's own filter, whatever the options say (the scene's when both
  // are given and --prefer-settings does not say dump: they agree otherwise)
  if (sc && a.prefer != "dump")
    a.recorded = sc->filter;
  else if (h.settings && h.settings->filter)
    a.recorded = *h.settings->filter;
  else if (sc)
    a.recorded = sc->filter;
  if (h.settings && h.settings->samplesPerPixel)
    a.renderSpp = *h.settings->samplesPerPixel;
  else if (sc)
    a.renderSpp = sc->samplesPerPixel;
  a.filters = FinishFilterList(a.filter, sub, base ? &*base : nullptr);
  a.o.film.filter = a.filters[0];
  SetFilterOrigin(a.o, in.given);
}

void FinishOtherArgs(ReconstructArgs& a, CLI::App& sub);

// Everything that can be checked without the dump, before any input is
// opened (a FIFO may never be written): the filter options are checked
// again on top of the dump's filter once its record is read.
void CheckArgsBeforeInputs(ReconstructArgs a, CLI::App& sub) {
  a.filters = CheckFilterOptionsEarly(a.filter, sub);
  a.o.film.filter = a.filters[0];
  FinishOtherArgs(a, sub);
  // as RunReconstructFilms checks them: the paths first, then the options
  std::vector<std::string> inputs = a.o.read.inputs;
  if (!a.o.report.reference.empty()) inputs.push_back(a.o.report.reference);
  if (!a.scene.empty()) inputs.push_back(a.scene);  // --stats-json onto the scene file is refused too
  std::vector<NamedPath> outputs;
  if (!a.o.write.output.empty() && !a.o.report.dryRun) outputs.push_back({"output", a.o.write.output});
  if (!a.o.report.statsJson.empty()) outputs.push_back({"--stats-json", a.o.report.statsJson});
  CheckOutputPaths(inputs, outputs);
  a.o.Validate();
}

void FinishReconstructArgs(ReconstructArgs& a, CLI::App& sub) {
  CheckArgsBeforeInputs(a, sub);
  ResolveFilmSettings(a, sub);
  FinishOtherArgs(a, sub);
}

// The options that do not depend on the dump's settings.
void FinishOtherArgs(ReconstructArgs& a, CLI::App& sub) {
  a.tables.clear();
  for (const std::string& t : SplitList(a.table)) {
    if (t == "exact") {
      a.tables.push_back(0);
      continue;
    }
    char* end = nullptr;
    long n = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || *end || n < 1 || n > 65536)
      throw UsageError("--filter-table: expected 1..65536 or 'exact' (or a comma list of them), found \"" + a.table + "\"");
    a.tables.push_back(int(n));
  }
  a.o.film.tableSize = a.tables[0];
  if (!a.crop.empty()) a.o.film.crop = std::array<float, 4>{a.crop[0], a.crop[1], a.crop[2], a.crop[3]};
  auto policy = [](const std::string& p) {
    return p == "zero" ? InvalidPolicy::Zero : p == "error" ? InvalidPolicy::Error : p == "keep" ? InvalidPolicy::Keep : InvalidPolicy::Drop;
  };
  a.o.film.invalid = policy(a.invalid);
  a.o.film.negative = policy(a.negative);
  a.o.film.lobes = a.lobes == "positive" ? LobePolicy::Positive : LobePolicy::Pbrt;
  a.o.develop.aovs = a.aovs;
  a.o.film.floatAccumulation = a.precision == "float";
  a.o.film.pbrtReplay = a.precision == "pbrt-v3";
  if (!(a.memoryMiB >= 1 && a.memoryMiB <= 1048576)) throw UsageError("--memory must be in [1, 1048576] MiB");
  a.o.read.memoryBytes = uint64_t(a.memoryMiB * 1048576.0);
  a.o.develop.nonfinite = ParseNonfinite(a.nonfinite);
  if (a.o.read.chunkRecords && sub.count("--memory")) throw UsageError("--chunk-records and --memory contradict each other");
  a.o.engine = EngineOptions::FromEnvironment();  // PBRTFILM_KERNEL, _LISTING, _FAST_PATHS; --kernel overrides
  if (a.kernel != "auto") a.o.engine.kernel = RequireKernelIsa(a.kernel == "avx2" ? KernelIsa::AVX2 : KernelIsa::Portable);
}

// The nearest of `names` to `w`: one it starts, else the smallest edit
// distance (at most half the word); empty when none is that near.
std::string NearestWord(const std::string& w, const std::vector<std::string>& names) {
  std::string best;
  size_t bestD = std::string::npos;
  for (const std::string& n : names) {
    if (!w.empty() && n.compare(0, w.size(), w) == 0) return n;
    std::vector<size_t> d(n.size() + 1);
    for (size_t j = 0; j <= n.size(); ++j) d[j] = j;
    for (size_t i = 1; i <= w.size(); ++i) {
      size_t prev = d[0];
      d[0] = i;
      for (size_t j = 1; j <= n.size(); ++j) {
        const size_t cur = d[j];
        d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (w[i - 1] == n[j - 1] ? 0 : 1)});
        prev = cur;
      }
    }
    if (d[n.size()] < bestD) {
      bestD = d[n.size()];
      best = n;
    }
  }
  return bestD <= std::max<size_t>(1, w.size() / 2) ? best : std::string();
}

// "; did you mean \"reconstruct\"?" for the nearest name (NearestWord), or "".
std::string NearestName(const std::string& w, const std::vector<std::string>& names) {
  const std::string n = NearestWord(w, names);
  return n.empty() ? n : "; did you mean \"" + n + "\"?";
}

// "; did you mean \"--threads\"?" for the unknown options CLI11 left over
// (its ExtrasError), the nearest among the subcommand's own option names.
std::string UnknownOptionHint(const CLI::App& app, const CLI::App& sub) {
  std::vector<std::string> names;  // without their dashes: "--frobnicate" is not near "--format"
  for (const CLI::Option* o : sub.get_options())
    for (const std::string& l : o->get_lnames()) names.push_back(l);
  std::vector<std::string> left = sub.remaining();
  for (const std::string& r : app.remaining()) left.push_back(r);
  for (const std::string& w : left) {
    const size_t b = w.find_first_not_of('-');
    if (w.empty() || w[0] != '-' || b == std::string::npos) continue;
    const std::string word = w.substr(b);
    const std::string n = NearestWord(word.substr(0, word.find('=')), names);  // --optoin=VALUE
    if (!n.empty()) return "; did you mean \"--" + n + "\"?";
  }
  return "";
}

// Each subcommand's --help ends with its examples (cli_extras.cpp), before the exit codes.
void AddExampleFooters(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    std::string f = sub->get_footer();
    const size_t at = f.rfind(kExitCodes);
    f.insert(at == std::string::npos ? f.size() : at, ExamplesFooter(sub->get_name()));
    sub->footer(f);
  }
}

const char* kHelpUsage =
    "Usage: pbrtfilm help [SUBCOMMAND | --man | --bash-completion]\n\n"
    "Prints the subcommands (no argument), a subcommand's options and examples (as pbrtfilm SUBCOMMAND --help),\n"
    "the man page (--man, roff) or the bash completion script (--bash-completion), both generated from the\n"
    "options' own definitions.\n";

// The films of a reconstruct run: every --filter / radius combination times
// every --filter-table entry, each with its output name from the -o template
// ({filter}, {radius}, {xradius}, {yradius}, {table}).
std::vector<ReconstructOptions> ExpandFilms(const ReconstructArgs& a) {
  std::vector<ReconstructOptions> films;
  for (const FilterParams& f : a.filters)
    for (int table : a.tables) {
      ReconstructOptions o = a.o;
      o.film.filter = f;
      o.film.tableSize = table;
      const std::string rx = FloatText(f.radius.x), ry = FloatText(f.radius.y);
      const std::map<std::string, std::string> subst = {{"{filter}", FilterName(f.kind)},
                                                        {"{radius}", rx == ry ? rx : rx + "x" + ry},
                                                        {"{xradius}", rx},
                                                        {"{yradius}", ry},
                                                        {"{table}", table ? std::to_string(table) : "exact"}};
      std::string out;
      for (size_t i = 0; i < o.write.output.size();) {
        bool done = false;
        for (const auto& kv : subst)
          if (o.write.output.compare(i, kv.first.size(), kv.first) == 0) {
            out += kv.second;
            i += kv.first.size();
            done = true;
            break;
          }
        if (!done) out += o.write.output[i++];
      }
      o.write.output = out;
      for (std::string& line : o.report.sceneSettings)
        if (line.rfind("filter ", 0) == 0 && a.filters.size() > 1) line = "filter " + DescribeFilter(f);
      films.push_back(o);
    }
  if (films.size() > 1) {
    std::map<std::string, size_t> seen;
    for (size_t k = 0; k < films.size(); ++k) {
      auto [it, fresh] = seen.insert({films[k].write.output, k});
      if (!fresh)
        throw UsageError(std::to_string(films.size()) + " films, but -o \"" + a.o.write.output + "\" gives two of them the name \"" +
                         films[k].write.output + "\": put {filter}, {radius}, {xradius}, {yradius} or {table} in it");
    }
  }
  return films;
}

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

int main(int argc, char** argv) {
  GuardStandardDescriptors();
  InstallSignalCleanup();
  CLI::App app{"pbrtfilm " PBRTFILM_VERSION ": reconstructs images from renderer sample dumps, exactly as pbrt-v3's film",
               "pbrtfilm"};
  app.footer(kExitCodes);
  app.set_version_flag("--version", std::string("pbrtfilm ") + PBRTFILM_VERSION);
  app.require_subcommand(1);
  ReconstructArgs rec;
  AddReconstruct(app, rec);
  VerdictArgs recVerdict;
  AddVerdictOptions(app.get_subcommand("reconstruct"), recVerdict);
  CompareArgs cmp;
  AddCompare(app, cmp);
  InfoArgs info;
  AddInfo(app, info);
  MergeArgs merge;
  AddMerge(app, merge);
  SplitArgs split;
  AddSplit(app, split);
  SynthArgs synth;
  AddSynth(app, synth);
  ExplainArgs explain;
  AddExplain(app, explain);
  AnnotateArgs annotate;
  AddAnnotate(app, annotate);
  CompressArgs compress;
  AddCompress(app, compress);
  BenchArgs bench;
  AddBench(app, bench);
  MergeArgs develop;
  AddDevelop(app, develop);
  AddExampleFooters(app);
  // Every error starts with "pbrtfilm: error:", CLI11's parse errors too.
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    std::string m = std::string("pbrtfilm: error: ") + e.what() + "\n";
    const CLI::App* sub = nullptr;  // the subcommand being parsed, if any
    if (a)
      for (const CLI::App* c : a->get_subcommands([](const CLI::App*) { return true; }))
        if (c->parsed()) sub = c;
    if (sub) m.insert(m.size() - 1, UnknownOptionHint(*a, *sub));
    m += sub ? "Run 'pbrtfilm help " + sub->get_name() + "' for its options.\n"
             : std::string("Run 'pbrtfilm help' for the subcommands.\n");
    return m;
  });
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
  // pbrtfilm help [SUBCOMMAND]; --version anywhere, also after a subcommand
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--version") {
      std::printf("pbrtfilm %s\n", PBRTFILM_VERSION);
      return kExitOk;
    }
  if (argc >= 2 && std::string(argv[1]) == "help") {
    // Generated documentation (the build installs both): the same text as --help.
    if (argc == 3 && std::string(argv[2]) == "--man") {
      std::fputs(ManPage(app, kExitCodes).c_str(), stdout);
      FinishStdout();
      return kExitOk;
    }
    if (argc == 3 && std::string(argv[2]) == "--bash-completion") {
      std::fputs(BashCompletion(app).c_str(), stdout);
      FinishStdout();
      return kExitOk;
    }
    if (argc == 2) {
      std::fputs(app.help().c_str(), stdout);
      return kExitOk;
    }
    if (argc == 3 && (std::string(argv[2]) == "--help" || std::string(argv[2]) == "-h")) {
      std::fputs(kHelpUsage, stdout);
      return kExitOk;
    }
    for (const std::string& n : names)
      if (n == argv[2]) {
        std::fputs(app.get_subcommand(n)->help().c_str(), stdout);
        return kExitOk;
      }
    std::fprintf(stderr, "pbrtfilm: error: help: unknown subcommand \"%s\"%s\n", argv[2],
                 NearestName(argv[2], names).c_str());
    return kExitUsage;
  }
  if (argc >= 2 && argv[1][0] != '-' && std::find(names.begin(), names.end(), argv[1]) == names.end()) {
    std::fprintf(stderr, "pbrtfilm: error: unknown subcommand \"%s\"%s\nRun 'pbrtfilm help' for the subcommands.\n",
                 argv[1], NearestName(argv[1], names).c_str());
    return kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  try {
    int rc = kExitOk;
    if (auto* sub = app.get_subcommand("reconstruct"); sub->parsed()) {
      rec.o.report.verdict = ReconstructVerdict(recVerdict, *sub, rec.o.report.reference);
      FinishReconstructArgs(rec, *sub);
      rec.o.write.display = FinishDisplayOptions(rec.display, *sub);
      rec.o.report.progress = !rec.o.report.quiet && isatty(2);
      const std::vector<ReconstructOptions> films = ExpandFilms(rec);
      std::vector<ReconstructResult> rs = RunReconstructFilms(films);
      for (size_t k = 1; k < rs.size(); ++k) rs[k].read.warnings.clear();  // the input's warnings once
      // -q drops the summary, never a warning
      for (size_t k = 0; k < rs.size(); ++k)
        for (auto& line : ReportLines(rs[k], films[k]))
          if (!rec.o.report.quiet || line.rfind("warning: ", 0) == 0) std::fprintf(stderr, "pbrtfilm: %s\n", line.c_str());
      rc = JudgeFilms(rs, films);
    }
    if (auto* sub = app.get_subcommand("compare"); sub->parsed()) rc = RunCompare(cmp, *sub);
    if (auto* sub = app.get_subcommand("info"); sub->parsed()) rc = RunInfo(info, *sub);
    if (auto* sub = app.get_subcommand("merge"); sub->parsed()) rc = RunMerge(merge, *sub, false);
    if (auto* sub = app.get_subcommand("develop"); sub->parsed()) rc = RunMerge(develop, *sub, true);
    if (app.get_subcommand("split")->parsed()) rc = RunSplit(split);
    if (auto* sub = app.get_subcommand("synth"); sub->parsed()) rc = RunSynth(synth, *sub);
    if (auto* sub = app.get_subcommand("explain"); sub->parsed()) rc = RunExplain(explain, *sub);
    if (app.get_subcommand("annotate")->parsed()) rc = RunAnnotate(annotate);
    if (app.get_subcommand("compress")->parsed()) rc = RunCompress(compress);
    if (auto* sub = app.get_subcommand("bench"); sub->parsed()) rc = RunBenchCommand(bench, *sub);
    FinishStdout();  // standard output is a file too: exit 0 only if it was written
    return rc;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pbrtfilm: error: %s\n", e.what());
    return kExitUsage;
  } catch (const CannotJudgeError& e) {
    std::fprintf(stderr, "pbrtfilm: cannot judge: %s\n", e.what());
    return kExitCannotJudge;
  } catch (const InputError& e) {
    std::fprintf(stderr, "pbrtfilm: error: %s\n", e.what());
    return kExitInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "pbrtfilm: error: out of memory (the memory check let through a run it could not hold; "
                         "a crop or shards need less)\n");
    return kExitInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pbrtfilm: error: %s\n", e.what());
    return kExitInput;
  }
}
