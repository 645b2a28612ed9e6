#include "reconstruct.h"
#include "replay.h"

#include <sys/resource.h>
#include <fcntl.h>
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
#include "engine_options.h"
#include "pbrtfilm/version.h"

namespace pbrtfilm {

using Clock = std::chrono::steady_clock;
static void ScanNonfinite(float* rgb, size_t pixels, const Bounds2i& dw, int y0, bool zero, NonfiniteStats& st);
static void CheckNonfinite(NonfiniteStats& st, NonfinitePolicy policy, const std::string& output);
static double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

int HardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

uint64_t PeakRssBytes() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return uint64_t(ru.ru_maxrss) * 1024;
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

}  // namespace

// The frame from the dump's header and the options (crop), and the memory
// the whole run will hold, checked against what this process may use before
// the film is allocated. Shared by the run and the dry run.
static void ResolveFrame(const ReconstructOptions& opts, const SampleSource& src, ReconstructResult& res,
                         bool checkMemory = true) {
  res.header = src.GetHeader();
  if (opts.sceneResolution && (opts.sceneResolution->x != res.header.fullResolution.x ||
                               opts.sceneResolution->y != res.header.fullResolution.y))
    throw InputError(opts.sceneFile + ": the scene's Film resolution " + std::to_string(opts.sceneResolution->x) +
                     " x " + std::to_string(opts.sceneResolution->y) + " differs from the dump's " +
                     std::to_string(res.header.fullResolution.x) + " x " + std::to_string(res.header.fullResolution.y) +
                     " (" + src.Name() + "): not the scene this dump was rendered from");
  res.settings.header = res.header;
  res.settings.crop = opts.crop ? *opts.crop : res.header.cropWindow;
  if (opts.crop) CheckCrop(res.header, *opts.crop);
  res.settings.filter = opts.filter;
  FilmSettings& fs = res.settings;
  fs.tableSize = opts.tableSize;
  fs.maxSampleLuminance = opts.maxSampleLuminance;
  fs.invalid = opts.invalid;
  fs.negative = opts.negative;
  fs.lobes = opts.lobes;
  fs.lobeThreshold = opts.lobeThreshold;
  for (const std::string& a : opts.aovs) fs.stats |= a == "count" || a == "variance";
  fs.stats |= opts.partial;
  fs.floatAccumulation = opts.floatAccumulation;
  res.croppedPixelBounds = CroppedPixelBounds(res.header.fullResolution, res.settings.crop);
  res.estimate = EstimateMemory(opts, res.header, res.settings.crop, opts.source ? DumpCounts{} : ScanCounts(opts.inputs));
  if (checkMemory)
    CheckMemory(res.estimate, src.Name() + ": the run",
                "a crop (--crop), a smaller --memory, or shards reconstructed apart and merged (split, merge) need less");
}

// --precision pbrt-v3: pbrt-v3's float film replayed (replay.h).
static ReconstructResult ReplayRun(const ReconstructOptions& opts, SampleSource& src, ReconstructResult& res,
                                   Clock::time_point t0) {
  ReplayOptions ro;
  ro.film = res.settings;
  ro.splatScale = opts.splatScale;
  ro.scale = opts.scale;
  ro.threads = res.threads;
  res.sampleBounds = SampleBounds(res.croppedPixelBounds, opts.filter.radius);
  res.kernel = "pbrt-v3 replay";
  res.inputs = src.Inputs();
  const auto t1 = Clock::now();
  ReplayResult rr = ReplayPbrtV3(src, ro, 0, &res.inputs);
  const auto t2 = Clock::now();
  res.image = std::move(rr.image);
  res.stats = rr.stats;
  res.develop = rr.develop;
  res.nonfinite = ApplyNonfinitePolicy(res.image, opts.nonfinite, opts.output);
  res.read = src.Stats();
  res.timings.setup = Seconds(t0, t1);
  res.timings.splat = Seconds(t1, t2);
  res.timings.total = Seconds(t0, Clock::now());
  return std::move(res);
}

ReconstructResult Reconstruct(const ReconstructOptions& opts) { return std::move(ReconstructFilms({opts})[0]); }

// Every film's frame from the one source (its headers are read once: stdin
// or a FIFO cannot be read twice), and the memory they need together checked
// (one film: ResolveFrame's own check).
static void ResolveFilms(const std::vector<ReconstructOptions>& films, const SampleSource& src,
                         const std::vector<ReconstructResult*>& results) {
  const bool several = films.size() > 1;
  MemoryEstimate all;
  for (size_t k = 0; k < films.size(); ++k) {
    ReconstructResult& res = *results[k];
    ResolveFrame(films[k], src, res, !several);
    all.baseline = res.estimate.baseline;
    all.Add(FilterName(films[k].filter.kind) + std::string(" film"), res.estimate.Total() - res.estimate.baseline);
  }
  if (several)
    CheckMemory(all, src.Name() + ": the " + std::to_string(films.size()) + " films",
                "fewer films per run, a crop (--crop) or a smaller --memory need less");
}

