#include "pipeline/reconstruct.h"
#include "base/clock.h"
#include "pipeline/report.h"
#include "pipeline/replay.h"

#include <sys/resource.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>


#include <cerrno>
#include <cmath>
#include <limits>
#include <cstring>

#include "dump/compress.h"
#include "base/errors.h"
#include "image/partial.h"
#include "pipeline/chunk_feed.h"
#include "pipeline/film_output.h"
#include "film/accumulate_kernel.h"
#include "film/engine_options.h"
#include "filter/footprint.h"
#include "pipeline/sample_select.h"

namespace pbrtfilm {


int HardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

uint64_t PeakRssBytes() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return uint64_t(ru.ru_maxrss) * 1024;
}



// Whether to count the tiles the dump reaches (ReachedTiles, one read of the
// dumps) for a memory estimate: a film untouched is free (faulted in on first
// touch), so a sparse dump needs far less than its film. Worth a read in a
// dry run whose films take over 256 MiB whole, and in a run whose estimate
// exceeds what the process may use, unless that limit is RLIMIT_AS (which
// counts the films' mappings, touched or not).
static bool WorthCountingTiles(const ReconstructOptions& o, const MemoryEstimate& e, uint64_t filmBytes) {
  if (o.read.source) return false;
  if (o.report.dryRun && filmBytes > (uint64_t(256) << 20)) return true;
  const MemoryLimit lim = ProcessMemoryLimit();
  return e.Total() > lim.bytes && !lim.addressSpace;
}

// The frame from the dump's header and the options (crop), and the memory
// the whole run will hold, checked against what this process may use before
// the film is allocated. Shared by the run and the dry run. `counts`: the
// inputs' record counts (ScanCounts, read once for all the films).
static void ResolveFrame(const ReconstructOptions& opts, const SampleSource& src, ReconstructResult& res,
                         DumpCounts counts, bool checkMemory = true) {
  res.header = src.GetHeader();
  if (opts.report.sceneResolution && (opts.report.sceneResolution->x != res.header.fullResolution.x ||
                               opts.report.sceneResolution->y != res.header.fullResolution.y))
    throw InputError(opts.report.sceneFile + ": the scene's Film resolution " + std::to_string(opts.report.sceneResolution->x) +
                     " x " + std::to_string(opts.report.sceneResolution->y) + " differs from the dump's " +
                     std::to_string(res.header.fullResolution.x) + " x " + std::to_string(res.header.fullResolution.y) +
                     " (" + src.Name() + "): not the scene this dump was rendered from");
  res.settings.header = res.header;
  res.settings.crop = opts.film.crop ? *opts.film.crop : res.header.cropWindow;
  if (opts.film.crop) CheckCrop(res.header, *opts.film.crop);
  res.settings.filter = opts.film.filter;
  FilmSettings& fs = res.settings;
  fs.tableSize = opts.film.tableSize;
  fs.maxSampleLuminance = opts.film.maxSampleLuminance;
  fs.invalid = opts.film.invalid;
  fs.negative = opts.film.negative;
  fs.lobes = opts.film.lobes;
  fs.lobeThreshold = opts.film.lobeThreshold;
  for (const std::string& a : opts.develop.aovs) fs.stats |= a == "count" || a == "variance";
  fs.stats |= opts.write.partial;
  fs.floatAccumulation = opts.film.floatAccumulation;
  res.croppedPixelBounds = CroppedPixelBounds(res.header.fullResolution, res.settings.crop);
  res.estimate = EstimateMemory(opts, res.header, res.settings.crop, counts);
  if (!checkMemory) return;  // several films: ResolveFilms
  if (WorthCountingTiles(opts, res.estimate, res.estimate.Part("film"))) {
    counts.reachedTiles = ReachedTiles(opts.read, res.croppedPixelBounds, opts.film.filter.radius);
    if (counts.reachedTiles) res.estimate = EstimateMemory(opts, res.header, res.settings.crop, counts);
  }
  CheckMemory(res.estimate, src.Name() + ": the run",
              "a crop (--crop), a smaller --memory, or shards reconstructed apart and merged (split, merge) need less");
}

