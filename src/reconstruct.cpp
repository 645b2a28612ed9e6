#include "reconstruct.h"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "errors.h"
#include "json_util.h"
#include "partial.h"
#include "splat_kernel.h"
#include "pbrtfilm/version.h"

namespace pbrtfilm {

using Clock = std::chrono::steady_clock;
static double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

int HardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

uint64_t PeakRssBytes() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return uint64_t(ru.ru_maxrss) * 1024;
}

static uint64_t PhysicalMemory() {
  long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? uint64_t(pages) * uint64_t(size) : 0;
}

namespace {

// A one-line progress bar on stderr: records, rate, and (when the input size
// is known) percentage and ETA. Redrawn at most 5 times a second.
class Progress {
 public:
  Progress(bool on, uint64_t totalBytes) : on_(on), total_(totalBytes), t0_(Clock::now()), last_(t0_) {}
  void Update(uint64_t records, uint64_t bytes) {
    if (!on_) return;
    const auto now = Clock::now();
    if (Seconds(last_, now) < 0.2) return;
    last_ = now;
    const double t = Seconds(t0_, now), rate = t > 0 ? double(records) / t : 0;
    char line[160];
    if (total_ > 0) {
      const double f = std::min(1.0, double(bytes) / double(total_));
      const int w = 24, filled = int(f * w);
      std::string bar(size_t(filled), '=');
      bar += std::string(size_t(w - filled), ' ');
      const double eta = f > 0 ? t * (1 - f) / f : 0;
      std::snprintf(line, sizeof line, "\rpbrtfilm: [%s] %3.0f%%  %.1fM records  %.1fM/s  ETA %.0fs ", bar.c_str(),
                    100 * f, double(records) / 1e6, rate / 1e6, eta);
    } else {
      std::snprintf(line, sizeof line, "\rpbrtfilm: %.1fM records  %.1fM/s ", double(records) / 1e6, rate / 1e6);
    }
    std::fputs(line, stderr);
    drawn_ = true;
  }
  void Done() {
    if (drawn_) std::fputs("\r\033[K", stderr);
  }

 private:
  bool on_;
  uint64_t total_;
  Clock::time_point t0_, last_;
  bool drawn_ = false;
};

std::string FormatBytes(uint64_t b) {
  std::ostringstream s;
  s.precision(3);
  s << double(b) / double(1 << 20) << " MiB";
  return s.str();
}

}  // namespace