// One film of a run: its settings, accumulators and scheduler, and (with
// several films) its own copy of each chunk, since a scheduler may keep a
// chunk for its next call and zeroes invalid records in place.
struct FilmRun {
  const ReconstructOptions* opts = nullptr;
  ReconstructResult res;
  std::unique_ptr<TileScheduler> sched;
  SampleChunk chunk, splatting;
};

std::vector<ReconstructResult> ReconstructFilms(const std::vector<ReconstructOptions>& films) {
  if (films.empty()) throw UsageError("no film to reconstruct");
  for (const ReconstructOptions& f : films) ValidateOptions(f);
  const ReconstructOptions& opts = films[0];  // inputs, reading, threads, memory: shared by the films
  const auto t0 = Clock::now();
  const bool several = films.size() > 1;
  std::vector<FilmRun> runs(films.size());
  for (size_t k = 0; k < films.size(); ++k) runs[k].opts = &films[k];
  const int threads = opts.threads > 0 ? opts.threads : HardwareThreads();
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
  size_t chunkRecords = opts.chunkRecords ? opts.chunkRecords : size_t(std::min<uint64_t>(budgetRecords, 1u << 18));
  const size_t scatteredChunk = opts.chunkRecords ? opts.chunkRecords : size_t(std::min<uint64_t>(budgetRecords, 1u << 20));
  std::atomic<size_t> liveChunk{chunkRecords};
  ReaderOptions ro;
  ro.chunkRecords = chunkRecords;
  ro.liveChunkRecords = &liveChunk;
  ro.allowTruncated = opts.allowTruncated;
  auto src = opts.source ? opts.source(ro) : OpenDumps(opts.inputs, ro);

  std::vector<ReconstructResult*> results;
  for (FilmRun& run : runs) {
    run.res.threads = threads;
    run.res.chunkRecords = chunkRecords;
    results.push_back(&run.res);
  }
  ResolveFilms(films, *src, results);
  if (opts.pbrtReplay) {
    if (several) throw UsageError("--precision pbrt-v3 reconstructs one film per run");
    std::vector<ReconstructResult> out;
    out.push_back(ReplayRun(opts, *src, runs[0].res, t0));
    return out;
  }
  for (FilmRun& run : runs) {
    ReconstructResult& res = run.res;
    res.film = std::make_shared<Film>(res.settings);
    res.filmBytes = Film::RequiredBytes(res.croppedPixelBounds, res.film->Planes());
    res.sampleBounds = res.film->GetSampleBounds();
    res.kernel = KernelIsaName(run.opts->engine.kernel);
    run.sched = std::make_unique<TileScheduler>(*res.film, threads, run.opts->engine);
    res.inputs = src->Inputs();
    res.inputHashes.assign(res.inputs.size(), 0);
    res.inputRecords.assign(res.inputs.size(), 0);
  }
  bool anyPartial = false;
  for (const ReconstructOptions& f : films) anyPartial |= f.partial;

  const auto t1 = Clock::now();
  double readSeconds = 0;
  {
    // The next chunk is read by one of the workers while this one is
    // classified and the previous one splatted (see TileScheduler::Process):
    // reading overlaps splatting. A third buffer when the splat phase reads
    // the previous chunk's records where they are (ordered dumps). With
    // several films each gets a copy of the chunk (read and parsed once).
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
      if (anyPartial) {  // provenance: what each input contributed
        const uint64_t hash = ChunkHash(chunk);
        for (FilmRun& run : runs) {
          run.res.inputHashes[chunk.input] += hash;
          run.res.inputRecords[chunk.input] += chunk.Size();
        }
      }
      nSplats += chunk.splats.size();
      bool nextMore = false;
      for (size_t k = 0; k < runs.size(); ++k) {
        FilmRun& run = runs[k];
        SampleChunk* c = &chunk;
        if (several) {
          run.chunk.samples.assign(chunk.samples.begin(), chunk.samples.end());
          run.chunk.splats.assign(chunk.splats.begin(), chunk.splats.end());
          run.chunk.spans = chunk.spans;
          run.chunk.firstSample = chunk.firstSample;
          run.chunk.firstSplat = chunk.firstSplat;
          run.chunk.input = chunk.input;
          c = &run.chunk;
        }
        try {
          if (k == 0)
            run.sched->Process(c, [&] { nextMore = read(next); });
          else
            run.sched->Process(c);
        } catch (const PolicyError& e) {  // name the file and where in it
          throw InputError(chunk.Where(run.res.inputs[chunk.input].name, e.kind, e.indexInChunk) + ": " + e.what());
        }
        if (several) {
          if (run.sched->HoldsIncoming())
            std::swap(run.splatting, run.chunk);  // splatted from there during the next call
          else if (run.splatting.samples.capacity() > 0)
            run.splatting = SampleChunk();
        }
      }
      TileScheduler& first = *runs[0].sched;
      if (chunk.samples.size() >= chunkRecords && chunkRecords < scatteredChunk &&
          first.ActiveTiles() * 2 > size_t(runs[0].res.film->TileCount())) {
        // takes effect from the chunk after `next`
        chunkRecords = scatteredChunk;
        for (FilmRun& run : runs) run.res.chunkRecords = scatteredChunk;
        liveChunk.store(scatteredChunk, std::memory_order_relaxed);
      }
      if (!several) {
        if (first.HoldsIncoming())
          std::swap(splatting, chunk);  // splatted from there during the next call
        else if (splatting.samples.capacity() > 0)
          splatting = SampleChunk();  // copied lists: the third buffer is not needed
      }
      std::swap(chunk, next);
      more = nextMore;
    }
    for (FilmRun& run : runs) run.sched->Process(nullptr);
    progress.Done();
  }
  const auto t2 = Clock::now();
  std::vector<ReconstructResult> out;
  for (FilmRun& run : runs) {
    const ReconstructOptions& o = *run.opts;
    ReconstructResult& res = run.res;
    const auto d0 = Clock::now();
    run.sched->ReleaseBuffers();
    Film& film = *res.film;
    if (!o.partial && o.streamImage && o.aovs.empty()) {
      // The counts the image's metadata needs, from a first pass over the
      // film in bands (the writer develops the bands again as it writes).
      const Bounds2i& b = res.croppedPixelBounds;
      const int bandRows = BandRows(b.Width(), b.Height());
      std::vector<float> band(size_t(b.Width()) * 3 * size_t(bandRows));
      res.develop = DevelopStats{};
      for (int y0 = b.pMin.y; y0 < b.pMax.y; y0 += bandRows) {
        const int y1 = std::min(b.pMax.y, y0 + bandRows);
        DevelopRows(film, DevelopOptions{o.splatScale, o.scale, res.threads}, y0, y1, band.data(), &res.develop);
        ScanNonfinite(band.data(), size_t(y1 - y0) * size_t(b.Width()), b, y0, false, res.nonfinite);
      }
      CheckNonfinite(res.nonfinite, o.nonfinite, o.output);
    } else if (!o.partial) {
      res.image = Develop(film, DevelopOptions{o.splatScale, o.scale, res.threads}, &res.develop);
      res.nonfinite = ApplyNonfinitePolicy(res.image, o.nonfinite, o.output);
      for (const std::string& a : o.aovs) res.aovs.push_back({a, AovChannel(film, a)});
    }
    const auto d1 = Clock::now();
    res.stats = run.sched->Stats();
    res.read = src->Stats();
    res.timings.setup = Seconds(t0, t1);
    res.timings.read = readSeconds;
    res.timings.splat = Seconds(t1, t2);
    res.timings.develop = Seconds(d0, d1);
    res.timings.total = Seconds(t0, t2) + res.timings.develop;
    run.sched.reset();
    if (!o.partial && !(o.streamImage && o.aovs.empty())) res.film.reset();  // the image holds it all
    out.push_back(std::move(res));
  }
  return out;
}