// --precision pbrt-v3: pbrt-v3's float film replayed (replay.h).
static ReconstructResult ReplayRun(const ReconstructOptions& opts, SampleSource& src, ReconstructResult& res,
                                   Clock::time_point t0) {
  ReplayOptions ro;
  ro.film = res.settings;
  ro.splatScale = res.developSplatScale;
  ro.scale = opts.develop.scale;
  ro.threads = res.threads;
  res.sampleBounds = SampleBounds(res.croppedPixelBounds, opts.film.filter.radius);
  res.kernel = "pbrt-v3 replay";
  res.inputs = src.Inputs();
  const auto t1 = Clock::now();
  ReplayResult rr = ReplayPbrtV3(src, ro, 0, &res.inputs);
  const auto t2 = Clock::now();
  res.image = std::move(rr.image);
  res.stats = rr.stats;
  res.develop = rr.develop;
  res.nonfinite = ApplyNonfinitePolicy(res.image, opts.develop.nonfinite, opts.write.output);
  if (res.reference) res.error = ImageError(res.image, *res.reference, opts.report.reference, opts.report.verdict.rules);
  res.read = src.Stats();
  res.timings.setup = Seconds(t0, t1);
  res.timings.accumulate = Seconds(t1, t2);
  res.timings.total = Seconds(t0, Clock::now());
  return std::move(res);
}

ReconstructResult Reconstruct(const ReconstructOptions& opts) { return std::move(ReconstructFilms({opts})[0]); }

// Every film's frame from the one source (its headers are read once: stdin
// or a FIFO cannot be read twice), and the memory they need together checked
// (one film: ResolveFrame's own check).
static void ResolveFilms(const std::vector<ReconstructOptions>& films, const SampleSource& src,
                         const std::vector<ReconstructResult*>& results) {
  DumpCounts counts = films[0].read.source ? DumpCounts{} : ScanCounts(films[0].read.inputs);
  if (films.size() == 1) return ResolveFrame(films[0], src, *results[0], counts);
  for (size_t k = 0; k < films.size(); ++k) ResolveFrame(films[k], src, *results[k], counts, false);
  // The films' accumulators and splat sums, plus once what they share: the
  // chunks in flight (or the image being written: one film at a time) and
  // the reference image.
  auto combine = [&] {
    MemoryEstimate all;
    uint64_t shared = 0, reference = 0;
    std::string sharedName;
    for (size_t k = 0; k < films.size(); ++k) {
      const MemoryEstimate& e = results[k]->estimate;
      all.baseline = e.baseline;
      for (const auto& [name, bytes] : e.parts) {
        if (name.rfind("film", 0) == 0 || name == "splats") {
          all.Add(FilterName(films[k].film.filter.kind) + std::string(" ") + name, bytes);
        } else if (name == "reference") {
          reference = bytes;
        } else if (bytes > shared) {
          shared = bytes;
          sharedName = name;
        }
      }
    }
    if (reference) all.Add("reference", reference);
    if (shared) all.Add(sharedName, shared);
    return all;
  };
  MemoryEstimate all = combine();
  uint64_t filmBytes = 0;
  for (size_t k = 0; k < films.size(); ++k) filmBytes += results[k]->estimate.Part("film");
  if (WorthCountingTiles(films[0], all, filmBytes)) {
    // one read, with the widest footprint of the films (a bound for each)
    Point2f widest{0.f, 0.f};
    for (const ReconstructOptions& f : films) {
      widest.x = std::max(widest.x, f.film.filter.radius.x);
      widest.y = std::max(widest.y, f.film.filter.radius.y);
    }
    counts.reachedTiles = ReachedTiles(films[0].read, results[0]->croppedPixelBounds, widest);
    if (counts.reachedTiles) {
      for (size_t k = 0; k < films.size(); ++k)
        results[k]->estimate = EstimateMemory(films[k], results[k]->header, results[k]->settings.crop, counts);
      all = combine();
    }
  }
  CheckMemory(all, src.Name() + ": the " + std::to_string(films.size()) + " films",
              "fewer films per run, a crop (--crop) or a smaller --memory need less");
  for (size_t k = 0; k < films.size(); ++k) results[k]->estimate = all;  // what --dry-run and the stats report
}

// One film of a run: its options and result (settings, film, counts).
struct FilmRun {
  const ReconstructOptions* opts = nullptr;
  ReconstructResult res;
};