ReconstructResult Reconstruct(const ReconstructOptions& opts) {
  const auto t0 = Clock::now();
  ReconstructResult res;
  res.threads = opts.threads > 0 ? opts.threads : HardwareThreads();
  // Per record in flight: 3 chunks of 24 B (one read, one classified, one
  // splatted) with a 4 B tile code and a 4 B index in the tile lists, or
  // (scattered dumps) 2 chunks, the code and a copy (~1.1 x 24 B with the
  // records copied to two tiles).
  const uint64_t perRecord = 3 * sizeof(Record) + 4 + 5;
  const uint64_t budgetRecords = std::max<uint64_t>(4096, opts.memoryBytes / perRecord);
  // Chunks of ~256K records (6 MiB) keep a chunk's records and codes in the
  // last-level cache between binning and splatting (bench/: faster than 1M
  // on a tile-ordered dump). A dump whose first chunk reaches most tiles
  // (scattered, e.g. random order) instead gets chunks as large as the
  // --memory budget allows: every chunk sweeps the whole film through the
  // cache, so fewer chunks mean less memory traffic (bench/: random order
  // 1.1 s -> 0.7 s).
  res.chunkRecords = opts.chunkRecords ? opts.chunkRecords : size_t(std::min<uint64_t>(budgetRecords, 1u << 18));
  const size_t scatteredChunk = opts.chunkRecords ? opts.chunkRecords : size_t(std::min<uint64_t>(budgetRecords, 1u << 20));
  std::atomic<size_t> liveChunk{res.chunkRecords};
  ReaderOptions ro;
  ro.chunkRecords = res.chunkRecords;
  ro.liveChunkRecords = &liveChunk;
  ro.allowTruncated = opts.allowTruncated;
  auto src = OpenDumps(opts.inputs, ro);

  res.header = src->GetHeader();
  FilmSettings& fs = res.settings;
  fs.header = res.header;
  fs.crop = opts.crop ? *opts.crop : res.header.cropWindow;
  if (opts.crop) {
    Header h = res.header;
    h.cropWindow = fs.crop;
    try {
      ValidateHeader(h, "--crop", true);
    } catch (const InputError& e) {
      throw UsageError(e.what());
    }
  }
  fs.filter = opts.filter;
  fs.tableSize = opts.tableSize;
  fs.maxSampleLuminance = opts.maxSampleLuminance;
  fs.invalid = opts.invalid;
  fs.negative = opts.negative;
  fs.lobes = opts.lobes;
  fs.lobeThreshold = opts.lobeThreshold;
  if (!(opts.lobeThreshold >= 0 && opts.lobeThreshold < 1)) throw UsageError("--lobe-threshold must be in [0, 1)");
  if (fs.invalid == InvalidPolicy::Keep) throw UsageError("--invalid keep is not a policy; NaN/Inf cannot be kept");
  ValidateFilterParams(fs.filter);
  if (!(opts.maxSampleLuminance > 0)) throw UsageError("--max-sample-luminance must be > 0");

  res.croppedPixelBounds = CroppedPixelBounds(fs.header.fullResolution, fs.crop);
  const uint64_t need = Film::RequiredBytes(res.croppedPixelBounds, opts.lobes == LobePolicy::Positive ? 8 : 5),
                 have = PhysicalMemory();
  if (have && need > have)
    throw InputError(src->Name() + ": the film for " + std::to_string(res.croppedPixelBounds.Width()) + " x " +
                     std::to_string(res.croppedPixelBounds.Height()) + " pixels needs " + FormatBytes(need) +
                     ", more than this machine's " + FormatBytes(have));
  for (const std::string& a : opts.aovs) fs.stats |= a == "count" || a == "variance";
  fs.stats |= opts.partial;
  fs.floatAccumulation = opts.floatAccumulation;
  if (fs.floatAccumulation && fs.stats)
    throw UsageError("--precision float is for comparisons with pbrt-v3; it does not combine with --partial or --aov count/variance");
  res.film = std::make_shared<Film>(fs);
  Film& film = *res.film;
  res.filmBytes = Film::RequiredBytes(res.croppedPixelBounds, film.Planes());
  res.sampleBounds = film.GetSampleBounds();
  res.kernel = KernelIsaName(ActiveKernel());
  TileScheduler sched(film, res.threads);

  const auto t1 = Clock::now();
  double readSeconds = 0;
  {
    // The next chunk is read by one of the workers while this one is
    // classified and the previous one splatted (see TileScheduler::Process):
    // reading overlaps splatting. A third buffer when the splat phase reads
    // the previous chunk's records where they are (ordered dumps).
    SampleChunk chunk, next, splatting;
    uint64_t nSamples = 0, nSplats = 0;
    Progress progress(opts.progress, src->TotalBytes());
    auto read = [&](SampleChunk& c) {
      const auto r0 = Clock::now();
      const bool more = src->Next(c);
      readSeconds += Seconds(r0, Clock::now());
      return more;
    };
    bool more = read(chunk);
    while (more) {
      progress.Update(nSamples + nSplats, src->BytesRead());
      chunk.firstSample = nSamples;
      chunk.firstSplat = nSplats;
      nSamples += chunk.samples.size();
      nSplats += chunk.splats.size();
      bool nextMore = false;
      sched.Process(&chunk, [&] { nextMore = read(next); });
      if (chunk.samples.size() >= res.chunkRecords && res.chunkRecords < scatteredChunk &&
          sched.ActiveTiles() * 2 > size_t(film.TileCount())) {
        // takes effect from the chunk after `next`
        res.chunkRecords = scatteredChunk;
        liveChunk.store(scatteredChunk, std::memory_order_relaxed);
      }
      if (sched.HoldsIncoming())
        std::swap(splatting, chunk);  // splatted from there during the next call
      else if (splatting.samples.capacity() > 0)
        splatting = SampleChunk();  // copied lists: the third buffer is not needed
      std::swap(chunk, next);
      more = nextMore;
    }
    sched.Process(nullptr);
    progress.Done();
  }
  sched.ReleaseBuffers();
  const auto t2 = Clock::now();
  if (!opts.partial) {
    res.image = Develop(film, DevelopOptions{opts.splatScale, opts.scale, res.threads}, &res.develop);
    for (const std::string& a : opts.aovs) res.aovs.push_back({a, AovChannel(film, a)});
  }
  const auto t3 = Clock::now();
  res.stats = sched.Stats();
  res.read = src->Stats();
  res.timings.setup = Seconds(t0, t1);
  res.timings.read = readSeconds;
  res.timings.splat = Seconds(t1, t2);
  res.timings.develop = Seconds(t2, t3);
  res.timings.total = Seconds(t0, t3);
  return res;
}

