// The film: pbrt-v3's Film and FilmTile, rebuilt for determinism and precision.
//
// Conventions: bounds half-open; pixel centres at +0.5; y down; all sums in
// double. Accumulators live in 64x64 tiles over croppedPixelBounds, one
// contiguous block per tile of one plane per quantity (tile_layout.h: r, g, b
// in the dump's colour space, the weight sum, the lobe and statistics planes).
// A film shorter than 64 rows has one row of tiles holding only its rows, so
// a 2^20 x 1 film costs 38 MiB, not 2.3 GB. A worker that owns a tile touches
// only that block and no other worker writes it: no locks and no merge step,
// and each pixel sums its samples in dump order, whatever the thread count or
// chunk size. Developing the film is develop.h.
#pragma once
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>

#include "filter/filter_table.h"
#include "base/geometry.h"
#include "base/huge_buffer.h"
#include "dump/samples.h"
#include "film/tile_layout.h"
#include "dump/validity.h"

namespace pbrtfilm {

// Filters with negative lobes get extra planes (tile_layout.h): the sum of
// max(w, 0) (to detect fragile pixels), and with --negative-lobes positive
// the r, g, b sums through the positive part of the filter.
enum class LobePolicy { Pbrt, Positive };
const char* LobePolicyName(LobePolicy p);

// Film::Film (film.cpp 55-59) and Film::GetSampleBounds (film.cpp 80-86).
Bounds2i CroppedPixelBounds(Point2i fullResolution, const std::array<float, 4>& crop);
Bounds2i SampleBounds(const Bounds2i& croppedPixelBounds, Point2f radius);

struct FilmSettings {
  Header header;                        // resolution, colour (crop already applied)
  std::array<float, 4> crop = {0, 1, 0, 1};
  FilterParams filter;
  int tableSize = 16;                   // 0 = exact
  float maxSampleLuminance = std::numeric_limits<float>::infinity();
  InvalidPolicy invalid = InvalidPolicy::Drop;   // NaN, Inf, outside the sample bounds
  InvalidPolicy negative = InvalidPolicy::Keep;  // negative L channel or weight
  LobePolicy lobes = LobePolicy::Pbrt;           // pixels whose weight sum is near zero or negative
  double lobeThreshold = 1e-2;                   // fragile: sum w <= 0 or |sum w| < t * sum |w|
  bool stats = false;                            // keep the statistics planes
  bool floatAccumulation = false;                // --precision float: sums rounded to float, as pbrt-v3
  // Pixel bounds given directly (merging partial films); empty: from `crop`.
  Bounds2i cropPixels;
};

class Film {
 public:
  explicit Film(const FilmSettings& s);

  const FilmSettings& Settings() const { return settings_; }
  const FilterTable& Table() const { return table_; }
  Point2i FullResolution() const { return settings_.header.fullResolution; }
  const Bounds2i& GetCroppedPixelBounds() const { return croppedPixelBounds_; }
  const Bounds2i& GetSampleBounds() const { return sampleBounds_; }

  int TilesX() const { return tilesX_; }
  int TilesY() const { return tilesY_; }
  int TileCount() const { return tilesX_ * tilesY_; }
  Bounds2i TileBounds(int tile) const;
  // The write path: marks the tile as reached (develop skips the others,
  // whose memory, an untouched anonymous mapping, is never faulted in).
  double* TilePixels(int tile) {
    touched_[size_t(tile)].store(1, std::memory_order_relaxed);
    return acc_.data() + size_t(tile) * TileDoubles();
  }
  bool TileTouched(int tile) const { return touched_[size_t(tile)].load(std::memory_order_relaxed) != 0; }
  const double* TilePixels(int tile) const { return acc_.data() + size_t(tile) * TileDoubles(); }
  // Planes per tile (tile_layout.h): 4 (r, g, b, w), + the lobe planes, + the statistics planes.
  int Planes() const { return planes_; }
  size_t TileDoubles() const { return size_t(planes_) * planeStride_; }
  // Doubles from one plane of a tile to the next: kTilePlane, or less for a
  // film shorter than a tile (its tiles hold only its rows).
  size_t PlaneStride() const { return planeStride_; }
  static int TileRowsFor(const Bounds2i& cropped);
  static size_t PlaneStrideFor(const Bounds2i& cropped);
  // True if some filter weight is negative (Mitchell, sinc): fragile pixels are possible.
  bool HasNegativeLobes() const { return lobePlanes_ > 0; }
  int LobePlanes() const { return lobePlanes_; }  // 0, kLobePlanesWeight or kLobePlanesPositive
  bool HasStats() const { return settings_.stats; }
  int StatsPlane() const { return pbrtfilm::StatsPlane(lobePlanes_); }  // first of the four statistics planes
  // Adds `v` to plane k of pixel p, or to splat channel c (merging partial films).
  void AddToPlane(Point2i p, int k, double v);
  void AddToSplat(Point2i p, int c, double v);

  // Accumulators of pixel p of croppedPixelBounds: r, g, b, weight sum (indexed by TilePlane).
  std::array<double, 4> PixelSums(Point2i p) const;
  // Plane `k` of pixel p (k < Planes()).
  double PlaneValue(Point2i p, int k) const;

  // pbrt-v3 Film::AddSplat, serial, in dump order. v is L * weight.
  void AddSplat(Point2i pixel, const float v[3]);
  bool HasSplats() const { return !splat_.empty(); }
  const double* SplatSums(Point2i p) const;

  // Bytes the accumulators need for these settings (checked before allocating).
  static uint64_t RequiredBytes(const Bounds2i& cropped, int planes = kBasePlanes);

 private:
  FilmSettings settings_;
  FilterTable table_;
  Bounds2i croppedPixelBounds_, sampleBounds_;
  int tilesX_ = 0, tilesY_ = 0;
  int planes_ = kBasePlanes, lobePlanes_ = 0;
  size_t planeStride_ = size_t(kTilePlane);
  size_t PixelOffset(Point2i p) const;  // plane 0 of pixel p in acc_
  HugeBuffer<double> acc_;     // tile-major, Planes() planes per tile, zeroed, 64-byte aligned
  HugeBuffer<double> splat_;   // row-major over croppedPixelBounds, 3 per pixel; empty until a splat
  std::unique_ptr<std::atomic<uint8_t>[]> touched_;  // per tile: a record (or a merged part) reached it
};

}  // namespace pbrtfilm