void CheckCrop(const Header& dump, const std::array<float, 4>& crop) {
  Header h = dump;
  h.cropWindow = crop;
  try {
    ValidateHeader(h, "--crop", true);
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
}

void ValidateOptions(const ReconstructOptions& o) {
  if (o.inputs.empty() && !o.source) throw UsageError("no input dump given");
  if (o.tableSize < 0 || o.tableSize > 65536) throw UsageError("--filter-table: expected 1..65536 or 'exact'");
  ValidateFilterTable(o.filter, o.tableSize);
  if (o.crop) {
    const auto& c = *o.crop;
    for (float v : c)
      if (!(v >= 0.f && v <= 1.f)) throw UsageError("--crop: crop window values must be in [0, 1]");
    if (!(c[0] < c[1]) || !(c[2] < c[3]))
      throw UsageError("--crop: crop window is inverted or empty, expected x0 < x1 and y0 < y1");
  }
  if (!(o.maxSampleLuminance > 0)) throw UsageError("--max-sample-luminance must be > 0 (inf: no clamp)");
  if (!std::isfinite(o.splatScale)) throw UsageError("--splat-scale must be finite");
  if (!std::isfinite(o.scale)) throw UsageError("--scale must be finite");
  if (!(o.lobeThreshold >= 0 && o.lobeThreshold < 1)) throw UsageError("--lobe-threshold must be in [0, 1)");
  if (o.invalid == InvalidPolicy::Keep) throw UsageError("--invalid keep is not a policy; NaN/Inf cannot be kept");
  if (o.memoryBytes < (1u << 20)) throw UsageError("--memory must be at least 1 MiB");
  if (o.threads < 0) throw UsageError("--threads must be >= 1");
  bool stats = o.partial;
  for (const std::string& a : o.aovs) {
    if (a != "weight" && a != "count" && a != "variance")
      throw UsageError("--aov: unknown channel \"" + a + "\", expected weight, count or variance");
    stats |= a == "count" || a == "variance";
  }
  if (o.floatAccumulation && stats)
    throw UsageError("--precision float is for comparisons with pbrt-v3; it does not combine with --partial or --aov count/variance");
  if (o.pbrtReplay) {
    if (o.floatAccumulation) throw UsageError("--precision is either float or pbrt-v3");
    if (o.partial || !o.aovs.empty())
      throw UsageError("--precision pbrt-v3 replays pbrt-v3's float film, which has no partial films or AOVs");
    if (o.tableSize != 16) throw UsageError("--precision pbrt-v3 uses pbrt-v3's 16-bin filter table (--filter-table 16)");
    if (o.lobes == LobePolicy::Positive)
      throw UsageError("--precision pbrt-v3 keeps pbrt-v3's values; --negative-lobes positive does not apply");
  }
  if (!o.output.empty()) {
    const ImageFormat fmt = OutputFormat(o.output, o.format);
    if (o.partial) {
      if (fmt != ImageFormat::EXR) throw UsageError("--partial writes an EXR, not " + o.output);
      if (o.half || !o.aovs.empty())
        throw UsageError("--partial keeps every accumulator in full precision; --half and --aov do not apply");
    }
    ValidateWriteOptions(fmt, WriteOptionsFor(o, 1), o.aovs.size());
  }
}

WriteOptions WriteOptionsFor(const ReconstructOptions& o, int threads) {
  WriteOptions wo;
  wo.half = o.half;
  wo.threads = threads;
  wo.exrCompression = o.exrCompression;
  wo.output.fsync = o.fsync;
  return wo;
}

// Counts the non-finite pixels of rows starting at image row y0 (and zeroes
// them when `zero`), in row order, so the first one is the first in the image.
static void ScanNonfinite(float* rgb, size_t pixels, const Bounds2i& dw, int y0, bool zero, NonfiniteStats& st) {
  const int w = std::max(1, dw.Width());
  for (size_t p = 0; p < pixels; ++p) {
    float* v = rgb + p * 3;
    const bool nan = std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2]);
    const bool inf = !nan && (std::isinf(v[0]) || std::isinf(v[1]) || std::isinf(v[2]));
    if (!nan && !inf) continue;
    if (st.nan + st.inf == 0) st.first = {dw.pMin.x + int(p % size_t(w)), y0 + int(p / size_t(w))};
    (nan ? st.nan : st.inf) += 1;
    if (zero) v[0] = v[1] = v[2] = 0.f;
  }
}