// Every film's frame, memory check and accumulators.
static std::vector<FilmRun> PrepareRuns(const std::vector<ReconstructOptions>& films, const SampleSource& src,
                                        const ChunkFeed& feed) {
  std::vector<FilmRun> runs(films.size());
  std::vector<ReconstructResult*> results;
  for (size_t k = 0; k < films.size(); ++k) {
    runs[k].opts = &films[k];
    runs[k].res.threads = films[0].read.threads > 0 ? films[0].read.threads : HardwareThreads();
    runs[k].res.chunkRecords = feed.ChunkRecords();
    runs[k].res.inputs = src.Inputs();
    results.push_back(&runs[k].res);
  }
  ResolveFilms(films, src, results);
  if (films[0].film.pbrtReplay) {  // pbrt-v3's float film instead (ReplayRun)
    if (films.size() > 1) throw UsageError("--precision pbrt-v3 reconstructs one film per run");
    return runs;
  }
  for (FilmRun& run : runs) {
    ReconstructResult& res = run.res;
    res.film = std::make_shared<Film>(res.settings);
    res.filmBytes = Film::RequiredBytes(res.croppedPixelBounds, res.film->Planes());
    res.sampleBounds = res.film->GetSampleBounds();
    res.kernel = KernelIsaName(run.opts->engine.kernel);
    res.inputHashes.assign(res.inputs.size(), 0);
    res.inputRecords.assign(res.inputs.size(), 0);
  }
  return runs;
}

// The error estimate from a film's half buffers (none with fewer than two
// camera samples in every pixel: a half is then empty).
ErrorEstimate HalfEstimate(const ReconstructResult& res, const Image& img) {
  if (res.halves.size() != 2) return {};
  const uint32_t kept = res.spp.limit ? std::min(res.spp.limit, res.spp.maxSamplesPerPixel) : res.spp.maxSamplesPerPixel;
  if (kept < 2) {
    ErrorEstimate e;
    e.unavailable = "no pixel has two camera samples: half 1 is empty";
    return e;
  }
  return EstimateFromHalves(img, &res.halves, &res.halfWeights);
}

// A film after the last chunk: its counts and timings, and (unless the caller
// develops it into its writer, OutputSettings::deferDevelop) its image.
static ReconstructResult FinishRun(FilmRun& run, const SchedulerStats& stats, const SampleSource& src,
                                   const ChunkFeed& feed, Clock::time_point t0, Clock::time_point t1,
                                   Clock::time_point t2) {
  const ReconstructOptions& o = *run.opts;
  ReconstructResult& res = run.res;
  res.stats = stats;
  res.read = src.Stats();
  res.chunkRecords = feed.ChunkRecords();
  res.timings.setup = Seconds(t0, t1);
  res.timings.read = feed.ReadSeconds();
  res.timings.accumulate = Seconds(t1, t2);
  const auto d0 = Clock::now();
  if (!o.write.partial && !o.write.deferDevelop) {
    res.image = Develop(*res.film, DevelopOptions{res.developSplatScale, o.develop.scale, res.threads}, &res.develop);
    res.nonfinite = ApplyNonfinitePolicy(res.image, o.develop.nonfinite, o.write.output);
    const std::vector<Image>* halves = res.halves.empty() ? nullptr : &res.halves;
    for (const std::string& a : o.develop.aovs) AppendAovChannels(*res.film, a, halves, &res.halfWeights, res.aovs);
    if (res.reference) res.error = ImageError(res.image, *res.reference, o.report.reference, o.report.verdict.rules);
    if (halves) res.errorEstimate = HalfEstimate(res, res.image);
    res.halves.clear();  // the channels hold them
    res.halfWeights.clear();
    res.film.reset();  // the image holds it all
  }
  res.timings.develop = Seconds(d0, Clock::now());
  res.timings.total = Seconds(t0, t2) + res.timings.develop;
  res.peakRssBytes = PeakRssBytes();
  return std::move(res);
}

// --reference: read and checked against every film before the work; the
// seconds it took (not setup).
static Clock::duration AttachReference(const std::string& path, std::vector<FilmRun>& runs) {
  if (path.empty()) return {};
  const auto r0 = Clock::now();
  auto ref = std::make_shared<const Image>(ReadReferenceImage(path, runs[0].res.header.fullResolution, &runs[0].res.croppedPixelBounds));
  for (FilmRun& run : runs) {
    ErrorAccumulator(*ref, path, run.res.header.fullResolution, run.res.croppedPixelBounds);
    run.res.reference = ref;
  }
  return Clock::now() - r0;
}

