// Bins each chunk's camera samples to the 64x64 film tiles their filter
// footprint touches, then accumulates them tile by tile on the worker threads
// (the accumulate kernel, accumulate_kernel.h; "splat" is only pbrt-v3's
// Film::AddSplat records, AddSplats).
//
//   1. classify (parallel over segments of the chunk): validity policy,
//      footprint, per-(tile, segment) counts, eight records at a time in
//      vector lanes (AVX2 clone chosen at run time) with the rare records
//      (invalid, negative, footprint over several tiles) finished one by one;
//   2. fill (parallel over segments): tile-major then segment-major lists,
//      so each tile's list is in dump order. An ordered dump (most groups of
//      eight records on one tile) lists the records' indices: runs of
//      consecutive numbers, the records stay where they are. A scattered one
//      has its records copied tile by tile, so that the accumulate loop reads
//      them sequentially rather than from anywhere in the chunk;
//   3. accumulate (parallel over the touched tiles, dynamic): each tile is written
//      by exactly one worker, records in dump order.
// Step 3 of chunk k runs in the same parallel phase as step 1 of chunk k+1
// and the read of chunk k+2 (Process), so one pool of tasks keeps the
// threads busy where three phases with barriers would leave them waiting.
// The result is therefore the same for every thread count and chunk size.
//
// Several films (one pass, many filters) share steps 1 and 2: a chunk is
// classified and listed once, by the widest footprint (the largest radius
// of the films on each axis), and step 3 has one task per (tile, film), the
// films of a tile next to each other so that the tile's records are read
// from the cache. Each film's kernel clips a record's footprint to its own
// radius (a record listed in a tile its own footprint misses adds nothing),
// so a film's pixels sum the same records in the same order as in a run of
// its own. What depends on the radius is counted per film: a record that a
// narrower film does not reach is "out of reach" for that film only (and is
// then not negative or zeroed for it, as in its own run).
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "film/accumulate_kernel.h"
#include "film/engine_options.h"
#include "film/film.h"
#include "dump/samples.h"
#include "dump/validity.h"

namespace pbrtfilm {

struct TileRange {  // tiles [tx0, tx1) x [ty0, ty1)
  int tx0, tx1, ty0, ty1;
};

struct SchedulerStats {
  uint64_t samples = 0;          // camera samples seen
  uint64_t splats = 0;           // splats seen
  uint64_t samplesZeroed = 0;    // invalid, kept with L = 0 (--invalid zero)
  uint64_t splatsOutside = 0;    // splats outside croppedPixelBounds (pbrt ignores them)
  InvalidStats sampleInvalid, splatInvalid;
  // wall time per phase: accumulateSeconds the parallel phase (a chunk's
  // camera samples accumulated into the tiles, the next chunk classified and
  // the one after it read), binSeconds the listing of a chunk into the tile
  // lists, splatsSeconds the part of it that adds the chunk's splats
  double binSeconds = 0, accumulateSeconds = 0, splatsSeconds = 0;
};

class TileScheduler {
 public:
  // `engine`: the kernel's instruction set (also that of the binning pass),
  // the form of the tile lists (Listing: chosen per chunk from the dump's
  // order, or forced) and the fast paths; results are identical either way.
  // Throws UsageError if engine.kernel is not available here.
  TileScheduler(Film& film, int threads, const EngineOptions& engine = EngineOptions());
  // Several films in one pass: they must have the same pixel bounds and the
  // same --invalid and --negative policies (they differ in the filter and
  // its table, the precision and the planes they keep). Throws UsageError
  // otherwise.
  TileScheduler(const std::vector<Film*>& films, int threads, const EngineOptions& engine = EngineOptions());
  // The pipeline, one call per chunk: a single parallel phase accumulates the
  // chunk given at the previous call, classifies `incoming` and runs `side`
  // (reading the chunk after it) as one pool of tasks; then `incoming` is
  // listed tile by tile (and its splats added) for the next call. Call once
  // more with nullptr to accumulate the last chunk. Camera samples may be modified
  // in place (--invalid zero); chunk.firstSample / firstSplat give the
  // records' stream indices. When HoldsIncoming() is true after the call,
  // `incoming`'s camera samples are read until the *next* call returns (they
  // are accumulated from where they are): keep them untouched and in the same
  // storage until then (swapping the SampleChunk object is fine, its
  // vectors' buffers move with it); otherwise `incoming` may be reused.
  // `after` are tasks that need `side` done (decoding the chunk it read):
  // they run in the second phase, beside the listing, after its tasks.
  // (how many is asked once `side` is done).
  struct AfterTasks {
    std::function<size_t()> count;
    std::function<void(size_t)> run;
    size_t Count() const { return count ? count() : 0; }
  };
  void Process(SampleChunk* incoming, const std::function<void()>& side = {}, const AfterTasks& after = {});
  // Process(&chunk) then Process(nullptr).
  void AddChunk(SampleChunk& chunk);
  bool HoldsIncoming() const { return filled_ && !copy_; }
  // Film k's counts (the phases' wall times are those of the shared pass).
  const SchedulerStats& Stats(size_t film = 0) const { return stats_[film]; }
  size_t Films() const { return films_.size(); }
  int Threads() const { return threads_; }
  int TileCount() const { return film_.TileCount(); }
  // Tiles the last chunk given to Process reached.
  size_t ActiveTiles() const { return activeTiles_.size(); }
  // Film `film` takes only the camera samples whose SampleChunk::half is
  // `half` (0 or 1) and the splats whose stream index has that parity: a
  // half buffer (sample_select.h). The chunks must then carry
  // SampleChunk::half, and the tile lists are record indices whatever the
  // listing (a copy would lose which record is which).
  void SelectHalf(size_t film, int half);
  // Frees the per-chunk buffers (after the last chunk).
  void ReleaseBuffers();