NonfiniteStats ApplyNonfinitePolicy(Image& img, NonfinitePolicy policy, const std::string& output) {
  NonfiniteStats st;
  ScanNonfinite(img.rgb.data(), img.rgb.size() / 3, img.dataWindow, img.dataWindow.pMin.y,
                policy == NonfinitePolicy::Zero, st);
  CheckNonfinite(st, policy, output);
  return st;
}

static void CheckNonfinite(NonfiniteStats& st, NonfinitePolicy policy, const std::string& output) {
  if (policy == NonfinitePolicy::Error && st.nan + st.inf)
    throw InputError("output " + output + ": " + std::to_string(st.nan + st.inf) + " pixel" +
                     (st.nan + st.inf == 1 ? "" : "s") + " would be non-finite (NaN " + std::to_string(st.nan) +
                     ", Inf " + std::to_string(st.inf) + "; first at (" + std::to_string(st.first.x) + ", " +
                     std::to_string(st.first.y) + ")) and --nonfinite error is set; --nonfinite keep writes them, zero writes 0");
  st.zeroed = policy == NonfinitePolicy::Zero;
}

void AddNonfiniteMetadata(Metadata& md, const NonfiniteStats& st) {
  md.strings.push_back({"nonfinite_nan_pixels", std::to_string(st.nan)});
  md.strings.push_back({"nonfinite_inf_pixels", std::to_string(st.inf)});
}

std::string NonfiniteWarning(const NonfiniteStats& st, const std::string& policy) {
  const uint64_t n = st.nan + st.inf;
  return std::to_string(n) + " output pixel" + (n == 1 ? " is" : "s are") + " non-finite although every sample was " +
         "finite (overflow): NaN " + std::to_string(st.nan) + ", Inf " + std::to_string(st.inf) + ", first at (" +
         std::to_string(st.first.x) + ", " + std::to_string(st.first.y) + "); " +
         (st.zeroed ? "written as 0 (--nonfinite zero)" : "written as they are (--nonfinite " + policy + ")");
}

const char* NonfinitePolicyName(NonfinitePolicy p) {
  return p == NonfinitePolicy::Zero ? "zero" : p == NonfinitePolicy::Error ? "error" : "keep";
}

