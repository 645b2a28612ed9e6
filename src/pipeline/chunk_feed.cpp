#include "pipeline/chunk_feed.h"
#include "base/clock.h"

#include <chrono>
#include <cstdio>
#include <string>

#include "base/errors.h"
#include "base/parallel.h"

namespace pbrtfilm {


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

ChunkFeed::ChunkFeed(const ReadOptions& o) {
  const uint64_t budgetRecords = std::max<uint64_t>(4096, o.memoryBytes / kBytesPerRecord);
  chunkRecords_ = o.chunkRecords ? o.chunkRecords : size_t(std::min<uint64_t>(budgetRecords, 1u << 18));
  scatteredChunk_ = o.chunkRecords ? o.chunkRecords : size_t(std::min<uint64_t>(budgetRecords, 1u << 20));
  live_.store(chunkRecords_);
}

std::unique_ptr<SampleSource> ChunkFeed::Open(const ReadOptions& o) const {
  ReaderOptions ro;
  ro.chunkRecords = chunkRecords_;
  ro.liveChunkRecords = &live_;
  ro.allowTruncated = o.allowTruncated;
  ro.deferDecode = true;  // Run decodes compressed blocks on the workers
  return o.source ? o.source(ro) : OpenDumps(o.inputs, ro);
}

void ChunkFeed::Run(SampleSource& src, TileScheduler& films, bool progressOn,
                    const std::function<void(const SampleChunk&)>& onChunk) {
  SampleChunk chunk, next, accumulating;
  std::vector<unsigned char> frames;
  uint64_t nSamples = 0, nSplats = 0;
  Progress progress(progressOn, src.TotalBytes());
  auto read = [&](SampleChunk& c) {
    const auto r0 = Clock::now();
    const bool more = src.Next(c);
    readSeconds_ += Seconds(r0, Clock::now());
    return more;
  };
  // A chunk's compressed blocks are decoded by the workers, one task per
  // block, in the listing phase of the chunk before it (the first chunk in
  // a phase of its own).
  auto decodeTasks = [](SampleChunk& c) {
    return TileScheduler::AfterTasks{[&c] { return c.pending.size(); }, [&c](size_t i) { DecodeBlock(c, i); }};
  };
  const size_t tileCount = size_t(films.TileCount());
  bool more = read(chunk);
  if (!chunk.pending.empty()) {
    const TileScheduler::AfterTasks first = decodeTasks(chunk);
    ParallelFor(films.Threads(), first.Count(), first.run);
    chunk.pending.clear();
  }
  while (more) {
    progress.Update(nSamples + nSplats, src.BytesRead());
    chunk.firstSample = nSamples;
    chunk.firstSplat = nSplats;
    nSamples += chunk.samples.size();
    nSplats += chunk.splats.size();
    if (onChunk) onChunk(chunk);
    const size_t records = chunk.samples.size();
    bool nextMore = false;
    try {
      // Process decodes what read(next) leaves pending. Only the chunk being
      // read and decoded holds compressed frames: one buffer goes round.
      next.Clear();
      std::swap(next.frames, frames);
      films.Process(&chunk, [&] { nextMore = read(next); }, decodeTasks(next));
      next.pending.clear();
      std::swap(next.frames, frames);
    } catch (const PolicyError& e) {  // name the file and where in it
      throw InputError(chunk.Where(src.Inputs()[chunk.input].name, e.kind, e.indexInChunk) + ": " + e.what());
    }
    // The chunk is kept while the scheduler accumulates from it during its
    // next call; one that copied its lists does not need the third buffer.
    if (films.HoldsIncoming())
      std::swap(accumulating, chunk);
    else if (accumulating.samples.capacity() > 0)
      accumulating = SampleChunk();
    // (A chunk that ends before a compressed block it has no room for is
    // full too: at least half of the chunk size.)
    if (records * 2 >= chunkRecords_ && chunkRecords_ < scatteredChunk_ && films.ActiveTiles() * 2 > tileCount) {
      chunkRecords_ = scatteredChunk_;  // takes effect from the chunk after `next`
      live_.store(scatteredChunk_, std::memory_order_relaxed);
    }
    std::swap(chunk, next);
    more = nextMore;
  }
  films.Process(nullptr);
  progress.Done();
}

}  // namespace pbrtfilm