// What each input contributed (partial films' provenance).
static void AddProvenance(const SampleChunk& chunk, std::vector<FilmRun>& runs) {
  const uint64_t hash = ChunkHash(chunk);
  for (FilmRun& run : runs) {
    run.res.inputHashes[chunk.input] += hash;
    run.res.inputRecords[chunk.input] += chunk.Size();
  }
}

// What the records show against a filter that is only the built-in default
// (settings_resolve.h Findings): the extent of the finite camera samples, in
// one pass over pFilm (16 instructions a record: 9 % of the instructions of
// a default box run of 1M samples, callgrind; bench/NOTES.md). How many the filter does not reach, and
// the splats, the scheduler counts anyway.
static void GatherEvidence(const SampleChunk& chunk, std::vector<FilmRun>& runs) {
  constexpr float kMax = std::numeric_limits<float>::max();
  float lx = kMax, ly = kMax, hx = -kMax, hy = -kMax;
  // NaN compares false and changes nothing; an infinite pFilm (rare: an
  // invalid record) is left out by a second, checked pass over the chunk.
  for (const Record& r : chunk.samples) {
    lx = r.px < lx ? r.px : lx;
    ly = r.py < ly ? r.py : ly;
    hx = r.px > hx ? r.px : hx;
    hy = r.py > hy ? r.py : hy;
  }
  if (std::isinf(lx) || std::isinf(ly) || std::isinf(hx) || std::isinf(hy)) {
    lx = ly = kMax;
    hx = hy = -kMax;
    for (const Record& r : chunk.samples)
      if (std::isfinite(r.px) && std::isfinite(r.py)) {
        lx = std::min(lx, r.px), ly = std::min(ly, r.py);
        hx = std::max(hx, r.px), hy = std::max(hy, r.py);
      }
  }
  if (lx > hx) return;  // no finite sample
  for (FilmRun& run : runs) {
    if (!run.opts->report.GatherEvidence()) continue;
    run.res.evidence.Add(lx, ly);
    run.res.evidence.Add(hx, hy);
  }
}