namespace {

// Sample and splat counts of binary dumps on regular files, from their block
// headers alone (one pread per block); nullopt when some input is not one.
std::optional<std::pair<uint64_t, uint64_t>> ScanCountsOf(const std::vector<std::string>& inputs) {
  uint64_t samples = 0, splats = 0;
  for (const std::string& p : inputs) {
    struct stat ps {};
    if (p == "-" || ::stat(p.c_str(), &ps) != 0 || !S_ISREG(ps.st_mode)) return std::nullopt;  // never open a FIFO twice
    const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return std::nullopt;
    struct stat st {};
    unsigned char h[48];
    bool ok = fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && ::pread(fd, h, 48, 0) == 48 &&
              std::memcmp(h, "PBRTSMP\0", 8) == 0;
    uint32_t headerBytes = 0;
    if (ok) std::memcpy(&headerBytes, h + 12, 4);
    uint64_t off = headerBytes;
    for (int blocks = 0; ok && off + 8 <= uint64_t(st.st_size); ++blocks) {
      uint32_t b[2];
      if (::pread(fd, b, 8, off_t(off)) != 8 || blocks > (1 << 22)) {
        ok = false;
        break;
      }
      (b[0] == 2 ? splats : samples) += b[1];
      off += 8 + uint64_t(b[1]) * sizeof(Record);
    }
    ::close(fd);
    if (!ok) return std::nullopt;
  }
  return std::make_pair(samples, splats);
}

}  // namespace

DumpCounts ScanCounts(const std::vector<std::string>& inputs) {
  DumpCounts c;
  if (auto k = ScanCountsOf(inputs)) {
    c.known = true;
    c.samples = k->first;
    c.splats = k->second;
  }
  return c;
}

MemoryEstimate EstimateMemory(const ReconstructOptions& o, const Header& h, const std::array<float, 4>& crop,
                              const DumpCounts& counts) {
  MemoryEstimate e;
  e.baseline = CurrentRssBytes();
  const Bounds2i cpb = CroppedPixelBounds(h.fullResolution, crop);
  const uint64_t px = uint64_t(std::max(0, cpb.Width())) * uint64_t(std::max(0, cpb.Height()));
  // The film's planes as Film allocates them (tile padding included).
  bool negative = false;
  const FilterTable t = FilterTable::Make(o.filter, o.tableSize == 0 ? 64 : o.tableSize);
  for (const auto* axis : {&t.tx, &t.ty})
    for (float v : *axis) negative |= v < 0;
  negative |= o.tableSize == 0 && (o.filter.kind == FilterKind::Mitchell || o.filter.kind == FilterKind::Sinc);
  bool stats = o.partial;
  for (auto& a : o.aovs) stats |= a == "count" || a == "variance";
  const int planes = 4 + (!negative ? 0 : o.lobes == LobePolicy::Positive ? 4 : 1) + (stats ? 4 : 0);
  e.Add("film", Film::RequiredBytes(cpb, planes));
  if (!counts.known || counts.splats) e.Add("splats", px * 3 * sizeof(double));
  // Records in flight: the chunks (three buffers), tile codes and lists.
  // Up to three chunk buffers of 24-byte records (one read, one classified,
  // one splatted), with 4 + ~5 bytes per record of tile codes and lists.
  const uint64_t perRecord = 3 * sizeof(Record) + 4 + 5;
  uint64_t chunk = o.chunkRecords ? o.chunkRecords : std::min<uint64_t>(o.memoryBytes / perRecord, 1u << 18);
  uint64_t buffers = 3;
  if (counts.known) {
    const uint64_t total = counts.samples + counts.splats;
    buffers = std::min<uint64_t>(3, std::max<uint64_t>(1, (total + chunk - 1) / std::max<uint64_t>(chunk, 1)));
    chunk = std::min<uint64_t>(chunk, total);
  }
  const uint64_t chunks = chunk * (buffers * sizeof(Record) + 9);
  // The chunks are released before develop: the peak is the larger of the
  // splat phase (chunks) and the write phase (image and write buffers).
  uint64_t out = 0;
  if (o.partial) {
    out = px * (uint64_t(planes) + 3) * 2 * sizeof(float);  // hi/lo float pairs of every plane
  } else if (o.streamImage && o.aovs.empty() && !o.output.empty() &&
             (OutputFormat(o.output, o.format) == ImageFormat::EXR || OutputFormat(o.output, o.format) == ImageFormat::PFM)) {
    const Bounds2i cb = CroppedPixelBounds(h.fullResolution, crop);
    // the band of the stats pass and the writer's band (+ its half copy)
    out = uint64_t(cb.Width()) * uint64_t(BandRows(cb.Width(), cb.Height())) * 3 * (2 * sizeof(float) + 2);
  } else {
    out = px * 3 * sizeof(float) + px * o.aovs.size() * sizeof(float);
    if (!o.output.empty()) {
      const ImageFormat fmt = OutputFormat(o.output, o.format);
      const uint64_t nch = 3 + ((fmt == ImageFormat::EXR || fmt == ImageFormat::TIFF) ? o.aovs.size() : 0);
      if (fmt == ImageFormat::PNG)
        out += px * 3;
      else if (fmt != ImageFormat::PFM && !(fmt == ImageFormat::EXR && nch == 3 && !o.half))
        out += px * nch * sizeof(float) + (o.half ? px * nch * 2 : 0);
    }
  }
  if (chunks >= out)
    e.Add("chunks", chunks);
  else
    e.Add(o.partial ? "partial film buffer" : "image and write buffers", out);
  return e;
}

