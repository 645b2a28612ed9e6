#include "tools/bench.h"
#include "base/clock.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <thread>

#include "base/errors.h"
#include "base/output_file.h"
#include "pipeline/report.h"
#include "pipeline/settings_resolve.h"

extern char** environ;

namespace pbrtfilm {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Num(double v, const char* fmt = "%.4g") {
  if (!std::isfinite(v)) return v > 0 ? "inf" : "-";
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

std::string RadiusText(const FilterParams& f) {
  const std::string x = FloatText(f.radius.x), y = FloatText(f.radius.y);
  return x == y ? x : x + "x" + y;
}

std::string TableText(int t) { return t ? std::to_string(t) : "exact"; }

// "mitchell B=0.2 C=0.4": the name, and the parameters the filter has.
std::string FilterText(const FilterParams& f) {
  std::string t = FilterName(f.kind);
  for (const auto& [name, v] : FilterParamValues(f)) t += " " + name + "=" + Num(v, "%.3g");
  return t;
}

// One filter configuration (the rows of one curve): everything but spp and threads.
std::string SeriesKey(const BenchConfig& c) {
  return DescribeFilter(c.filter) + " | table " + TableText(c.table) + " | " + c.precision;
}

std::string SeriesLabel(const BenchConfig& c) {
  return FilterText(c.filter) + " r" + RadiusText(c.filter) + " t" + TableText(c.table) + " " +
         c.precision;
}

bool SameFilm(const BenchConfig& a, const BenchConfig& b) {
  return SeriesKey(a) == SeriesKey(b) && a.spp == b.spp;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

ReconstructOptions FilmOptionsFor(const BenchOptions& o, const BenchConfig& c) {
  ReconstructOptions r = o.base;
  r.film.filter = c.filter;
  r.film.tableSize = c.table;
  r.film.floatAccumulation = c.precision == "float";
  r.film.pbrtReplay = c.precision == "pbrt-v3";
  r.film.sppLimit = c.spp;
  if (o.renderSpp && !r.film.dumpSpp) r.film.dumpSpp = *o.renderSpp;  // the splats' share
  r.film.halfBuffers = false;  // the timed runs are the plain film's
  r.read.threads = c.threads;
  r.report.quiet = true;
  r.report.progress = false;
  r.report.statsJson.clear();
  r.report.reference.clear();
  r.report.dryRun = false;
  r.write.output.clear();
  return r;
}

// "[=====     ] 3/12 gaussian r2 t16 double, 4 spp, 2 threads" on stderr.
void DrawProgress(bool on, size_t done, size_t total, const std::string& what) {
  if (!on) return;
  const int w = 20, filled = total ? int(w * done / total) : w;
  std::fprintf(stderr, "\r\033[Kpbrtfilm bench: [%s%s] %zu/%zu %s", std::string(size_t(filled), '=').c_str(),
               std::string(size_t(w - filled), ' ').c_str(), done, total, what.c_str());
  if (done == total) std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
}

std::string SppText(const BenchConfig& c, const std::optional<uint32_t>& renderSpp) {
  if (c.spp) return std::to_string(c.spp);
  return renderSpp ? std::to_string(*renderSpp) + " (all)" : "all";
}

}  // namespace

double BenchRow::Error() const {
  if (error.Comparable()) return error.rmse;
  return rmseEstimate ? *rmseEstimate : kNaN;
}

void BenchOptions::Validate() const {
  if (filters.empty()) throw UsageError("bench: no filter to measure (--filter)");
  if (tables.empty() || precisions.empty() || spps.empty()) throw UsageError("bench: an empty list");
  if (repeat < 1 || repeat > 1000) throw UsageError("--repeat must be in [1, 1000]");
  for (const std::string& p : precisions)
    if (p != "double" && p != "float" && p != "pbrt-v3")
      throw UsageError("--precision: \"" + p + "\" is not double, float or pbrt-v3");
  for (int t : threads)
    if (t < 1 || t > 4096) throw UsageError("--threads: " + std::to_string(t) + " is not in [1, 4096]");
  if (base.write.partial) throw UsageError("bench measures images: --partial does not apply");
  if (!reference.empty()) CheckReferenceName(reference);
}

namespace {

// The cross product, in the order the options list it, with the render's own
// configuration; the combinations that cannot be made are left out and said.
std::vector<BenchConfig> Configurations(const BenchOptions& o, const std::vector<int>& threadList,
                                        std::optional<BenchConfig>& render, std::vector<std::string>& skipped) {
  std::vector<BenchConfig> configs;
  for (const FilterParams& f : o.filters)
    for (int t : o.tables)
      for (const std::string& p : o.precisions)
        for (uint32_t k : o.spps)
          for (int th : threadList) configs.push_back(BenchConfig{f, t, p, k, th});
  // The render's own configuration is always a row: its filter, pbrt-v3's
  // table, every sample, and pbrt-v3's own film where --precision lists it.
  if (o.recorded) {
    const bool v3 = std::find(o.precisions.begin(), o.precisions.end(), "pbrt-v3") != o.precisions.end();
    render = BenchConfig{*o.recorded, 16, v3 ? "pbrt-v3" : o.precisions[0], 0, threadList[0]};
    if (std::none_of(configs.begin(), configs.end(), [&](const BenchConfig& c) { return SameFilm(c, *render); }))
      configs.push_back(*render);
  }
  // (pbrt-v3's replay with another table, for instance)
  std::vector<BenchConfig> valid;
  for (const BenchConfig& c : configs) try {
      FilmOptionsFor(o, c).Validate();
      valid.push_back(c);
    } catch (const UsageError& e) {
      const std::string line = SeriesLabel(c) + ": " + e.what();
      if (std::find(skipped.begin(), skipped.end(), line) == skipped.end()) skipped.push_back(line);
    }
  // (the render's own row alone is not what was asked for)
  if (std::none_of(valid.begin(), valid.end(), [&](const BenchConfig& c) { return !render || !SameFilm(c, *render) ||
                                                                                   c.precision != render->precision; }) &&
      !skipped.empty())
    throw UsageError("bench: none of the configurations asked for can be made (" + skipped[0] + ")");
  return valid;
}

// Each configuration's full image first: without a reference, it is the
// reference of that configuration's rows with fewer samples.
std::vector<BenchConfig> FullImagesFirst(const std::vector<BenchConfig>& configs) {
  std::vector<std::string> order;
  for (const BenchConfig& c : configs)
    if (std::find(order.begin(), order.end(), SeriesKey(c)) == order.end()) order.push_back(SeriesKey(c));
  std::vector<BenchConfig> sorted;
  for (const std::string& key : order)
    for (int full = 1; full >= 0; --full)
      for (const BenchConfig& c : configs)
        if (SeriesKey(c) == key && (c.spp == 0) == bool(full)) sorted.push_back(c);
  return sorted;
}

// One row's times: --repeat runs, their median and minimum and the phases of
// the run nearest the median; then the estimate from one more run, untimed,
// with the half buffers (they cost 40-100 % more: docs/ERROR_ESTIMATE.md;
// pbrt-v3's film has none). Returns the last timed run.
ReconstructResult TimeRow(const BenchOptions& o, const ReconstructOptions& ro, BenchRow& row) {
  ReconstructResult last;
  std::vector<Timings> phases;
  for (int k = 0; k < o.repeat; ++k) {
    const auto t0 = Clock::now();
    ReconstructResult r = Reconstruct(ro);
    row.walls.push_back(SecondsSince(t0));
    phases.push_back(r.timings);
    if (k + 1 == o.repeat) last = std::move(r);
  }
  row.wallMin = *std::min_element(row.walls.begin(), row.walls.end());
  row.wallMedian = Median(row.walls);
  size_t mid = 0;
  for (size_t k = 1; k < row.walls.size(); ++k)
    if (std::fabs(row.walls[k] - row.wallMedian) < std::fabs(row.walls[mid] - row.wallMedian)) mid = k;
  row.phases = phases[mid];
  row.samples = last.stats.samples;
  if (!ro.film.pbrtReplay) {
    ReconstructOptions halves = ro;
    halves.film.halfBuffers = true;
    const ReconstructResult h = Reconstruct(halves);
    if (h.errorEstimate.have) {
      row.rmseEstimate = h.errorEstimate.rmse;
      row.relMseEstimate = h.errorEstimate.relMse;
    }
  }
  return last;
}

// A row's error: against the reference, else (fewer spp) against its
// configuration's full image, made untimed when no row has it.
void MeasureError(const BenchOptions& o, const std::optional<Image>& given, const Image& image,
                  std::map<std::string, Image>& fullImages, BenchRow& row) {
  const BenchConfig& c = row.config;
  if (given) {
    row.error = ImageError(image, *given, o.reference);
    row.errorAgainst = "reference";
    if (!row.error.Comparable())  // as reconstruct --reference: never a table of nothing
      throw CannotJudgeError(o.reference + ": nothing comparable: no value is finite in both the reference and the " +
                             SeriesLabel(c) + " image");
  } else if (c.spp == 0) {
    fullImages[SeriesKey(c)] = image;
  } else {
    auto it = fullImages.find(SeriesKey(c));
    if (it == fullImages.end()) {
      BenchConfig full = c;
      full.spp = 0;
      it = fullImages.emplace(SeriesKey(c), Reconstruct(FilmOptionsFor(o, full)).image).first;
    }
    row.error = ImageError(image, it->second, "the full image");
    row.errorAgainst = "full dump image";
  }
}

// The Pareto front of (median time, error): no other row is at least as
// fast and at least as accurate, and better in one.
void MarkPareto(std::vector<BenchRow>& rows) {
  for (BenchRow& a : rows) {
    const double ea = a.Error();
    if (!std::isfinite(ea)) continue;
    a.pareto = std::none_of(rows.begin(), rows.end(), [&](const BenchRow& b) {
      const double eb = b.Error();
      return &a != &b && std::isfinite(eb) && b.wallMedian <= a.wallMedian && eb <= ea &&
             (b.wallMedian < a.wallMedian || eb < ea);
    });
  }
}

}  // namespace

BenchResult RunBench(const BenchOptions& o) {
  o.Validate();
  const std::vector<int> threadList = o.threads.empty() ? std::vector<int>{HardwareThreads()} : o.threads;
  std::optional<BenchConfig> render;
  std::vector<std::string> skipped;
  const std::vector<BenchConfig> configs = FullImagesFirst(Configurations(o, threadList, render, skipped));
  ReadOptions probe = o.base.read;
  const Header header = ProbeInputs(probe);
  BenchResult res;
  res.inputs = o.base.read.inputs;
  res.reference = o.reference;
  res.resolution = header.fullResolution;
  res.psnrPeak = o.psnrPeak;
  res.repeat = o.repeat;
  res.renderSpp = o.renderSpp;
  res.skipped = skipped;
  std::optional<Image> given;
  if (!o.reference.empty()) {
    const std::array<float, 4> crop = o.base.film.crop ? *o.base.film.crop : header.cropWindow;
    const Bounds2i cpb = CroppedPixelBounds(header.fullResolution, crop);
    given = ReadReferenceImage(o.reference, header.fullResolution, &cpb);
    res.referenceNote = "errors against " + o.reference;
  } else {
    res.referenceNote = "no --reference: rows with fewer spp are measured against the dump's full image of the same "
                        "configuration; rows with every sample have only the reference-free estimate";
  }
  std::map<std::string, Image> fullImages;
  size_t done = 0;
  for (const BenchConfig& c : configs) {
    const std::string what = SeriesLabel(c) + ", " + SppText(c, o.renderSpp) + " spp, " + std::to_string(c.threads) +
                             (c.threads == 1 ? " thread" : " threads");
    DrawProgress(o.progress, done, configs.size(), what);
    BenchRow row;
    row.config = c;
    row.render = render && SameFilm(c, *render);
    const ReconstructOptions ro = FilmOptionsFor(o, c);
    const ReconstructResult last = TimeRow(o, ro, row);
    for (const std::string& line : ReportLines(last, ro))
      if (line.rfind("warning: ", 0) == 0 && std::find(res.warnings.begin(), res.warnings.end(), line) == res.warnings.end())
        res.warnings.push_back(line);
    MeasureError(o, given, last.image, fullImages, row);
    res.rows.push_back(std::move(row));
    ++done;
  }
  DrawProgress(o.progress, done, configs.size(), "");
  MarkPareto(res.rows);
  std::stable_sort(res.rows.begin(), res.rows.end(),
                   [](const BenchRow& a, const BenchRow& b) { return a.wallMedian < b.wallMedian; });
  return res;
}

// ------------------------------------------------------------------ table

std::string BenchTable(const BenchResult& r) {
  std::vector<std::vector<std::string>> cells;
  cells.push_back({"", "filter", "radius", "table", "precision", "spp", "threads", "wall s", "min s", "RMSE", "relMSE",
                   "PSNR", "max abs", "at", "RMSE est."});
  for (const BenchRow& w : r.rows) {
    const BenchConfig& c = w.config;
    const bool e = w.error.Comparable();
    std::string mark = std::string(w.pareto ? "*" : "") + (w.render ? "R" : "");
    cells.push_back({mark, FilterText(c.filter), RadiusText(c.filter), TableText(c.table), c.precision,
                     SppText(c, r.renderSpp), std::to_string(c.threads), Num(w.wallMedian, "%.4f"),
                     Num(w.wallMin, "%.4f"), e ? Num(w.error.rmse) : "-", e ? Num(w.error.relMse) : "-",
                     e ? Num(w.error.diff.Psnr(r.psnrPeak), "%.2f") : "-", e ? Num(w.error.maxAbs) : "-",
                     e ? std::to_string(w.error.maxX) + "," + std::to_string(w.error.maxY) : "-",
                     w.rmseEstimate ? Num(*w.rmseEstimate) : "-"});
  }
  std::vector<size_t> width(cells[0].size(), 0);
  for (const auto& row : cells)
    for (size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  std::ostringstream s;
  s << "pbrtfilm bench: " << r.rows.size() << " configurations, median of " << r.repeat << " run"
    << (r.repeat == 1 ? "" : "s") << " each, " << r.resolution.x << " x " << r.resolution.y << "\n"
    << r.referenceNote << "\n";
  for (const auto& row : cells) {
    for (size_t i = 0; i < row.size(); ++i) {
      const bool left = i >= 1 && i <= 4;
      const std::string pad(width[i] - row[i].size(), ' ');
      s << (i ? "  " : "") << (left ? row[i] + pad : pad + row[i]);
    }
    s << "\n";
  }
  for (const std::string& k : r.skipped) s << "left out: " << k << "\n";
  s << "* on the Pareto front of time against error (RMSE, else the estimate); R the render's own configuration;\n"
       "PSNR with peak "
    << Num(r.psnrPeak, "%g") << "; sorted by median wall time\n";
  return s.str();
}

// ------------------------------------------------------------ JSON and CSV

namespace {

nlohmann::json NumOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json RowJson(const BenchRow& w, const BenchResult& r) {
  const BenchConfig& c = w.config;
  const bool e = w.error.Comparable();
  nlohmann::json j;
  j["filter"] = FilterName(c.filter.kind);
  j["radius"] = {c.filter.radius.x, c.filter.radius.y};
  j["filter_description"] = DescribeFilter(c.filter);
  j["filter_table"] = c.table ? nlohmann::json(c.table) : nlohmann::json("exact");
  j["precision"] = c.precision;
  j["spp"] = c.spp ? nlohmann::json(c.spp) : r.renderSpp ? nlohmann::json(*r.renderSpp) : nlohmann::json(nullptr);
  j["spp_limit"] = c.spp ? nlohmann::json(c.spp) : nlohmann::json(nullptr);
  j["samples"] = w.samples;
  j["threads"] = c.threads;
  j["wall_s"] = w.wallMedian;
  j["wall_min_s"] = w.wallMin;
  j["walls_s"] = w.walls;
  j["phases_s"] = {{"setup", w.phases.setup},
                   {"read", w.phases.read},
                   {"accumulate", w.phases.accumulate},
                   {"develop", w.phases.develop}};
  j["rmse"] = e ? NumOrNull(w.error.rmse) : nullptr;
  j["rel_mse"] = e ? NumOrNull(w.error.relMse) : nullptr;
  j["psnr"] = e ? NumOrNull(w.error.diff.Psnr(r.psnrPeak)) : nullptr;
  j["max_abs"] = e ? NumOrNull(w.error.maxAbs) : nullptr;
  j["max_at"] = e ? nlohmann::json({w.error.maxX, w.error.maxY}) : nlohmann::json(nullptr);
  j["error_against"] = w.errorAgainst.empty() ? nlohmann::json(nullptr) : nlohmann::json(w.errorAgainst);
  j["rmse_estimate"] = w.rmseEstimate ? NumOrNull(*w.rmseEstimate) : nullptr;
  j["rel_mse_estimate"] = w.relMseEstimate ? NumOrNull(*w.relMseEstimate) : nullptr;
  j["pareto"] = w.pareto;
  j["render"] = w.render;
  return j;
}

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string CsvField(const nlohmann::json& v) {
  std::string s = v.is_null() ? "" : v.is_string() ? v.get<std::string>() : v.dump();
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

}  // namespace

nlohmann::json BenchJson(const BenchResult& r) {
  nlohmann::json j;
  j["schema"] = "pbrtfilm-bench/1";
  j["inputs"] = r.inputs;
  j["reference"] = r.reference.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.reference);
  j["reference_note"] = r.referenceNote;
  j["resolution"] = {r.resolution.x, r.resolution.y};
  j["repeat"] = r.repeat;
  j["psnr_peak"] = r.psnrPeak;
  j["left_out"] = r.skipped;
  j["rows"] = nlohmann::json::array();
  for (const BenchRow& w : r.rows) j["rows"].push_back(RowJson(w, r));
  return j;
}

std::string BenchCsv(const BenchResult& r) {
  static const char* kCols[] = {"filter", "radius_x", "radius_y", "filter_table", "precision", "spp", "spp_limit", "samples",
                                "threads", "wall_s", "wall_min_s", "rmse", "rel_mse", "psnr", "max_abs", "max_x",
                                "max_y", "error_against", "rmse_estimate", "rel_mse_estimate", "pareto", "render"};
  std::ostringstream s;
  for (size_t i = 0; i < std::size(kCols); ++i) s << (i ? "," : "") << kCols[i];
  s << "\n";
  for (const BenchRow& w : r.rows) {
    nlohmann::json j = RowJson(w, r);
    j["radius_x"] = j["radius"][0];
    j["radius_y"] = j["radius"][1];
    j["max_x"] = j["max_at"].is_null() ? nlohmann::json(nullptr) : j["max_at"][0];
    j["max_y"] = j["max_at"].is_null() ? nlohmann::json(nullptr) : j["max_at"][1];
    for (size_t i = 0; i < std::size(kCols); ++i) s << (i ? "," : "") << CsvField(j[kCols[i]]);
    s << "\n";
  }
  return s.str();
}

// ------------------------------------------------------------------- plot

namespace {

// A gnuplot string literal (double quotes; backslash and quote escaped).
std::string GnuplotString(const std::string& t) {
  std::string q = "\"";
  for (char ch : t) {
    if (ch == '"' || ch == '\\') q += '\\';
    q += (ch == '\n' ? ' ' : ch);
  }
  return q + "\"";
}

// Runs gnuplot with `script` on its standard input; returns what it writes
// on its standard output (the PNG). Nothing goes through a file: a signal
// leaves nothing behind. Throws InputError naming `what` on a failure.
std::string RunGnuplot(const std::string& script, const std::string& what) {
  int in[2], out[2], err[2];
  if (::pipe2(in, O_CLOEXEC) || ::pipe2(out, O_CLOEXEC) || ::pipe2(err, O_CLOEXEC))
    throw InputError(what + ": cannot make pipes for gnuplot: " + std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], 0);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  std::vector<char*> argv = {const_cast<char*>("gnuplot"), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  for (int fd : {in[0], out[1], err[1]}) ::close(fd);
  if (rc != 0) {
    for (int fd : {in[1], out[0], err[0]}) ::close(fd);
    throw InputError(what + ": cannot run gnuplot (" + std::strerror(rc) + "; scripts/setup.sh installs it)");
  }
  // the script goes in from a thread of its own while both outputs are read here
  std::thread feeder([fd = in[1], &script] {
    for (size_t done = 0; done < script.size();) {
      const ssize_t k = ::write(fd, script.data() + done, script.size() - done);
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0) break;  // gnuplot went away: its status says why
      done += size_t(k);
    }
    ::close(fd);
  });
  std::string png, msg;
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  for (int open = 2; open > 0;) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (pollfd& f : fds) {
      if (f.fd < 0 || !(f.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[65536];
      const ssize_t k = ::read(f.fd, buf, sizeof buf);
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0) {
        ::close(f.fd);
        f.fd = -1;
        --open;
        continue;
      }
      (&f == &fds[0] ? png : msg).append(buf, size_t(k));
    }
  }
  feeder.join();
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw InputError(what + ": waiting for gnuplot: " + std::strerror(errno));
  std::string last;  // its last message line
  std::istringstream lines(msg);
  for (std::string line; std::getline(lines, line);)
    if (line.find_first_not_of(" \t^") != std::string::npos) last = line;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw InputError(what + ": gnuplot failed (" +
                     (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : std::string("killed by a signal")) +
                     (last.empty() ? std::string(")") : "): " + last));
  static const char kPng[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  if (png.size() < 8 || std::memcmp(png.data(), kPng, 8) != 0)
    throw InputError(what + ": gnuplot wrote no PNG" + (last.empty() ? std::string() : " (" + last + ")"));
  return png;
}

}  // namespace

void CheckGnuplot(const std::string& png) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "";
  for (size_t b = 0; b <= dirs.size();) {
    size_t e = dirs.find(':', b);
    if (e == std::string::npos) e = dirs.size();
    const std::string d = e > b ? dirs.substr(b, e - b) : ".";
    if (::access((d + "/gnuplot").c_str(), X_OK) == 0) return;
    b = e + 1;
  }
  throw InputError(png + ": --plot needs gnuplot, which is not on the PATH (scripts/setup.sh installs it)");
}

std::string BenchPlot(const BenchResult& r, const std::string& what) {
  // The series: one per filter configuration, in the order the rows first show them.
  std::vector<std::string> keys, labels;
  for (const BenchRow& w : r.rows)
    if (std::find(keys.begin(), keys.end(), SeriesKey(w.config)) == keys.end()) {
      keys.push_back(SeriesKey(w.config));
      labels.push_back(SeriesLabel(w.config));
    }
  const double pixels = std::max(1.0, double(r.resolution.x) * double(r.resolution.y));
  const int threads0 = r.rows.empty() ? 1 : r.rows.front().config.threads;
  // The data as gnuplot datablocks: $t<k> (wall, error) of every row of
  // series k; $s<k> (spp, error) at one thread count, by spp; $front, $own.
  std::ostringstream gp;
  gp.precision(17);
  std::vector<bool> hasTime(keys.size(), false), hasSpp(keys.size(), false);
  for (size_t k = 0; k < keys.size(); ++k) {
    std::vector<std::pair<double, double>> bySpp;
    gp << "$t" << k << " << EOD\n";
    for (const BenchRow& w : r.rows) {
      if (SeriesKey(w.config) != keys[k] || !std::isfinite(w.Error()) || !(w.Error() > 0)) continue;
      gp << w.wallMedian << " " << w.Error() << "\n";
      hasTime[k] = true;
      const double spp = w.config.spp ? double(w.config.spp) : r.renderSpp ? double(*r.renderSpp) : double(w.samples) / pixels;
      if (w.config.threads == threads0) bySpp.push_back({spp, w.Error()});
    }
    gp << "EOD\n$s" << k << " << EOD\n";
    std::sort(bySpp.begin(), bySpp.end());
    for (auto& p : bySpp) gp << p.first << " " << p.second << "\n";
    gp << "EOD\n";
    hasSpp[k] = !bySpp.empty();
  }
  std::vector<std::pair<double, double>> front, own;
  for (const BenchRow& w : r.rows) {
    if (!std::isfinite(w.Error()) || !(w.Error() > 0)) continue;
    if (w.pareto) front.push_back({w.wallMedian, w.Error()});
    if (w.render) own.push_back({w.wallMedian, w.Error()});
  }
  std::sort(front.begin(), front.end());
  for (auto [name, v] : {std::pair<const char*, std::vector<std::pair<double, double>>*>{"$front", &front}, {"$own", &own}}) {
    gp << name << " << EOD\n";
    for (auto& p : *v) gp << p.first << " " << p.second << "\n";
    gp << "EOD\n";
  }
  gp << "set terminal pngcairo size 1400,560 enhanced font \"sans,10\"\n"
     << "set multiplot layout 1,2 title " << GnuplotString("pbrtfilm bench: " + r.referenceNote) << " font \",9\"\n"
     << "set logscale xy\nset grid\nset key outside bottom center horizontal maxrows 3 font \",9\"\n"
     << "set format y \"%.0e\"\n";
  auto plot = [&](const std::string& xlabel, const char* block, const std::vector<bool>& has, const char* style,
                  const std::string& extra) {
    gp << "set xlabel " << GnuplotString(xlabel) << "\nset ylabel \"RMSE (estimate where no reference)\"\n";
    std::string cmd;
    for (size_t k = 0; k < keys.size(); ++k) {
      if (!has[k]) continue;
      cmd += std::string(cmd.empty() ? "plot " : ", ") + block + std::to_string(k) + " using 1:2 with " + style +
             " pt " + std::to_string(5 + int(k % 8)) + " ps 1.3 lw 1.5 title " + GnuplotString(labels[k]);
    }
    // gnuplot refuses a log axis with nothing on it: an empty panel says why
    if (cmd.empty())
      gp << "unset logscale\nset label 1 \"no row has an error to plot\" at graph 0.5,0.5 center\n"
            "plot [0:1][0:1] NaN notitle\nunset label 1\nset logscale xy\n";
    else
      gp << cmd << extra << "\n";
  };
  // the front and the render's rows over the first panel's points
  std::string extra;
  if (!front.empty()) extra += ", $front using 1:2 with lines dt 2 lc rgb \"black\" title \"Pareto front\"";
  if (!own.empty()) extra += ", $own using 1:2 with points pt 6 ps 3 lc rgb \"red\" title \"the render's own\"";
  plot("wall time, s (median)", "$t", hasTime, "points", extra);
  plot("samples per pixel", "$s", hasSpp, "linespoints", "");
  gp << "unset multiplot\n";
  return RunGnuplot(gp.str(), what);
}

}  // namespace pbrtfilm
