#include "tile_scheduler.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "errors.h"
#include "fast_math.h"
#include "parallel.h"
#include "splat_kernel.h"

namespace pbrtfilm {

TileScheduler::TileScheduler(Film& film, int threads) : film_(film), threads_(std::max(1, threads)) {
  const FilmSettings& s = film.Settings();
  jobTemplate_.table = &film.Table();
  jobTemplate_.clampLuminance = std::isfinite(s.maxSampleLuminance);
  jobTemplate_.maxSampleLuminance = s.maxSampleLuminance;
  jobTemplate_.color = s.header.color;
  jobTemplate_.lobePlanes = film.LobePlanes();
  jobTemplate_.stats = film.HasStats();
  jobTemplate_.floatAccumulation = s.floatAccumulation;
}

static std::string InvalidMessage(const char* what, int cls, uint64_t index) {
  return std::string(what) + " " + std::to_string(index) + " is invalid (" + InvalidClassName(cls) +
         ") and --invalid error is set";
}

void TileScheduler::Bin(SampleChunk& chunk, size_t segments) {
  const size_t n = chunk.samples.size();
  const int nTiles = film_.TileCount();
  const Bounds2i cpb = film_.GetCroppedPixelBounds();
  const Bounds2i sb = film_.GetSampleBounds();
  const Point2f r = film_.Settings().filter.radius;
  const InvalidPolicy invalidPolicy = film_.Settings().invalid;
  const InvalidPolicy negativePolicy = film_.Settings().negative;
  ranges_.resize(n);
  counts_.assign(size_t(nTiles) * segments, 0);
  segInvalid_.assign(segments, InvalidStats{});
  segZeroed_.assign(segments, 0);

    const float rx = r.x, ry = r.y;
  const int cx0 = cpb.pMin.x, cx1 = cpb.pMax.x, cy0 = cpb.pMin.y, cy1 = cpb.pMax.y;
  const int tilesX = film_.TilesX();
  ParallelFor(threads_, segments, [&](size_t s) {
    const size_t b = n * s / segments, e = n * (s + 1) / segments;
    uint32_t* counts = counts_.data() + s * size_t(nTiles);  // one row per segment: no false sharing
    const float sx0 = float(sb.pMin.x), sx1 = float(sb.pMax.x), sy0 = float(sb.pMin.y), sy1 = float(sb.pMax.y);
    for (size_t i = b; i < e; ++i) {
      Record& rec = chunk.samples[i];
      Range& rg = ranges_[i];
      rg = {0, 0, 0, 0};
      // Fast test for the ordinary record: finite, non-negative, inside the (closed) sample bounds.
      // (int arithmetic on purpose: no short-circuit branches)
      const int nonFinite = int(NonFinite(rec.px)) | int(NonFinite(rec.py)) | int(NonFinite(rec.L[0])) |
                            int(NonFinite(rec.L[1])) | int(NonFinite(rec.L[2])) | int(NonFinite(rec.weight));
      const int inRange = int(rec.L[0] >= 0.f) & int(rec.L[1] >= 0.f) & int(rec.L[2] >= 0.f) &
                          int(rec.weight >= 0.f) & int(rec.px >= sx0) & int(rec.px <= sx1) & int(rec.py >= sy0) &
                          int(rec.py <= sy1);
      const bool ordinary = !nonFinite && inRange;
      if (!ordinary) {
        const int cls = ClassifySample(rec, sb);
        const uint64_t index = chunk.firstSample + i;
        segInvalid_[s].Add(cls, index);
        const InvalidPolicy policy = cls == kInvalidNegative ? negativePolicy : invalidPolicy;
        if (policy == InvalidPolicy::Error) throw InputError(InvalidMessage("camera sample", cls, index));
        if (policy != InvalidPolicy::Keep) {
          // Only a well-placed sample can be kept, and only under "zero".
          const bool placed = cls == kInvalidNegative || (std::isfinite(rec.px) && std::isfinite(rec.py));
          if (policy == InvalidPolicy::Drop || !placed || cls == kInvalidOutside) continue;
          rec.L[0] = rec.L[1] = rec.L[2] = 0.f;  // pbrt-v3's integrator: black L, filter weight kept
          rec.weight = 0.f;
          ++segZeroed_[s];
        }
      }
      const float dx = rec.px - 0.5f, dy = rec.py - 0.5f;
      const int x0 = std::max(CeilToInt(dx - rx), cx0), x1 = std::min(FloorToInt(dx + rx) + 1, cx1);
      const int y0 = std::max(CeilToInt(dy - ry), cy0), y1 = std::min(FloorToInt(dy + ry) + 1, cy1);
      if (x0 >= x1 || y0 >= y1) continue;  // footprint misses the crop: contributes nothing
      const int tx0 = (x0 - cx0) >> kTileShift, tx1 = ((x1 - 1 - cx0) >> kTileShift) + 1;
      const int ty0 = (y0 - cy0) >> kTileShift, ty1 = ((y1 - 1 - cy0) >> kTileShift) + 1;
      rg = {tx0, tx1, ty0, ty1};
      if (tx1 - tx0 == 1 && ty1 - ty0 == 1) {
        ++counts[size_t(ty0 * tilesX + tx0)];
        continue;
      }
      for (int ty = ty0; ty < ty1; ++ty)
        for (int tx = tx0; tx < tx1; ++tx) ++counts[size_t(ty * tilesX + tx)];
    }
  });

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
  sorted_.resize(total);

  ParallelFor(threads_, segments, [&](size_t s) {
    const size_t b = n * s / segments, e = n * (s + 1) / segments;
    uint32_t* cursor = counts_.data() + s * size_t(nTiles);
    for (size_t i = b; i < e; ++i) {
      const Range& rg = ranges_[i];
      if (rg.tx1 - rg.tx0 == 1 && rg.ty1 - rg.ty0 == 1) {
        sorted_[cursor[size_t(rg.ty0 * tilesX + rg.tx0)]++] = chunk.samples[i];
        continue;
      }
      for (int ty = rg.ty0; ty < rg.ty1; ++ty)
        for (int tx = rg.tx0; tx < rg.tx1; ++tx) sorted_[cursor[size_t(ty * tilesX + tx)]++] = chunk.samples[i];
    }
  });

  for (size_t s = 0; s < segments; ++s) {
    stats_.sampleInvalid.Merge(segInvalid_[s]);
    stats_.samplesZeroed += segZeroed_[s];
  }
}

void TileScheduler::AddSplats(const SampleChunk& chunk) {
  const Bounds2i cpb = film_.GetCroppedPixelBounds();
  const FilmSettings& s = film_.Settings();
  const bool clamp = std::isfinite(s.maxSampleLuminance);
  for (size_t i = 0; i < chunk.splats.size(); ++i) {
    const Record& rec = chunk.splats[i];
    float v[3];
    const int cls = ClassifySplat(rec, v, s.header.color);
    if (cls >= 0) {
      const uint64_t index = chunk.firstSplat + i;
      stats_.splatInvalid.Add(cls, index);
      // Negative-luminance splats are dropped as pbrt-v3 does, unless --negative error.
      const InvalidPolicy policy = cls != kInvalidNegative ? s.invalid
                                   : s.negative == InvalidPolicy::Error ? InvalidPolicy::Error
                                                                        : InvalidPolicy::Drop;
      if (policy == InvalidPolicy::Error) throw InputError(InvalidMessage("splat", cls, index));
      continue;  // pbrt-v3 drops these (film.cpp 145-156); "zero" would add nothing either
    }
    // pbrt-v3 film.cpp 159-160: Floor(p), no half-pixel shift; ignored outside the crop.
    const float fx = std::floor(rec.px), fy = std::floor(rec.py);
    if (!(fx >= float(cpb.pMin.x) && fx < float(cpb.pMax.x) && fy >= float(cpb.pMin.y) &&
          fy < float(cpb.pMax.y))) {
      ++stats_.splatsOutside;
      continue;
    }
    if (clamp) {
      const float y = Luminance(v, s.header.color);
      if (y > s.maxSampleLuminance) {
        const float k = s.maxSampleLuminance / y;
        for (float& c : v) c *= k;
      }
    }
    film_.AddSplat({int(fx), int(fy)}, v);
  }
}

void TileScheduler::AddChunk(SampleChunk& chunk) {
  stats_.samples += chunk.samples.size();
  stats_.splats += chunk.splats.size();
  if (!chunk.samples.empty()) {
    // Enough records per segment that binning is worth a thread.
    const size_t segments = std::max<size_t>(1, std::min<size_t>(size_t(threads_), chunk.samples.size() / 4096));
    auto t0 = std::chrono::steady_clock::now();
    Bin(chunk, segments);
    auto t1 = std::chrono::steady_clock::now();
    stats_.binSeconds += std::chrono::duration<double>(t1 - t0).count();
    const Record* recs = sorted_.data();
    ParallelFor(threads_, activeTiles_.size(), [&](size_t k) {
      const int t = activeTiles_[k];
      TileJob job = jobTemplate_;
      job.tile = film_.TileBounds(t);
      job.pixels = film_.TilePixels(t);
      AddSamplesToTile(job, recs + tileStart_[size_t(t)], tileStart_[size_t(t) + 1] - tileStart_[size_t(t)]);
    });
    stats_.splatSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  if (!chunk.splats.empty()) {
    auto t2 = std::chrono::steady_clock::now();
    AddSplats(chunk);
    stats_.splatsSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t2).count();
  }
}

}  // namespace pbrtfilm