 private:
  void StartClassify(SampleChunk& chunk);
  void ClassifySegment(SampleChunk& chunk, size_t s);
  void Fill(SampleChunk& chunk, const AfterTasks& after);
  void AccumulateTile(size_t k);
  void FinishPending(SampleChunk& chunk, size_t s, uint32_t* counts);
  void AddSplats(const SampleChunk& chunk, size_t f);

  std::vector<Film*> films_;
  Film& film_;  // films_[0]: the pixel bounds, tile grid and policies they share
  int threads_;
  EngineOptions engine_;
  std::vector<TileJob> jobs_;     // per film: its table, planes, precision
  Point2f radius_;                // the widest footprint: the largest radius of the films on each axis
  std::vector<Point2f> narrow_;   // the films' other radii (distinct), whose footprints may miss a record
  // Per record of the chunk: its tile, kDropped, or kMulti + an index into
  // the segment's multi_ list (footprint over several tiles).
  std::vector<uint32_t, DefaultInitAllocator<uint32_t>> codes_;
  std::vector<std::vector<uint32_t>> pending_;  // per segment: records the vector pass left
  std::vector<std::vector<TileRange>> multi_;       // per segment
  std::vector<uint32_t> counts_;  // [segment * tiles + tile]: counts, then cursors
  // The filled chunk's tile lists: record indices (ordered dumps) or copies
  // of the records (scattered dumps, copy_), a record once per tile it
  // touches; filledRecords_ is what the indices or tile offsets address.
  std::vector<uint32_t, DefaultInitAllocator<uint32_t>> order_;
  RecordVector sorted_;
  const Record* filledRecords_ = nullptr;
  bool copy_ = false;
  std::vector<uint32_t> tileStart_;
  std::vector<int> activeTiles_;
  std::vector<InvalidStats> segInvalid_;  // [segment * films + film]
  std::vector<uint64_t> segZeroed_;       // [segment * films + film]
  std::vector<uint64_t> segMixed_;  // per segment: groups of eight records not all on one tile
  size_t segments_ = 0;
  bool filled_ = false;  // the tile lists hold a chunk waiting for its accumulate phase
  std::vector<SchedulerStats> stats_;  // per film
  std::vector<int> half_;              // per film: -1 every record, else the half it takes (SelectHalf)
  bool anyHalf_ = false;
  const uint8_t* filledHalf_ = nullptr;  // the filled chunk's SampleChunk::half
};

}  // namespace pbrtfilm