ReconstructResult RunReconstruct(const ReconstructOptions& opts) {
  if (opts.output.empty()) throw UsageError("no output given (-o OUT)");
  for (auto& in : opts.inputs)
    if (in != "-" && SameFile(in, opts.output))
      throw UsageError("output " + opts.output + " is also an input; refusing to overwrite it");
  if (opts.partial && FormatFromPath(opts.output) != ImageFormat::EXR)
    throw UsageError("--partial writes an EXR, not " + opts.output);
  if (opts.partial && (opts.half || !opts.aovs.empty()))
    throw UsageError("--partial keeps every accumulator in full precision; --half and --aov do not apply");
  if (opts.half && FormatFromPath(opts.output) != ImageFormat::EXR)
    throw UsageError("--half applies to EXR output only, not " + opts.output);
  CheckOutputPath(opts.output);
  ReconstructResult res = Reconstruct(opts);
  const auto t1 = Clock::now();
  WriteOptions wo;
  wo.half = opts.half;
  wo.threads = res.threads;
  wo.exrCompression = opts.exrCompression;
  if (opts.partial)
    WritePartial(opts.output, *res.film, MakeMetadata(res, opts), wo);
  else
    res.write = WriteImage(opts.output, res.image, wo, MakeMetadata(res, opts), res.aovs);
  res.timings.write = Seconds(t1, Clock::now());
  res.timings.total += res.timings.write;
  res.peakRssBytes = PeakRssBytes();
  if (!opts.statsJson.empty()) {
    const std::string tmp = opts.statsJson + ".tmp" + std::to_string(getpid());
    FILE* f = std::fopen(tmp.c_str(), "wb");
    const std::string doc = StatsJson(res, opts);
    bool ok = f && std::fwrite(doc.data(), 1, doc.size(), f) == doc.size();
    ok = f && std::fclose(f) == 0 && ok;
    if (!ok || std::rename(tmp.c_str(), opts.statsJson.c_str()) != 0) {
      std::remove(tmp.c_str());
      throw InputError("--stats-json " + opts.statsJson + ": cannot write: " + std::strerror(errno));
    }
  }
  return res;
}

static nlohmann::json Num(float v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}