// pbrt-v3's SamplerIntegrator::Render, for a dump: open, prepare the films,
// feed them every chunk, finish them.
std::vector<ReconstructResult> ReconstructFilms(const std::vector<ReconstructOptions>& films) {
  if (films.empty()) throw UsageError("no film to reconstruct");
  for (const ReconstructOptions& f : films) f.Validate();
  const ReconstructOptions& opts = films[0];  // inputs, reading, threads, memory: shared by the films
  for (const ReconstructOptions& f : films)
    if (f.film.sppLimit != opts.film.sppLimit || f.film.dumpSpp != opts.film.dumpSpp)
      throw UsageError("--spp: the films of one run read the same samples (one --spp for all)");
  auto t0 = Clock::now();
  ChunkFeed feed(opts.read);
  std::unique_ptr<SampleSource> src = feed.Open(opts.read);
  std::vector<FilmRun> runs = PrepareRuns(films, *src, feed);
  t0 += AttachReference(opts.report.reference, runs);
  // --spp and half buffers: each camera sample's index within its pixel (sample_select.h)
  const bool anyHalves = std::any_of(films.begin(), films.end(), [](auto& f) { return f.WantsHalves(); });
  SampleSelector* selector = nullptr;
  uint64_t dumpSpp = opts.film.dumpSpp;
  {
    const Header& h = src->GetHeader();
    if (!dumpSpp && h.settings && h.settings->samplesPerPixel && *h.settings->samplesPerPixel > 0)
      dumpSpp = uint64_t(*h.settings->samplesPerPixel);
  }
  // K >= N keeps every record: no pass at all unless the halves need the indices
  // (one input only: N is each dump's count, and several dumps of the same
  // pixels add up to more)
  const bool oneInput = src->Inputs().size() <= 1;
  const bool selecting = opts.film.sppLimit && !(oneInput && dumpSpp && opts.film.sppLimit >= dumpSpp);
  if (opts.film.sppLimit && !selecting)
    for (FilmRun& run : runs) run.res.spp.limit = opts.film.sppLimit, run.res.spp.dumpSpp = dumpSpp;
  if (selecting || anyHalves) {
    SelectOptions so;
    so.sppLimit = opts.film.sppLimit;
    so.halves = anyHalves;
    so.dumpSpp = dumpSpp;
    so.oneInput = oneInput;
    Bounds2i area = SampleBounds(runs[0].res.croppedPixelBounds, opts.film.filter.radius);
    for (size_t k = 1; k < runs.size(); ++k)
      area = Union(area, SampleBounds(runs[k].res.croppedPixelBounds, films[k].film.filter.radius));
    so.pixels = {{area.pMin.x - 2, area.pMin.y - 2}, {area.pMax.x + 2, area.pMax.y + 2}};
    auto sel = std::make_unique<SampleSelector>(std::move(src), so);
    selector = sel.get();
    src = std::move(sel);
    for (size_t k = 0; k < runs.size(); ++k) {
      ReconstructResult::Spp& sp = runs[k].res.spp;
      sp.limit = so.sppLimit;
      sp.dumpSpp = so.dumpSpp;
      sp.splatScaleFactor = selector->SplatScaleFactor();
    }
  }
  for (size_t k = 0; k < runs.size(); ++k)
    runs[k].res.developSplatScale = float(double(films[k].develop.splatScale) * runs[k].res.spp.splatScaleFactor);
  auto finishSelection = [&](ReconstructResult& res) {  // what the selection left out, once read
    if (!selector) return;
    const SelectStats& st = selector->Selection();
    res.spp.samplesLeftOut = st.samplesLeftOut;
    res.spp.splatsLeftOut = st.splatsLeftOut;
    res.spp.unindexed = st.unindexed;
    res.spp.maxSamplesPerPixel = st.maxIndex;
  };
  if (opts.film.pbrtReplay) {
    ReconstructResult r = ReplayRun(opts, *src, runs[0].res, t0);
    finishSelection(r);
    return {std::move(r)};
  }
  std::vector<Film*> accumulators;  // one scheduler for all: each chunk classified once
  for (FilmRun& run : runs) accumulators.push_back(run.res.film.get());
  // the half buffers: two more films per film that wants them, after the films
  std::vector<std::pair<size_t, std::array<std::shared_ptr<Film>, 2>>> halfFilms;
  for (size_t k = 0; k < runs.size(); ++k) {
    if (!films[k].WantsHalves()) continue;
    FilmSettings hs = runs[k].res.settings;
    hs.stats = false;
    halfFilms.push_back({k, {std::make_shared<Film>(hs), std::make_shared<Film>(hs)}});
    for (auto& h : halfFilms.back().second) accumulators.push_back(h.get());
  }
  auto sched = std::make_unique<TileScheduler>(accumulators, runs[0].res.threads, opts.engine);
  for (size_t i = 0; i < halfFilms.size(); ++i) {
    sched->SelectHalf(runs.size() + 2 * i, 0);
    sched->SelectHalf(runs.size() + 2 * i + 1, 1);
  }
  const auto t1 = Clock::now();
  const bool provenance = std::any_of(films.begin(), films.end(), [](auto& f) { return f.write.partial; });
  const bool evidence = std::any_of(films.begin(), films.end(), [](auto& f) { return f.report.GatherEvidence(); });
  feed.Run(*src, *sched, opts.report.progress, [&](const SampleChunk& chunk) {
    if (provenance) AddProvenance(chunk, runs);
    if (evidence) GatherEvidence(chunk, runs);
  });
  const auto t2 = Clock::now();
  std::vector<SchedulerStats> stats;
  for (size_t k = 0; k < runs.size(); ++k) stats.push_back(sched->Stats(k));
  sched.reset();  // its chunk buffers
  for (FilmRun& run : runs) finishSelection(run.res);
  for (auto& [k, hf] : halfFilms) {  // developed now: each half takes half of the (kept) splats, so twice their scale
    ReconstructResult& res = runs[k].res;
    for (auto& h : hf) {
      res.halves.push_back(Develop(*h, DevelopOptions{2 * res.developSplatScale, films[k].develop.scale, res.threads}));
      res.halfWeights.push_back(AovChannel(*h, "weight"));
      h.reset();
    }
  }
  std::vector<ReconstructResult> out;
  for (size_t k = 0; k < runs.size(); ++k) out.push_back(FinishRun(runs[k], stats[k], *src, feed, t0, t1, t2));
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
      if (b[0] == kPackedBlock) {  // a compressed record block: its sub-header has the kind and count
        uint32_t sub[3];
        if (b[1] < kPackedHeaderBytes || ::pread(fd, sub, 12, off_t(off + 8)) != 12 || (sub[1] != 1 && sub[1] != 2)) {
          ok = false;
          break;
        }
        (sub[1] == 2 ? splats : samples) += sub[2];
        off += 8 + uint64_t(b[1]);
        continue;
      }
      if (b[0] >= kFirstExtensionBlock) {  // version 2's extension blocks: b[1] payload bytes
        off += 8 + uint64_t(b[1]);
        continue;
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

std::optional<uint64_t> ReachedTiles(const ReadOptions& o, const Bounds2i& cpb, Point2f radius) {
  if (o.source || o.inputs.empty()) return std::nullopt;
  for (const std::string& p : o.inputs) {
    struct stat st {};
    if (p == "-" || ::stat(p.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  }
  ReaderOptions ro;
  ro.allowTruncated = o.allowTruncated;
  ro.chunkRecords = 1 << 16;
  const std::unique_ptr<SampleSource> src = OpenDumps(o.inputs, ro);
  const int tilesX = (cpb.Width() + kTileSize - 1) / kTileSize, tilesY = (cpb.Height() + kTileSize - 1) / kTileSize;
  std::vector<uint8_t> reached(size_t(tilesX) * size_t(tilesY), 0);
  uint64_t count = 0;
  SampleChunk chunk;
  while (src->Next(chunk)) {
    for (const Record& r : chunk.samples) {
      if (!std::isfinite(r.px) || !std::isfinite(r.py)) continue;
      const PixelSpan fp = SampleFootprint(r.px, r.py, radius, cpb);
      if (fp.Empty()) continue;
      for (int ty = (fp.y0 - cpb.pMin.y) >> kTileShift; ty <= (fp.y1 - 1 - cpb.pMin.y) >> kTileShift; ++ty)
        for (int tx = (fp.x0 - cpb.pMin.x) >> kTileShift; tx <= (fp.x1 - 1 - cpb.pMin.x) >> kTileShift; ++tx) {
          uint8_t& t = reached[size_t(ty) * size_t(tilesX) + size_t(tx)];
          count += !t;
          t = 1;
        }
    }
  }
  return count;
}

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
  const FilterTable t = FilterTable::Make(o.film.filter, o.film.tableSize == 0 ? 64 : o.film.tableSize);
  for (const auto* axis : {&t.tx, &t.ty})
    for (float v : *axis) negative |= v < 0;
  negative |= o.film.tableSize == 0 && SpecOf(o.film.filter.kind).negativeLobes;
  bool stats = o.write.partial;
  for (auto& a : o.develop.aovs) stats |= a == "count" || a == "variance";
  const int planes = 4 + (!negative ? 0 : o.film.lobes == LobePolicy::Positive ? 4 : 1) + (stats ? 4 : 0);
  const uint64_t filmBytes = Film::RequiredBytes(cpb, planes);
  const uint64_t tiles = uint64_t((cpb.Width() + kTileSize - 1) / kTileSize) * uint64_t((cpb.Height() + kTileSize - 1) / kTileSize);
  if (counts.reachedTiles && tiles > 0 && *counts.reachedTiles < tiles)
    e.Add("film (" + std::to_string(*counts.reachedTiles) + " of " + std::to_string(tiles) + " tiles reached)",
          filmBytes / tiles * *counts.reachedTiles);
  else
    e.Add("film", filmBytes);
  if (o.WantsHalves() || o.film.sppLimit) {  // sample_select.h: one counter per pixel of the sample bounds
    const Bounds2i sb = SampleBounds(cpb, o.film.filter.radius);
    e.Add("sample index counters", uint64_t(sb.Width() + 4) * uint64_t(sb.Height() + 4) * sizeof(uint32_t));
  }
  if (!o.report.reference.empty())  // read whole, float RGB over the full resolution
    e.Add("reference", uint64_t(h.fullResolution.x) * uint64_t(h.fullResolution.y) * 3 * sizeof(float));
  if (!counts.known || counts.splats) e.Add("splats", px * 3 * sizeof(double));
  // Records in flight: up to three chunk buffers of 24-byte records (one
  // read, one classified, one accumulated), with 4 + ~5 bytes per record of
  // tile codes and lists (ChunkFeed::kBytesPerRecord).
  uint64_t chunk = o.read.chunkRecords ? o.read.chunkRecords
                                       : std::min<uint64_t>(o.read.memoryBytes / ChunkFeed::kBytesPerRecord, 1u << 18);
  uint64_t buffers = 3;
  if (counts.known) {
    const uint64_t total = counts.samples + counts.splats;
    buffers = std::min<uint64_t>(3, std::max<uint64_t>(1, (total + chunk - 1) / std::max<uint64_t>(chunk, 1)));
    chunk = std::min<uint64_t>(chunk, total);
  }
  uint64_t chunks = chunk * (buffers * sizeof(Record) + 9);
  // half buffers: two films (no statistics planes) while the records come,
  // their images and weight sums (released after the write) then
  if (o.WantsHalves()) chunks += 2 * Film::RequiredBytes(cpb, planes - (stats ? 4 : 0));
  // The chunks are released before develop: the peak is the larger of the
  // splat phase (chunks) and the write phase (image and write buffers).
  uint64_t out = 0;
  if (o.write.partial) {
    out = px * (uint64_t(planes) + 3) * 2 * sizeof(float);  // hi/lo float pairs of every plane
  } else if (o.write.deferDevelop && o.develop.aovs.empty() && !o.write.output.empty() && SpecOf(OutputFormat(o.write.output, o.write.format)).banded()) {
    const Bounds2i cb = CroppedPixelBounds(h.fullResolution, crop);
    // the band of the stats pass and the writer's band (+ its half copy)
    out = uint64_t(cb.Width()) * uint64_t(BandRows(cb.Width(), cb.Height())) * 3 * (2 * sizeof(float) + 2);
  } else {
    out = px * 3 * sizeof(float) + px * o.develop.aovs.size() * sizeof(float);
    if (!o.write.output.empty()) {
      const ImageFormat fmt = OutputFormat(o.write.output, o.write.format);
      const FormatSpec& spec = SpecOf(fmt);
      const uint64_t nch = 3 + (spec.extraChannels ? o.develop.aovs.size() : 0);
      // the write buffer: 8-bit values, or interleaved floats unless the
      // writer reads the image itself (float RGB EXR; PFM)
      if (spec.eightBit)
        out += px * 3;
      else if (!(spec.readsImage && nch == 3 && !o.write.half))
        out += px * nch * sizeof(float) + (o.write.half ? px * nch * 2 : 0);
    }
  }
  if (o.WantsHalves() && !o.write.partial) out += px * 2 * 4 * sizeof(float);
  if (chunks >= out)
    e.Add("chunks", chunks);
  else
    e.Add(o.write.partial ? "partial film buffer" : "image and write buffers", out);
  return e;
}

std::vector<ReconstructResult> DryRunFilms(const std::vector<ReconstructOptions>& films) {
  for (const ReconstructOptions& f : films) f.Validate();
  const ReconstructOptions& opts = films[0];
  ReaderOptions ro;
  ro.allowTruncated = opts.read.allowTruncated;
  auto src = opts.read.source ? opts.read.source(ro) : OpenDumps(opts.read.inputs, ro);
  std::vector<ReconstructResult> rs(films.size());
  std::vector<ReconstructResult*> results;
  for (ReconstructResult& r : rs) results.push_back(&r);
  ResolveFilms(films, *src, results);
  if (!opts.report.reference.empty()) {  // the reference is checked as the run would
    const Image ref = ReadReferenceImage(opts.report.reference, rs[0].header.fullResolution);
    for (const ReconstructResult& res : rs)
      ErrorAccumulator(ref, opts.report.reference, res.header.fullResolution, res.croppedPixelBounds);
  }
  for (size_t k = 0; k < films.size(); ++k) {
    ReconstructResult& res = rs[k];
    res.threads = films[k].read.threads > 0 ? films[k].read.threads : HardwareThreads();
    res.sampleBounds = SampleBounds(res.croppedPixelBounds, films[k].film.filter.radius);
    res.dryRun = true;
    res.kernel = KernelIsaName(films[k].engine.kernel);
  }
  return rs;
}

}  // namespace pbrtfilm
