#include "film/tile_scheduler.h"
#include "base/clock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "film/accumulate_kernel.h"
#include "film/engine_options.h"
#include "base/errors.h"
#include "filter/footprint.h"
#include "base/parallel.h"
#include "film/simd.h"
#include "film/tile_layout.h"

namespace pbrtfilm {

TileScheduler::TileScheduler(Film& film, int threads, const EngineOptions& engine)
    : TileScheduler(std::vector<Film*>{&film}, threads, engine) {}

static std::vector<Film*> CheckFilms(const std::vector<Film*>& films) {
  if (films.empty()) throw UsageError("no film to accumulate into");
  const Film& a = *films[0];
  for (const Film* f : films) {
    const FilmSettings &s = f->Settings(), &t = a.Settings();
    if (f->GetCroppedPixelBounds() != a.GetCroppedPixelBounds() || s.invalid != t.invalid ||
        s.negative != t.negative)
      throw UsageError("films of one pass must share their pixel bounds and their --invalid and --negative policies");
  }
  return films;
}

TileScheduler::TileScheduler(const std::vector<Film*>& films, int threads, const EngineOptions& engine)
    : films_(CheckFilms(films)), film_(*films_[0]), threads_(std::max(1, threads)), engine_(engine) {
  RequireKernelIsa(engine.kernel);
  radius_ = {0.f, 0.f};
  for (Film* f : films_) {
    const FilmSettings& s = f->Settings();
    TileJob job;
    job.table = &f->Table();
    job.clampLuminance = std::isfinite(s.maxSampleLuminance);
    job.maxSampleLuminance = s.maxSampleLuminance;
    job.color = s.header.color;
    job.lobePlanes = f->LobePlanes();
    job.stats = f->HasStats();
    job.floatAccumulation = s.floatAccumulation;
    job.unitWeights = f->Table().UnitWeights();
    job.kernel = engine.kernel;
    job.fastPaths = engine.fastPaths;
    jobs_.push_back(job);
    radius_.x = std::max(radius_.x, s.filter.radius.x);
    radius_.y = std::max(radius_.y, s.filter.radius.y);
  }
  for (const Film* f : films_) {
    const Point2f r = f->Settings().filter.radius;
    if ((r.x != radius_.x || r.y != radius_.y) &&
        std::none_of(narrow_.begin(), narrow_.end(), [&](const Point2f& n) { return n.x == r.x && n.y == r.y; }))
      narrow_.push_back(r);
  }
  stats_.resize(films_.size());
  half_.assign(films_.size(), -1);
}

void TileScheduler::SelectHalf(size_t film, int half) {
  if (film >= films_.size() || (half != 0 && half != 1)) throw UsageError("SelectHalf: no such film or half");
  half_[film] = half;
  anyHalf_ = true;
}

namespace {

typedef int v8iu __attribute__((vector_size(32), aligned(4)));  // unaligned stores

constexpr uint32_t kDropped = 0xffffffffu;  // contributes nothing
constexpr uint32_t kPending = 0xfffffffeu;  // left to FinishPending
constexpr uint32_t kMulti = 0x80000000u;    // kMulti + k: multi_[segment][k]

struct BinConsts {
  float rx, ry;              // the widest footprint's radius
  int cx0, cx1, cy0, cy1;    // croppedPixelBounds
  int tilesX;
  const Point2f* narrow;     // the films' narrower radii (TileScheduler::narrow_)
  int narrowCount;
};

// The first pass over records [b, e), eight at a time: an ordinary record
// (finite, L and weight >= 0, |pFilm| < 2^30) whose footprint lies in one
// tile gets that tile as its code and is counted; one over several tiles goes
// to `multi`; every other record (invalid, or out of reach: its footprint
// misses the crop, or a narrower film's footprint does) is left (kPending)
// to FinishPending, in index order. The tail (< 8) is left too.
// kNarrow: some film's radius is smaller than the widest on an axis (one
// pass, several films); a build without that check for the common case.
template <bool kNarrow>
inline __attribute__((always_inline)) void ClassifyBody(const BinConsts& c, const Record* recs, size_t b, size_t e,
                                                        uint32_t* codes, uint32_t* counts, uint64_t& mixed,
                                                        std::vector<uint32_t>& pending, std::vector<TileRange>& multi) {
  size_t i = b;
  for (; i + 8 <= e; i += 8) {
    const Record* r = recs + i;
    v8f px, py, l0, l1, l2, w;
    for (int l = 0; l < 8; ++l) {
      px[l] = r[l].px;
      py[l] = r[l].py;
      l0[l] = r[l].L[0];
      l1[l] = r[l].L[1];
      l2[l] = r[l].L[2];
      w[l] = r[l].weight;
    }
    const v8i nonFinite = NonFiniteV(px) | NonFiniteV(py) | NonFiniteV(l0) | NonFiniteV(l1) | NonFiniteV(l2) |
                          NonFiniteV(w);
    const v8i negative = (l0 < 0.f) | (l1 < 0.f) | (l2 < 0.f) | (w < 0.f);
    // |p| < 2^30 keeps the conversions below in range (footprint.h); an empty
    // footprint (out of reach) goes to FinishPending, which counts it
    const v8i inside = (AbsV(px) < kFootprintRange) & (AbsV(py) < kFootprintRange);
    const v8i ordinary = inside & ~nonFinite & ~negative;
    // only ordinary lanes are meaningful below; others are zeroed to keep the conversions in range
    v8i x0, x1, y0, y1;
    const v8f dx = DiscretePositionV((v8f)((v8i)px & ordinary)), dy = DiscretePositionV((v8f)((v8i)py & ordinary));
    FootprintAxisV(dx, c.rx, v8i{} + c.cx0, v8i{} + c.cx1, x0, x1);
    FootprintAxisV(dy, c.ry, v8i{} + c.cy0, v8i{} + c.cy1, y0, y1);
    const v8i empty = (x0 >= x1) | (y0 >= y1);
    v8i missed{};  // reached, but not by a narrower film's footprint: counted per film by FinishPending
    for (int k = 0; kNarrow && k < c.narrowCount; ++k) {
      v8i nx0, nx1, ny0, ny1;
      FootprintAxisV(dx, c.narrow[k].x, v8i{} + c.cx0, v8i{} + c.cx1, nx0, nx1);
      FootprintAxisV(dy, c.narrow[k].y, v8i{} + c.cy0, v8i{} + c.cy1, ny0, ny1);
      missed |= (nx0 >= nx1) | (ny0 >= ny1);
    }
    const v8i tx0 = (x0 - c.cx0) >> kTileShift, tx1 = (x1 - 1 - c.cx0) >> kTileShift;
    const v8i ty0 = (y0 - c.cy0) >> kTileShift, ty1 = (y1 - 1 - c.cy0) >> kTileShift;
    const v8i single = (tx0 == tx1) & (ty0 == ty1) & ~empty;
    const v8i tile = ty0 * c.tilesX + tx0;
    const v8i code = Select(ordinary & single & ~missed, tile,
                            Select(ordinary & ~empty & ~missed, v8i{} + int(kMulti), v8i{} + int(kPending)));
    *reinterpret_cast<v8iu*>(codes + i) = code;
    const v8i same = code == code[0];
    bool all = code[0] >= 0;  // a tile (not a flag)
    for (int l = 0; l < 8; ++l) all &= same[l] != 0;
    if (all) {
      counts[code[0]] += 8;  // the common case of an ordered dump: eight records, one tile
      continue;
    }
    ++mixed;
    for (int l = 0; l < 8; ++l) {
      const uint32_t k = uint32_t(code[l]);
      if (k < kMulti) {
        ++counts[k];
      } else if (k == kMulti) {
        // footprint over several tiles
        codes[i + size_t(l)] = kMulti + uint32_t(multi.size());
        multi.push_back({tx0[l], tx1[l] + 1, ty0[l], ty1[l] + 1});
        for (int ty = ty0[l]; ty <= ty1[l]; ++ty)
          for (int tx = tx0[l]; tx <= tx1[l]; ++tx) ++counts[size_t(ty * c.tilesX + tx)];
      } else if (k == kPending) {
        pending.push_back(uint32_t(i + size_t(l)));
      }
    }
  }
  for (; i < e; ++i) {
    codes[i] = kPending;
    pending.push_back(uint32_t(i));
  }
}

// Two builds of the same body, chosen with the accumulate kernel (EngineOptions:
// --kernel, PBRTFILM_KERNEL): the same integer and float compares either way. (Not
// target_clones: its ifunc resolver runs before ThreadSanitizer starts.)
void ClassifyPortable(const BinConsts& c, const Record* recs, size_t b, size_t e, uint32_t* codes, uint32_t* counts,
                      uint64_t& mixed, std::vector<uint32_t>& pending, std::vector<TileRange>& multi) {
  if (c.narrowCount > 0)
    ClassifyBody<true>(c, recs, b, e, codes, counts, mixed, pending, multi);
  else
    ClassifyBody<false>(c, recs, b, e, codes, counts, mixed, pending, multi);
}
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
__attribute__((target("avx2"))) void ClassifyAVX2(const BinConsts& c, const Record* recs, size_t b, size_t e,
                                                  uint32_t* codes, uint32_t* counts, uint64_t& mixed,
                                                  std::vector<uint32_t>& pending, std::vector<TileRange>& multi) {
  if (c.narrowCount > 0)
    ClassifyBody<true>(c, recs, b, e, codes, counts, mixed, pending, multi);
  else
    ClassifyBody<false>(c, recs, b, e, codes, counts, mixed, pending, multi);
}
#endif

void ClassifyFast(KernelIsa isa, const BinConsts& c, const Record* recs, size_t b, size_t e, uint32_t* codes,
                  uint32_t* counts, uint64_t& mixed, std::vector<uint32_t>& pending, std::vector<TileRange>& multi) {
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
  if (isa == KernelIsa::AVX2) return ClassifyAVX2(c, recs, b, e, codes, counts, mixed, pending, multi);
#else
  (void)isa;
#endif
  ClassifyPortable(c, recs, b, e, codes, counts, mixed, pending, multi);
}

// Lists records [b, e) of a segment in the tiles they reach: put(slot, i)
// stores record i at position `slot` of the tile lists (an index or a copy).
// A run of records for one tile keeps its cursor in a register.
template <typename Put>
inline void ListSegment(const uint32_t* codes, size_t b, size_t e, uint32_t* cursor,
                        const std::vector<TileRange>& multi, int tilesX, Put put) {
  size_t i = b;
  while (i < e) {
    const uint32_t code = codes[i];
    if (code < kMulti) {
      uint32_t slot = cursor[code];
      do {
        put(slot++, i++);
      } while (i < e && codes[i] == code);
      cursor[code] = slot;
      continue;
    }
    if (code != kDropped) {
      const TileRange& rg = multi[code - kMulti];
      for (int ty = rg.ty0; ty < rg.ty1; ++ty)
        for (int tx = rg.tx0; tx < rg.tx1; ++tx) put(cursor[size_t(ty * tilesX + tx)]++, i);
    }
    ++i;
  }
}

// Sets v.size() to n, its old contents discarded: when it must grow, a fresh
// buffer of max(n, room) replaces it (no copy of the old records into newly
// faulted memory, no doubling).
template <typename V>
void ResizeDiscarding(V& v, size_t n, size_t room) {
  if (v.capacity() < n) {
    V().swap(v);
    v.reserve(std::max(n, room));
  }
  v.resize(n);
}

}  // namespace

void TileScheduler::FinishPending(SampleChunk& chunk, size_t s, uint32_t* counts) {
  const Bounds2i cpb = film_.GetCroppedPixelBounds();
  const Point2f r = radius_;
  const RecordPolicy policy{film_.Settings().invalid, film_.Settings().negative};
  const int tilesX = film_.TilesX();
  const size_t nFilms = films_.size();
  InvalidStats* invalid = segInvalid_.data() + s * nFilms;  // this segment's, per film
  uint64_t* zeroed = segZeroed_.data() + s * nFilms;
  std::vector<TileRange>& multi = multi_[s];
  std::vector<uint8_t> reaches(nFilms);
  for (uint32_t i : pending_[s]) {
    Record& rec = chunk.samples[i];
    uint32_t& code = codes_[i];
    code = kDropped;
    // Few records come here (the tail of a segment, invalid or out of reach
    // ones, or lanes of a mixed batch): each is classified in full.
    const int cls = ClassifySample(rec, cpb, r);
    const uint64_t index = chunk.SampleIndex(i);
    // Which films reach the record: all of them, unless it is placed (valid
    // or negative under the widest footprint) and a narrower film's
    // footprint misses it: then it is out of reach for that film (and not
    // negative or zeroed for it), as in that film's own run.
    bool any = false;
    for (size_t f = 0; f < nFilms; ++f) {
      const Point2f fr = films_[f]->Settings().filter.radius;
      const bool missed = cls == kInvalidOutside ||
                          ((cls < 0 || cls == kInvalidNegative) && (fr.x != r.x || fr.y != r.y) &&
                           SampleFootprint(rec.px, rec.py, fr, cpb).Empty());
      reaches[f] = !missed;
      any |= !missed;
      if (missed)
        invalid[f].Add(kInvalidOutside, index);
      else if (cls >= 0)
        invalid[f].Add(cls, index);
    }
    if (!any) continue;  // out of reach: adds nothing, whatever the policy
    const RecordAction action = SampleAction(cls, rec, policy);
    if (action == RecordAction::Stop) throw PolicyError(InvalidMessage("camera sample", cls, index), 1, i);
    if (action == RecordAction::Drop) continue;
    if (action == RecordAction::Zero) {
      rec.L[0] = rec.L[1] = rec.L[2] = 0.f;  // pbrt-v3's integrator: black L, filter weight kept
      rec.weight = 0.f;
      for (size_t f = 0; f < nFilms; ++f) zeroed[f] += reaches[f];
    }
    const PixelSpan fp = SampleFootprint(rec.px, rec.py, r, cpb);
    if (fp.Empty()) continue;  // a zeroed record whose pFilm is not placed
    const int x0 = fp.x0, x1 = fp.x1, y0 = fp.y0, y1 = fp.y1;
    const TileRange rg{(x0 - cpb.pMin.x) >> kTileShift, ((x1 - 1 - cpb.pMin.x) >> kTileShift) + 1,
                   (y0 - cpb.pMin.y) >> kTileShift, ((y1 - 1 - cpb.pMin.y) >> kTileShift) + 1};
    if (rg.tx1 - rg.tx0 == 1 && rg.ty1 - rg.ty0 == 1) {
      code = uint32_t(rg.ty0 * tilesX + rg.tx0);
      ++counts[code];
      continue;
    }
    code = kMulti + uint32_t(multi.size());
    multi.push_back(rg);
    for (int ty = rg.ty0; ty < rg.ty1; ++ty)
      for (int tx = rg.tx0; tx < rg.tx1; ++tx) ++counts[size_t(ty * tilesX + tx)];
  }
}

void TileScheduler::ClassifySegment(SampleChunk& chunk, size_t s) {
  const size_t n = chunk.samples.size(), segments = segments_;
  const size_t b = n * s / segments, e = n * (s + 1) / segments;
  const Bounds2i cpb = film_.GetCroppedPixelBounds();
  const BinConsts bc{radius_.x, radius_.y, cpb.pMin.x,    cpb.pMax.x,    cpb.pMin.y,
                     cpb.pMax.y, film_.TilesX(), narrow_.data(), int(narrow_.size())};
  uint32_t* counts = counts_.data() + s * size_t(film_.TileCount());  // one row per segment: no false sharing
  pending_[s].clear();
  multi_[s].clear();
  segMixed_[s] = 0;
  ClassifyFast(engine_.kernel, bc, chunk.samples.data(), b, e, codes_.data(), counts, segMixed_[s], pending_[s], multi_[s]);
  FinishPending(chunk, s, counts);
}

void TileScheduler::StartClassify(SampleChunk& chunk) {
  const size_t n = chunk.samples.size();
  // Enough records per segment that a task is worth it; several per thread
  // so that they balance with the accumulate tasks of the same phase.
  segments_ = std::max<size_t>(1, std::min<size_t>(size_t(threads_) * 4, n / 4096));
  ResizeDiscarding(codes_, n, n);
  counts_.assign(size_t(film_.TileCount()) * segments_, 0);
  segInvalid_.assign(segments_ * films_.size(), InvalidStats{});
  segZeroed_.assign(segments_ * films_.size(), 0);
  segMixed_.assign(segments_, 0);
  pending_.resize(segments_);
  multi_.resize(segments_);
}

void TileScheduler::Fill(SampleChunk& chunk, const AfterTasks& after) {
  const size_t n = chunk.samples.size(), segments = segments_;
  const int nTiles = film_.TileCount();
  const size_t nFilms = films_.size();
  uint64_t mixed = 0;
  for (size_t s = 0; s < segments; ++s) {
    for (size_t f = 0; f < nFilms; ++f) {
      stats_[f].sampleInvalid.Merge(segInvalid_[s * nFilms + f]);
      stats_[f].samplesZeroed += segZeroed_[s * nFilms + f];
    }
    mixed += segMixed_[s];
  }
  // Most batches of eight records on one tile (an ordered dump): the tile
  // lists hold indices and the kernel reads the records from the chunk, in
  // runs. Otherwise (scattered) the records are copied tile by tile, so the
  // kernel reads them sequentially instead of from anywhere in the chunk
  // (bench/NOTES.md, session 3: "scattered dumps keep the copy").
  const Listing listing = engine_.listing;
  copy_ = listing == Listing::Auto ? mixed * 2 > n / 8 : listing == Listing::Copy;
  if (anyHalf_) {  // the half films pick their records by index
    if (chunk.half.size() != n) throw std::logic_error("TileScheduler: a chunk without its halves (SampleChunk::half)");
    copy_ = false;
    filledHalf_ = chunk.half.data();
  }
  // Prefix sums, tile-major then segment-major: a tile's list is in dump order.
  tileStart_.resize(size_t(nTiles) + 1);
  activeTiles_.clear();
  uint32_t total = 0;
  for (int t = 0; t < nTiles; ++t) {
    tileStart_[size_t(t)] = total;
    for (size_t s = 0; s < segments; ++s) {
      uint32_t& slot = counts_[s * size_t(nTiles) + size_t(t)];
      const uint32_t c = slot;
      slot = total;  // becomes the cursor
      total += c;
    }
    if (total != tileStart_[size_t(t)]) activeTiles_.push_back(t);
  }
  tileStart_[size_t(nTiles)] = total;
  // r = 2: ~9 % of records go to a second tile. Only one listing's storage
  // is kept (a dump that changes order does not hold both).
  if (copy_) {
    decltype(order_)().swap(order_);
    ResizeDiscarding(sorted_, total, n + n / 4);
  } else {
    RecordVector().swap(sorted_);
    ResizeDiscarding(order_, total, n + n / 4);
  }

  const int tilesX = film_.TilesX();
  // the chunk's splats (serial, dump order), one task per film, go first
  const size_t splatTasks = chunk.splats.empty() ? 0 : nFilms;
  ParallelFor(threads_, splatTasks + segments + after.Count(), [&](size_t k) {
    if (k < splatTasks) return AddSplats(chunk, k);
    if (k >= splatTasks + segments) return after.run(k - splatTasks - segments);
    const size_t s = k - splatTasks;
    const size_t b = n * s / segments, e = n * (s + 1) / segments;
    uint32_t* cursor = counts_.data() + s * size_t(nTiles);
    if (copy_) {
      const Record* in = chunk.samples.data();
      Record* out = sorted_.data();
      ListSegment(codes_.data(), b, e, cursor, multi_[s], tilesX, [&](uint32_t slot, size_t i) { out[slot] = in[i]; });
    } else {
      uint32_t* out = order_.data();
      ListSegment(codes_.data(), b, e, cursor, multi_[s], tilesX,
                  [&](uint32_t slot, size_t i) { out[slot] = uint32_t(i); });
    }
  });
  filledRecords_ = copy_ ? sorted_.data() : chunk.samples.data();
  filled_ = true;
}

void TileScheduler::AccumulateTile(size_t k) {
  // the films of one tile next to each other: its records are read from the cache
  const size_t f = k % films_.size();
  const int t = activeTiles_[k / films_.size()];
  Film& film = *films_[f];
  TileJob job = jobs_[f];
  job.tile = film.TileBounds(t);
  job.pixels = film.TilePixels(t);
  job.planeStride = film.PlaneStride();
  const uint32_t b = tileStart_[size_t(t)], n = tileStart_[size_t(t) + 1] - b;
  if (half_[f] >= 0) {  // a half buffer: the tile's records of its half, in dump order
    thread_local std::vector<uint32_t> picked;
    picked.clear();
    const uint32_t* list = order_.data() + b;
    const uint8_t want = uint8_t(half_[f]);
    for (uint32_t i = 0; i < n; ++i)
      if (filledHalf_[list[i]] == want) picked.push_back(list[i]);
    return AddSamplesToTile(job, filledRecords_, picked.data(), picked.size());
  }
  if (!copy_) return AddSamplesToTile(job, filledRecords_, order_.data() + b, n);
  if (n >= kTileSize * kTileSize / 8) {
    // A scattered dump's records reach the tile's lines in random order, and
    // every chunk finds the tile evicted: ask for the whole tile up front
    // (sequential, so the memory system streams it) instead of one demand
    // miss at a time (bench/NOTES.md, session 3: "prefetch a densely hit
    // tile"); ordered dumps walk their tiles in order anyway.
    const char* p = reinterpret_cast<const char*>(job.pixels);
    const size_t bytes = film.TileDoubles() * sizeof(double);
    for (size_t o = 0; o < bytes; o += 64) __builtin_prefetch(p + o, 1, 3);
  }
  AddSamplesToTile(job, filledRecords_ + b, nullptr, n);
}

void TileScheduler::Process(SampleChunk* incoming, const std::function<void()>& side, const AfterTasks& after) {
  const auto t0 = Clock::now();
  size_t segments = 0;
  if (incoming) {
    for (SchedulerStats& st : stats_) {
      st.samples += incoming->samples.size();
      st.splats += incoming->splats.size();
    }
    if (!incoming->samples.empty()) {
      StartClassify(*incoming);
      segments = segments_;
    }
  }
  const size_t first = side ? 1 : 0, tiles = filled_ ? activeTiles_.size() * films_.size() : 0;
  // One phase: the side task, the classification of the incoming chunk
  // (largest tasks first), the accumulation of the chunk filled last time.
  ParallelFor(threads_, first + segments + tiles, [&](size_t k) {
    if (k < first) return side();
    if (k < first + segments) return ClassifySegment(*incoming, k - first);
    AccumulateTile(k - first - segments);
  });
  filled_ = false;
  filledRecords_ = nullptr;
  filledHalf_ = nullptr;
  const auto t1 = Clock::now();
  for (SchedulerStats& st : stats_) st.accumulateSeconds += Seconds(t0, t1);
  if (incoming) {
    if (incoming->samples.empty()) {
      activeTiles_.clear();
      const size_t splatTasks = incoming->splats.empty() ? 0 : films_.size();
      ParallelFor(threads_, splatTasks + after.Count(), [&](size_t k) {
        if (k < splatTasks) return AddSplats(*incoming, k);
        after.run(k - splatTasks);
      });
    } else {
      Fill(*incoming, after);
    }
    for (SchedulerStats& st : stats_) st.binSeconds += SecondsSince(t1);
  } else {
    ParallelFor(threads_, after.Count(), after.run);
  }
}

void TileScheduler::AddSplats(const SampleChunk& chunk, size_t f) {
  const auto t0 = Clock::now();
  Film& film = *films_[f];
  SchedulerStats& stats = stats_[f];
  const Bounds2i cpb = film.GetCroppedPixelBounds();
  const FilmSettings& s = film.Settings();
  const bool clamp = std::isfinite(s.maxSampleLuminance);
  const int half = half_[f];
  for (size_t i = 0; i < chunk.splats.size(); ++i) {
    if (half >= 0 && int((chunk.firstSplat + i) & 1) != half) continue;  // the other half's
    const Record& rec = chunk.splats[i];
    float v[3];
    const int cls = ClassifySplat(rec, v, s.header.color);
    if (cls >= 0) {
      const uint64_t index = chunk.SplatIndex(i);
      stats.splatInvalid.Add(cls, index);
      if (SplatAction(cls, {s.invalid, s.negative}) == RecordAction::Stop)
        throw PolicyError(InvalidMessage("splat", cls, index), 2, i);
      continue;  // pbrt-v3 drops these (film.cpp 145-156); "zero" would add nothing either
    }
    // pbrt-v3 film.cpp 159-160: Floor(p), no half-pixel shift; ignored outside the crop.
    const float fx = std::floor(rec.px), fy = std::floor(rec.py);
    if (!(fx >= float(cpb.pMin.x) && fx < float(cpb.pMax.x) && fy >= float(cpb.pMin.y) &&
          fy < float(cpb.pMax.y))) {
      ++stats.splatsOutside;
      continue;
    }
    if (clamp) {
      const float y = Luminance(v, s.header.color);
      if (y > s.maxSampleLuminance) {
        const float k = s.maxSampleLuminance / y;
        for (float& c : v) c *= k;
      }
    }
    film.AddSplat({int(fx), int(fy)}, v);
  }
  stats.splatsSeconds += SecondsSince(t0);
}

void TileScheduler::ReleaseBuffers() {
  decltype(order_)().swap(order_);
  RecordVector().swap(sorted_);
  decltype(codes_)().swap(codes_);
}

void TileScheduler::AddChunk(SampleChunk& chunk) {
  Process(&chunk);
  Process(nullptr);
}

}  // namespace pbrtfilm
