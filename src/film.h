// The film: pbrt-v3's Film and FilmTile, rebuilt for determinism and precision.
//
// Conventions: bounds half-open; pixel centres at +0.5; y down; all sums in
// double. Accumulators live in 64x64 tiles over croppedPixelBounds, one
// contiguous 136 KiB block per tile (it stays in a core's L2 while the tile's
// records are splatted): four planes (r, g, b in the dump's colour space, then
// the weight sum), each 64 rows of kTileRowStride doubles (64 pixels + 4 of
// padding, so the splat loop can add four pixels of a row at a time without a
// tail), planes 8 doubles apart more than their size so that the same pixel of
// two planes never shares a 4 KiB page offset (no false store-to-load
// dependencies between the plane updates). A film shorter than 64 rows has
// one row of tiles holding only its rows (PlaneStride(): rows * kTileRowStride
// + 8), so a 2^20 x 1 film costs 38 MiB, not 2.3 GB. A worker that owns a tile touches only that block and
// no other worker writes it: no locks and no merge step, and each pixel sums
// its samples in dump order, whatever the thread count or chunk size.
#pragma once
#include <atomic>
#include <memory>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "filter_table.h"
#include "huge_buffer.h"
#include "samples.h"

namespace pbrtfilm {

constexpr int kTileShift = 6;
constexpr int kTileSize = 1 << kTileShift;                          // 64
constexpr int kTileRowStride = kTileSize + 4;                       // doubles per plane row
constexpr int kTilePlane = kTileSize * kTileRowStride + 8;          // doubles per plane
constexpr size_t kTileDoubles = size_t(4) * size_t(kTilePlane);     // per tile, 4 planes
// Filters with negative lobes get extra planes: 4 = sum of max(w, 0) (to
// detect fragile pixels), and with --negative-lobes positive 5..7 = the
// r, g, b sums through the positive part of the filter. Statistics (--aov
// count/variance, --partial) add four more at StatsPlane(): the number of
// samples whose footprint reached the pixel, sum w^2, sum w^2 Y, sum w^2 Y^2
// (Y the luminance of L * weight).
enum class LobePolicy { Pbrt, Positive };
const char* LobePolicyName(LobePolicy p);

// Film::Film (film.cpp 55-59) and Film::GetSampleBounds (film.cpp 80-86).
Bounds2i CroppedPixelBounds(Point2i fullResolution, const std::array<float, 4>& crop);
Bounds2i SampleBounds(const Bounds2i& croppedPixelBounds, Point2f radius);

// What happens to a bad record. Keep applies to negative L/weight only (pbrt-v3
// adds them like any other sample; they are still counted).
enum class InvalidPolicy { Drop, Zero, Error, Keep };
const char* InvalidPolicyName(InvalidPolicy p);

// Classes of bad records, counted separately.
enum InvalidClass : int {
  kInvalidNaN = 0,      // NaN in pFilm, L or weight
  kInvalidInf = 1,      // +-Inf in pFilm, L or weight
  kInvalidNegative = 2, // a negative L channel or weight (splats: negative luminance)
  kInvalidOutside = 3,  // out of reach, not invalid: its footprint (pbrt-v3's float rule, footprint.h) reaches
                        // no pixel of the chosen filter and crop (a dump padded for a wider filter, a crop, or
                        // 1e30); counted, never warned about, never an --invalid error
  kInvalidClasses = 4
};
const char* InvalidClassName(int c);

struct InvalidStats {
  static constexpr size_t kFirst = 5;  // record indices kept per class
  uint64_t count[kInvalidClasses] = {0, 0, 0, 0};
  std::vector<uint64_t> first[kInvalidClasses];
  void Add(int cls, uint64_t index) {
    ++count[cls];
    if (first[cls].size() < kFirst) first[cls].push_back(index);
  }
  void Merge(const InvalidStats& o);
  // the invalid ones: non-finite, negative (out of reach is not invalid)
  uint64_t Total() const { return count[0] + count[1] + count[2]; }
  uint64_t OutOfReach() const { return count[kInvalidOutside]; }
};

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

// Classifies one camera sample; returns -1 if it is valid.
int ClassifySample(const Record& r, const Bounds2i& croppedPixelBounds, Point2f radius);
// Classifies one splat (after v = L * weight) as pbrt-v3 Film::AddSplat does.
int ClassifySplat(const Record& r, float v[3], ColorSpace color);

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
  // Planes per tile: 4 (r, g, b, w), 5 (+ sum of max(w,0)) or 8 (+ positive-part r, g, b).
  int Planes() const { return planes_; }
  size_t TileDoubles() const { return size_t(planes_) * planeStride_; }
  // Doubles from one plane of a tile to the next: kTilePlane, or less for a
  // film shorter than a tile (its tiles hold only its rows).
  size_t PlaneStride() const { return planeStride_; }
  static int TileRowsFor(const Bounds2i& cropped);
  static size_t PlaneStrideFor(const Bounds2i& cropped);
  // True if some filter weight is negative (Mitchell, sinc): fragile pixels are possible.
  bool HasNegativeLobes() const { return lobePlanes_ > 0; }
  int LobePlanes() const { return lobePlanes_; }  // 0, 1 or 4
  bool HasStats() const { return settings_.stats; }
  int StatsPlane() const { return 4 + lobePlanes_; }  // first of the four statistics planes
  // Adds `v` to plane k of pixel p, or to splat channel c (merging partial films).
  void AddToPlane(Point2i p, int k, double v);
  void AddToSplat(Point2i p, int c, double v);