static std::vector<ReconstructResult> DryRunFilms(const std::vector<ReconstructOptions>& films) {
  for (const ReconstructOptions& f : films) ValidateOptions(f);
  const ReconstructOptions& opts = films[0];
  ReaderOptions ro;
  ro.allowTruncated = opts.allowTruncated;
  auto src = opts.source ? opts.source(ro) : OpenDumps(opts.inputs, ro);
  std::vector<ReconstructResult> rs(films.size());
  std::vector<ReconstructResult*> results;
  for (ReconstructResult& r : rs) results.push_back(&r);
  ResolveFilms(films, *src, results);
  for (size_t k = 0; k < films.size(); ++k) {
    ReconstructResult& res = rs[k];
    res.threads = films[k].threads > 0 ? films[k].threads : HardwareThreads();
    res.sampleBounds = SampleBounds(res.croppedPixelBounds, films[k].filter.radius);
    res.dryRun = true;
    res.kernel = KernelIsaName(films[k].engine.kernel);
  }
  return rs;
}

ReconstructResult DryRun(const ReconstructOptions& opts) { return std::move(DryRunFilms({opts})[0]); }

ReconstructResult RunReconstruct(const ReconstructOptions& opts) { return std::move(RunReconstructFilms({opts})[0]); }

std::vector<ReconstructResult> RunReconstructFilms(const std::vector<ReconstructOptions>& filmsIn) {
  if (filmsIn.empty()) throw UsageError("no film to reconstruct");
  // Images without AOVs are developed band by band into their writer.
  std::vector<ReconstructOptions> films = filmsIn;
  const ReconstructOptions& opts = films[0];  // inputs, stats file, dry run, fsync: shared
  std::vector<NamedPath> outputs;
  for (const ReconstructOptions& f : films) {
    if (f.output.empty() && !opts.dryRun) throw UsageError("no output given (-o OUT)");
    if (!opts.dryRun) outputs.push_back({"output", f.output});
  }
  if (!opts.statsJson.empty()) outputs.push_back({"--stats-json", opts.statsJson});
  CheckOutputPaths(opts.inputs, outputs);
  for (ReconstructOptions& f : films) {
    ValidateOptions(f);
    const bool banded = !f.output.empty() && (OutputFormat(f.output, f.format) == ImageFormat::EXR ||
                                              OutputFormat(f.output, f.format) == ImageFormat::PFM);
    f.streamImage = banded && !f.partial && f.aovs.empty() && !f.pbrtReplay;
  }
  // Every output file is opened now: an unwritable place fails before the work,
  // and a signal during the work removes them.
  const OutputOptions oo{opts.fsync};
  std::vector<std::unique_ptr<OutputFile>> images;
  std::optional<OutputFile> stats;
  if (!opts.dryRun)
    for (const ReconstructOptions& f : films) images.push_back(std::make_unique<OutputFile>(f.output, oo));
  if (!opts.statsJson.empty()) stats.emplace(opts.statsJson, oo);
  // One document: the film's own, or {"schema", "version", "films": [one per film]}.
  auto statsDocument = [&](const std::vector<ReconstructResult>& rs) {
    if (rs.size() == 1) return StatsJson(rs[0], films[0]);
    nlohmann::json all = {{"schema", "pbrtfilm-stats/1"}, {"version", PBRTFILM_VERSION}, {"inputs", opts.inputs}};
    all["films"] = nlohmann::json::array();
    for (size_t k = 0; k < rs.size(); ++k) all["films"].push_back(nlohmann::json::parse(StatsJson(rs[k], films[k])));
    return all.dump(2) + "\n";
  };
  if (opts.dryRun) {
    const std::vector<ReconstructResult> rs = DryRunFilms(films);
    if (stats) {
      stats->Write(statsDocument(rs));
      stats->Commit();
    }
    return rs;
  }
  std::vector<ReconstructResult> rs = ReconstructFilms(films);
  for (size_t k = 0; k < rs.size(); ++k) {
    const ReconstructOptions& f = films[k];
    ReconstructResult& res = rs[k];
    const auto t1 = Clock::now();
    const WriteOptions wo = WriteOptionsFor(f, res.threads);
    if (f.partial) {
      WritePartial(*images[k], *res.film, MakeMetadata(res, f), wo);
    } else if (f.streamImage && res.film) {
      const Film& film = *res.film;
      const DevelopOptions dopts{f.splatScale, f.scale, res.threads};
      const Bounds2i dw = res.croppedPixelBounds;
      const bool zero = f.nonfinite == NonfinitePolicy::Zero;
      NonfiniteStats again;
      res.write = WriteImageRows(
          *images[k], OutputFormat(f.output, f.format), res.header.fullResolution, dw,
          [&](int y0, int y1, float* rgb) {
            DevelopRows(film, dopts, y0, y1, rgb, nullptr);
            ScanNonfinite(rgb, size_t(y1 - y0) * size_t(dw.Width()), dw, y0, zero, again);
          },
          wo, MakeMetadata(res, f));
    } else {
      res.write = WriteImage(*images[k], OutputFormat(f.output, f.format), res.image, wo, MakeMetadata(res, f), res.aovs);
    }
    res.timings.write = Seconds(t1, Clock::now());
    res.timings.total += res.timings.write;
    res.peakRssBytes = PeakRssBytes();
  }
  if (stats) stats->Write(statsDocument(rs));
  // A stream (stdout) first: if it fails, no image appears either.
  if (stats && stats->InPlace()) stats->Commit();
  for (auto& img : images) img->Commit();
  if (stats) stats->Commit();
  return rs;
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
        {"precision", o.pbrtReplay ? "pbrt-v3" : o.floatAccumulation ? "float" : "double"},
        {"lobe_threshold", o.lobeThreshold},
        {"aov", o.aovs},
        {"threads", r.threads},
        {"chunk_records", r.chunkRecords},
        {"kernel", r.kernel},
        {"half", o.half},
        {"exr_compression", o.exrCompression.empty() ? std::string("none") : o.exrCompression},
        {"nonfinite", NonfinitePolicyName(o.nonfinite)},
        {"fsync", o.fsync},
        {"dry_run", o.dryRun},
        {"scene", o.sceneFile.empty() ? json(nullptr) : json({{"file", o.sceneFile}, {"settings", o.sceneSettings}})}}},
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
        {"samples_out_of_reach", r.stats.sampleInvalid.OutOfReach()},
        {"splats_outside_crop", r.stats.splatsOutside},
        {"zero_weight_pixels", r.develop.zeroWeightPixels},
        {"negative_weight_pixels", r.develop.negativeWeightPixels},
        {"fragile_pixels", r.develop.fragilePixels},
        {"fragile_repaired", r.develop.fragileRepaired},
        {"fragile_unresolved", r.develop.fragileUnresolved},
        {"truncated_records_lost", r.read.truncatedRecordsLost},
        {"blocks", r.read.blocks},
        {"half_overflow", r.write.halfOverflow},
        {"nan_written_as_zero", r.write.nanWritten},
        {"nonfinite_nan_pixels", r.nonfinite.nan},
        {"nonfinite_inf_pixels", r.nonfinite.inf}}},
      {"timings_s",
       {{"setup", r.timings.setup},
        {"read", r.timings.read},
        {"bin", r.stats.binSeconds},
        {"splat", r.stats.accumulateSeconds},
        {"splats", r.stats.splatsSeconds},
        {"develop", r.timings.develop},
        {"write", r.timings.write},
        {"total", r.timings.total}}},
      {"throughput",
       {{"bytes_read", r.read.bytes},
        {"records_per_second", double(r.stats.samples + r.stats.splats) / busy},
        {"megabytes_per_second", double(r.read.bytes) / 1e6 / busy}}},
      {"memory", {{"peak_rss_bytes", r.peakRssBytes}, {"film_bytes", r.filmBytes},
                  {"chunk_bytes", uint64_t(r.chunkRecords) * sizeof(Record)},
                  {"estimated_peak_bytes", r.estimate.Total()}}},
      {"warnings", r.read.warnings}};
  return j.dump(2) + "\n";
}

