// The chunks of one run, from the source to every film: pbrt-v3's
// SamplerIntegrator::Render loop over tiles, here over chunks of the dump.
#pragma once
#include <atomic>
#include <functional>
#include <memory>
#include <vector>

#include "pipeline/reconstruct_options.h"
#include "dump/sample_reader.h"
#include "film/tile_scheduler.h"

namespace pbrtfilm {

// Owns everything about the chunks of a run:
// - the chunk size: ~256K records (a chunk's records and codes stay in the
//   last-level cache between binning and splatting), raised once to what the
//   --memory budget allows when the first chunk reaches most tiles (a
//   scattered dump, where every chunk sweeps the film through the cache);
//   bench/NOTES.md has the figures;
// - the buffers: one being read, one being classified, and the one the
//   scheduler still accumulates from (HoldsIncoming). The films of a run
//   share them and their classification (TileScheduler: one scheduler for
//   all the films);
// - the read-ahead: the next chunk is read by a worker of the scheduler
//   while it classifies the current one; its compressed blocks (kind 3)
//   are decoded by the workers, one task per block, while the current
//   chunk is listed (the reader leaves them pending: deferDecode).
class ChunkFeed {
 public:
  explicit ChunkFeed(const ReadOptions& o);
  ChunkFeed(const ChunkFeed&) = delete;
  ChunkFeed& operator=(const ChunkFeed&) = delete;

  // The run's source (options.source, or the dumps), reading at the live chunk size.
  std::unique_ptr<SampleSource> Open(const ReadOptions& o) const;
  size_t ChunkRecords() const { return chunkRecords_; }

  // Reads `src` to its end; every chunk goes to the films' scheduler, in
  // order. `onChunk` sees each chunk first, with its record indices set
  // (provenance). A record refused by a policy is an InputError naming its
  // file and place. `progress` draws a bar on stderr.
  void Run(SampleSource& src, TileScheduler& films, bool progress,
           const std::function<void(const SampleChunk&)>& onChunk);
  double ReadSeconds() const { return readSeconds_; }

  // Per record in flight: 3 chunks of 24 B (read, classified, splatted), a
  // 4 B tile code and ~5 B of tile lists (the memory estimate uses it).
  static constexpr uint64_t kBytesPerRecord = 3 * sizeof(Record) + 4 + 5;

 private:
  size_t chunkRecords_, scatteredChunk_;
  std::atomic<size_t> live_;
  double readSeconds_ = 0;
};

}  // namespace pbrtfilm