  // Accumulators of pixel p of croppedPixelBounds: r, g, b, weight sum.
  std::array<double, 4> PixelSums(Point2i p) const;
  // Plane `k` of pixel p (k < Planes()).
  double PlaneValue(Point2i p, int k) const;

  // pbrt-v3 Film::AddSplat, serial, in dump order. v is L * weight.
  void AddSplat(Point2i pixel, const float v[3]);
  bool HasSplats() const { return !splat_.empty(); }
  const double* SplatSums(Point2i p) const;

  // Bytes the accumulators need for these settings (checked before allocating).
  static uint64_t RequiredBytes(const Bounds2i& cropped, int planes = 4);

 private:
  FilmSettings settings_;
  FilterTable table_;
  Bounds2i croppedPixelBounds_, sampleBounds_;
  int tilesX_ = 0, tilesY_ = 0;
  int planes_ = 4, lobePlanes_ = 0;
  size_t planeStride_ = size_t(kTilePlane);
  size_t PixelOffset(Point2i p) const;  // plane 0 of pixel p in acc_
  HugeBuffer<double> acc_;     // tile-major, 4 doubles per pixel, zeroed, 64-byte aligned
  HugeBuffer<double> splat_;   // row-major over croppedPixelBounds, 3 per pixel; empty until a splat
  std::unique_ptr<std::atomic<uint8_t>[]> touched_;  // per tile: a record (or a merged part) reached it
};

struct DevelopOptions {
  float splatScale = 1.f;
  float scale = 1.f;
  int threads = 1;  // rows are developed in parallel; the result does not depend on it
};

// The developed image: croppedPixelBounds, row-major, RGB float.
struct Image {
  Point2i fullResolution;
  Bounds2i dataWindow;
  std::vector<float, DefaultInitAllocator<float>> rgb;  // every value written by its producer
  int Width() const { return dataWindow.Width(); }
  int Height() const { return dataWindow.Height(); }
};

struct DevelopStats {
  uint64_t zeroWeightPixels = 0;      // no sample reached them
  uint64_t negativeWeightPixels = 0;  // negative weight sum (negative lobes)
  uint64_t fragilePixels = 0;         // weight sum <= 0 or small against the sum of |w|
  uint64_t fragileRepaired = 0;       // --negative-lobes positive: developed from the positive part
  uint64_t fragileUnresolved = 0;     // ... but no positive weight reached them (written as 0)
};

// pbrt-v3 Film::WriteImage (film.cpp 169-211) per pixel:
//   out = scale * (max(0, M_xyz2rgb * M_rgb2xyz * sum / wsum) + splatScale * splats)
// with the division and clamp only when wsum != 0.
Image Develop(const Film& film, const DevelopOptions& opts, DevelopStats* stats = nullptr);
// Rows [y0, y1) of the developed image (image coordinates inside the cropped
// pixel bounds) into `out` (width * 3 floats per row), the same values as
// Develop; `stats` gets those rows' counts added. Tiles no record reached are
// not read (their pixels are 0 plus their splats).
void DevelopRows(const Film& film, const DevelopOptions& opts, int y0, int y1, float* out, DevelopStats* stats);

// Extra channels over croppedPixelBounds, row-major: "weight" (the filter
// weight sum), "count" (samples whose footprint reached the pixel), "variance"
// (of the pixel's luminance estimate, see docs/MERGING.md); the last two need
// the statistics planes.
std::vector<float> AovChannel(const Film& film, const std::string& name);

}  // namespace pbrtfilm