static std::string InvalidSummary(const char* what, const InvalidStats& s) {
  std::ostringstream o;
  o << s.Total() << " invalid " << what << ":";
  for (int c = 0; c < kInvalidOutside; ++c) {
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
  if (r.nonfinite.nan + r.nonfinite.inf)
    lines.push_back("warning: " + NonfiniteWarning(r.nonfinite, NonfinitePolicyName(o.nonfinite)));
  if (r.write.nanWritten)
    lines.push_back("warning: " + std::to_string(r.write.nanWritten) + " NaN values written as 0");
  if (r.dryRun) {
    std::ostringstream d;
    d << "dry run: " << r.header.fullResolution.x << " x " << r.header.fullResolution.y << ", "
      << ColorSpaceName(r.header.color) << ", crop [" << r.settings.crop[0] << " " << r.settings.crop[1] << " "
      << r.settings.crop[2] << " " << r.settings.crop[3] << "] -> pixels x [" << r.croppedPixelBounds.pMin.x << ", "
      << r.croppedPixelBounds.pMax.x << ") y [" << r.croppedPixelBounds.pMin.y << ", " << r.croppedPixelBounds.pMax.y
      << "), sample bounds x [" << r.sampleBounds.pMin.x << ", " << r.sampleBounds.pMax.x << ") y ["
      << r.sampleBounds.pMin.y << ", " << r.sampleBounds.pMax.y << "); " << FilterName(o.filter.kind) << " radius "
      << o.filter.radius.x << " x " << o.filter.radius.y << ", table "
      << (o.tableSize ? std::to_string(o.tableSize) : std::string("exact")) << ", " << r.threads << " threads";
    lines.push_back(d.str());
    if (!o.sceneFile.empty()) {
      std::string l = "dry run: settings from " + o.sceneFile + ":";
      for (size_t i = 0; i < o.sceneSettings.size(); ++i) l += (i ? "; " : " ") + o.sceneSettings[i];
      lines.push_back(l);
    }
    lines.push_back("dry run: estimated peak memory " + FormatBytes(r.estimate.Total()) + " (process " +
                    FormatBytes(r.estimate.baseline) + " + " + r.estimate.Describe() + "); this process may use " +
                    FormatBytes(ProcessMemoryLimit().bytes) + "; nothing written");
    return lines;
  }
  if (!o.sceneFile.empty()) {
    std::string l = "settings from " + o.sceneFile + ":";
    for (size_t i = 0; i < o.sceneSettings.size(); ++i) l += (i ? "; " : " ") + o.sceneSettings[i];
    lines.push_back(l);
  }
  std::ostringstream s;
  s << r.stats.samples << " camera sample" << (r.stats.samples == 1 ? "" : "s");
  if (r.stats.sampleInvalid.OutOfReach())
    s << " (" << r.stats.sampleInvalid.OutOfReach() << " out of reach of this filter and crop)";
  s << ", " << r.stats.splats << " splat" << (r.stats.splats == 1 ? "" : "s") << " -> " << o.output << " ("
    << (o.partial ? "partial film " : "") << r.croppedPixelBounds.Width() << " x " << r.croppedPixelBounds.Height()
    << " of " << r.header.fullResolution.x << " x "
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
  md.strings.push_back({"precision", o.pbrtReplay ? "pbrt-v3" : o.floatAccumulation ? "float" : "double"});
  md.strings.push_back({"invalid_policy", InvalidPolicyName(o.invalid)});
  md.strings.push_back({"negative_policy", InvalidPolicyName(o.negative)});
  md.strings.push_back({"samples", std::to_string(r.stats.samples)});
  md.strings.push_back({"splats", std::to_string(r.stats.splats)});
  md.strings.push_back({"rejected_samples", std::to_string(r.stats.sampleInvalid.Total())});
  md.strings.push_back({"rejected_splats", std::to_string(r.stats.splatInvalid.Total())});
  for (int c = 0; c < kInvalidOutside; ++c)
    md.strings.push_back({std::string("invalid_") + InvalidClassName(c),
                          std::to_string(r.stats.sampleInvalid.count[c] + r.stats.splatInvalid.count[c])});
  md.strings.push_back({"out_of_reach_samples", std::to_string(r.stats.sampleInvalid.OutOfReach())});
  md.strings.push_back({"zero_weight_pixels", std::to_string(r.develop.zeroWeightPixels)});
  md.strings.push_back({"negative_weight_pixels", std::to_string(r.develop.negativeWeightPixels)});
  md.strings.push_back({"fragile_pixels", std::to_string(r.develop.fragilePixels)});
  md.strings.push_back({"negative_lobes_policy", LobePolicyName(o.lobes)});
  md.strings.push_back({"nonfinite_policy", NonfinitePolicyName(o.nonfinite)});
  md.floats.push_back({"lobe_threshold", float(o.lobeThreshold)});
  if (!o.sceneFile.empty()) {
    md.strings.push_back({"scene", o.sceneFile});
    std::string all;
    for (size_t i = 0; i < o.sceneSettings.size(); ++i) all += (i ? "; " : "") + o.sceneSettings[i];
    md.strings.push_back({"scene_settings", all});
  }
  if (o.partial) {
    std::vector<SourceComponent> comps;
    for (size_t i = 0; i < r.inputs.size(); ++i)
      comps.push_back({r.inputs[i].name, r.inputs[i].bytes, r.inputRecords[i], r.inputHashes[i],
                       r.croppedPixelBounds, r.inputs[i].split});
    md.strings.push_back({"provenance", ProvenanceJson(comps)});
  }
  AddNonfiniteMetadata(md, r.nonfinite);
  std::ostringstream crop;
  crop << r.settings.crop[0] << " " << r.settings.crop[1] << " " << r.settings.crop[2] << " " << r.settings.crop[3];
  md.strings.push_back({"crop_window", crop.str()});
  return md;
}

}  // namespace pbrtfilm