std::string StatsJson(const ReconstructResult& r, const ReconstructOptions& o) {
  using nlohmann::json;
  const FilterParams& f = o.filter;
  json filter = {{"name", FilterName(f.kind)}, {"xradius", f.radius.x}, {"yradius", f.radius.y}};
  if (f.kind == FilterKind::Gaussian) filter["alpha"] = f.alpha;
  if (f.kind == FilterKind::Mitchell) {
    filter["B"] = f.B;
    filter["C"] = f.C;
  }
  if (f.kind == FilterKind::Sinc) filter["tau"] = f.tau;
  const double busy = r.timings.total > 0 ? r.timings.total : 1;
  json j = {
      {"schema", "pbrtfilm-stats/1"},
      {"version", PBRTFILM_VERSION},
      {"inputs", o.inputs},
      {"output", o.output},
      {"settings",
       {{"filter", filter},
        {"filter_table", o.tableSize == 0 ? json("exact") : json(o.tableSize)},
        {"crop_window", r.settings.crop},
        {"max_sample_luminance", Num(o.maxSampleLuminance)},
        {"splat_scale", o.splatScale},
        {"scale", o.scale},
        {"invalid", InvalidPolicyName(o.invalid)},
        {"negative", InvalidPolicyName(o.negative)},
        {"negative_lobes", LobePolicyName(o.lobes)},
        {"precision", o.floatAccumulation ? "float" : "double"},
        {"lobe_threshold", o.lobeThreshold},
        {"aov", o.aovs},
        {"threads", r.threads},
        {"chunk_records", r.chunkRecords},
        {"kernel", r.kernel},
        {"half", o.half},
        {"exr_compression", o.exrCompression}}},
      {"image",
       {{"full_resolution", {r.header.fullResolution.x, r.header.fullResolution.y}},
        {"color", ColorSpaceName(r.header.color)},
        {"cropped_pixel_bounds", BoundsJson(r.croppedPixelBounds)},
        {"sample_bounds", BoundsJson(r.sampleBounds)}}},
      {"counts",
       {{"samples", r.stats.samples},
        {"splats", r.stats.splats},
        {"samples_invalid", InvalidJson(r.stats.sampleInvalid)},
        {"splats_invalid", InvalidJson(r.stats.splatInvalid)},
        {"samples_zeroed", r.stats.samplesZeroed},
        {"splats_outside_crop", r.stats.splatsOutside},
        {"zero_weight_pixels", r.develop.zeroWeightPixels},
        {"negative_weight_pixels", r.develop.negativeWeightPixels},
        {"fragile_pixels", r.develop.fragilePixels},
        {"fragile_repaired", r.develop.fragileRepaired},
        {"fragile_unresolved", r.develop.fragileUnresolved},
        {"truncated_records_lost", r.read.truncatedRecordsLost},
        {"blocks", r.read.blocks},
        {"half_overflow", r.write.halfOverflow},
        {"nan_written_as_zero", r.write.nanWritten}}},
      {"timings_s",
       {{"setup", r.timings.setup},
        {"read", r.timings.read},
        {"bin", r.stats.binSeconds},
        {"splat", r.stats.splatSeconds},
        {"splats", r.stats.splatsSeconds},
        {"develop", r.timings.develop},
        {"write", r.timings.write},
        {"total", r.timings.total}}},
      {"throughput",
       {{"bytes_read", r.read.bytes},
        {"records_per_second", double(r.stats.samples + r.stats.splats) / busy},
        {"megabytes_per_second", double(r.read.bytes) / 1e6 / busy}}},
      {"memory", {{"peak_rss_bytes", r.peakRssBytes}, {"film_bytes", r.filmBytes},
                  {"chunk_bytes", uint64_t(r.chunkRecords) * sizeof(Record)}}},
      {"warnings", r.read.warnings}};
  return j.dump(2) + "\n";
}

static std::string InvalidSummary(const char* what, const InvalidStats& s) {
  std::ostringstream o;
  o << s.Total() << " invalid " << what << ":";
  for (int c = 0; c < kInvalidClasses; ++c) {
    if (!s.count[c]) continue;
    o << " " << InvalidClassName(c) << " " << s.count[c] << " (first at";
    for (uint64_t i : s.first[c]) o << " " << i;
    o << ")";
  }
  return o.str();
}

