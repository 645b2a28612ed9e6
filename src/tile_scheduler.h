// Bins each chunk's camera samples to the 64x64 film tiles their filter
// footprint touches, then splats tile by tile on the worker threads.
//
//   1. classify (parallel over segments of the chunk): validity policy,
//      footprint, per-(tile, segment) counts, eight records at a time in
//      vector lanes (AVX2 clone chosen at run time) with the rare records
//      (invalid, negative, footprint over several tiles) finished one by one;
//   2. fill (parallel over segments): the records are copied into one
//      array, tile-major then segment-major, so each tile's run is in dump
//      order and the splat loop reads memory sequentially whatever the
//      order of the dump (scattered writes here are cheaper than scattered
//      reads in the splat loop);
//   3. splat (parallel over the touched tiles, dynamic): each tile is written
//      by exactly one worker, records in dump order.
// Step 3 of chunk k runs in the same parallel phase as step 1 of chunk k+1
// and the read of chunk k+2 (Process), so one pool of tasks keeps the
// threads busy where three phases with barriers would leave them waiting.
// The result is therefore the same for every thread count and chunk size.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "film.h"
#include "samples.h"
#include "splat_kernel.h"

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
  double binSeconds = 0, splatSeconds = 0, splatsSeconds = 0;  // wall time per phase
};

class TileScheduler {
 public:
  TileScheduler(Film& film, int threads);
  // The pipeline, one call per chunk: a single parallel phase splats the
  // chunk given at the previous call, classifies `incoming` and runs `side`
  // (reading the chunk after it) as one pool of tasks; then `incoming` is
  // copied tile by tile (and its splats added) for the next call. Call once
  // more with nullptr to splat the last chunk. Camera samples may be modified
  // in place (--invalid zero); chunk.firstSample / firstSplat give the
  // records' stream indices. `incoming` must stay untouched until this call
  // returns; after it, it may be reused.
  void Process(SampleChunk* incoming, const std::function<void()>& side = {});
  // Process(&chunk) then Process(nullptr).
  void AddChunk(SampleChunk& chunk);
  const SchedulerStats& Stats() const { return stats_; }
  // Tiles the last chunk given to Process reached.
  size_t ActiveTiles() const { return activeTiles_.size(); }
  // Frees the per-chunk buffers (after the last chunk).
  void ReleaseBuffers();

 private:
  void StartClassify(SampleChunk& chunk);
  void ClassifySegment(SampleChunk& chunk, size_t s);
  void Fill(SampleChunk& chunk);
  void SplatTile(size_t k);
  void FinishPending(SampleChunk& chunk, size_t s, uint32_t* counts);
  void AddSplats(const SampleChunk& chunk);

  Film& film_;
  int threads_;
  TileJob jobTemplate_;
  // Per record of the chunk: its tile, kDropped, or kMulti + an index into
  // the segment's multi_ list (footprint over several tiles).
  std::vector<uint32_t, DefaultInitAllocator<uint32_t>> codes_;
  std::vector<std::vector<uint32_t>> pending_;  // per segment: records the vector pass left
  std::vector<std::vector<TileRange>> multi_;       // per segment
  std::vector<uint32_t> counts_;  // [segment * tiles + tile]: counts, then cursors
  RecordVector sorted_;  // the chunk's records copied tile by tile (a record per tile it touches)
  std::vector<uint32_t> tileStart_;
  std::vector<int> activeTiles_;
  std::vector<InvalidStats> segInvalid_;
  std::vector<uint64_t> segZeroed_;
  size_t segments_ = 0;
  bool filled_ = false;  // sorted_ holds a chunk waiting for its splat phase
  SchedulerStats stats_;
};

}  // namespace pbrtfilm