std::vector<std::string> ReportLines(const ReconstructResult& r, const ReconstructOptions& o) {
  std::vector<std::string> lines;
  for (auto& w : r.read.warnings) lines.push_back("warning: " + w);
  if (r.stats.sampleInvalid.Total())
    lines.push_back("warning: " + InvalidSummary("camera samples", r.stats.sampleInvalid) + "; --invalid " +
                    InvalidPolicyName(o.invalid) + ", --negative " + InvalidPolicyName(o.negative) + " (" +
                    std::to_string(r.stats.samplesZeroed) + " kept with L = 0)");
  if (r.stats.splatInvalid.Total())
    lines.push_back("warning: " + InvalidSummary("splats", r.stats.splatInvalid) + " (dropped, as pbrt-v3 does)");
  if (r.develop.fragilePixels)
    lines.push_back("warning: " + std::to_string(r.develop.fragilePixels) +
                    " pixels have a weight sum near zero or negative (negative filter lobes); " +
                    (o.lobes == LobePolicy::Positive
                         ? std::to_string(r.develop.fragileRepaired) + " developed from the positive part of the filter, " +
                               std::to_string(r.develop.fragileUnresolved) + " had no positive weight (written as 0)"
                         : std::string("kept as pbrt-v3 does (--negative-lobes positive repairs them)")));
  if (r.write.halfOverflow)
    lines.push_back("warning: " + std::to_string(r.write.halfOverflow) + " values above 65504 clamped for half output");
  if (r.write.nanWritten)
    lines.push_back("warning: " + std::to_string(r.write.nanWritten) + " NaN values written as 0");
  std::ostringstream s;
  s << r.stats.samples << " camera samples, " << r.stats.splats << " splats -> " << o.output << " ("
    << r.image.Width() << " x " << r.image.Height() << " of " << r.header.fullResolution.x << " x "
    << r.header.fullResolution.y << ", " << FilterName(o.filter.kind) << ", " << r.threads << " threads, "
    << r.timings.total << " s)";
  lines.push_back(s.str());
  return lines;
}

Metadata MakeMetadata(const ReconstructResult& r, const ReconstructOptions& o) {
  Metadata md;
  const FilterParams& f = o.filter;
  md.strings.push_back({"version", PBRTFILM_VERSION});
  md.strings.push_back({"filter", FilterName(f.kind)});
  md.floats.push_back({"filter_xradius", f.radius.x});
  md.floats.push_back({"filter_yradius", f.radius.y});
  if (f.kind == FilterKind::Gaussian) md.floats.push_back({"filter_alpha", f.alpha});
  if (f.kind == FilterKind::Mitchell) {
    md.floats.push_back({"filter_B", f.B});
    md.floats.push_back({"filter_C", f.C});
  }
  if (f.kind == FilterKind::Sinc) md.floats.push_back({"filter_tau", f.tau});
  md.strings.push_back({"filter_table", o.tableSize == 0 ? std::string("exact") : std::to_string(o.tableSize)});
  md.strings.push_back({"color", ColorSpaceName(r.header.color)});
  md.floats.push_back({"max_sample_luminance", o.maxSampleLuminance});
  md.floats.push_back({"splat_scale", o.splatScale});
  md.floats.push_back({"scale", o.scale});
  md.strings.push_back({"precision", o.floatAccumulation ? "float" : "double"});
  md.strings.push_back({"invalid_policy", InvalidPolicyName(o.invalid)});
  md.strings.push_back({"negative_policy", InvalidPolicyName(o.negative)});
  md.strings.push_back({"samples", std::to_string(r.stats.samples)});
  md.strings.push_back({"splats", std::to_string(r.stats.splats)});
  md.strings.push_back({"rejected_samples", std::to_string(r.stats.sampleInvalid.Total())});
  md.strings.push_back({"rejected_splats", std::to_string(r.stats.splatInvalid.Total())});
  for (int c = 0; c < kInvalidClasses; ++c)
    md.strings.push_back({std::string("invalid_") + InvalidClassName(c),
                          std::to_string(r.stats.sampleInvalid.count[c] + r.stats.splatInvalid.count[c])});
  md.strings.push_back({"zero_weight_pixels", std::to_string(r.develop.zeroWeightPixels)});
  md.strings.push_back({"negative_weight_pixels", std::to_string(r.develop.negativeWeightPixels)});
  md.strings.push_back({"fragile_pixels", std::to_string(r.develop.fragilePixels)});
  md.strings.push_back({"negative_lobes_policy", LobePolicyName(o.lobes)});
  std::ostringstream crop;
  crop << r.settings.crop[0] << " " << r.settings.crop[1] << " " << r.settings.crop[2] << " " << r.settings.crop[3];
  md.strings.push_back({"crop_window", crop.str()});
  return md;
}

}  // namespace pbrtfilm
