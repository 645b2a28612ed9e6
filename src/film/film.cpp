#include "film/film.h"

#include <algorithm>
#include <cmath>

#include "base/errors.h"

namespace pbrtfilm {

Bounds2i CroppedPixelBounds(Point2i res, const std::array<float, 4>& c) {
  // pbrt-v3 film.cpp 55-59: int * float in float, then ceil.
  Bounds2i b;
  b.pMin = {int(std::ceil(float(res.x) * c[0])), int(std::ceil(float(res.y) * c[2]))};
  b.pMax = {int(std::ceil(float(res.x) * c[1])), int(std::ceil(float(res.y) * c[3]))};
  return b;
}

Bounds2i SampleBounds(const Bounds2i& cpb, Point2f r) {
  // pbrt-v3 film.cpp 80-86: Floor(pMin + 0.5 - r), Ceil(pMax - 0.5 + r), in float.
  Bounds2i b;
  b.pMin = {int(std::floor((float(cpb.pMin.x) + 0.5f) - r.x)), int(std::floor((float(cpb.pMin.y) + 0.5f) - r.y))};
  b.pMax = {int(std::ceil((float(cpb.pMax.x) - 0.5f) + r.x)), int(std::ceil((float(cpb.pMax.y) - 0.5f) + r.y))};
  return b;
}

const char* LobePolicyName(LobePolicy p) { return p == LobePolicy::Positive ? "positive" : "pbrt"; }

int Film::TileRowsFor(const Bounds2i& cpb) { return std::max(1, std::min(kTileSize, cpb.Height())); }

size_t Film::PlaneStrideFor(const Bounds2i& cpb) {
  // kTilePlane for films of 64 rows or more; a shorter film has one row of
  // tiles with only its own rows (a 2^20 x 1 film: 76 doubles a plane, not 4360)
  return size_t(TileRowsFor(cpb)) * size_t(kTileRowStride) + 8;
}

uint64_t Film::RequiredBytes(const Bounds2i& cpb, int planes) {
  uint64_t tx = (uint64_t(cpb.Width()) + kTileSize - 1) / kTileSize;
  uint64_t ty = (uint64_t(cpb.Height()) + kTileSize - 1) / kTileSize;
  return tx * ty * uint64_t(planes) * uint64_t(PlaneStrideFor(cpb)) * sizeof(double);
}

Film::Film(const FilmSettings& s) : settings_(s), table_(FilterTable::Make(s.filter, s.tableSize)) {
  croppedPixelBounds_ = s.cropPixels.Empty() ? CroppedPixelBounds(s.header.fullResolution, s.crop) : s.cropPixels;
  if (croppedPixelBounds_.Empty()) throw UsageError("the crop window covers no pixel");
  sampleBounds_ = SampleBounds(croppedPixelBounds_, s.filter.radius);
  tilesX_ = (croppedPixelBounds_.Width() + kTileSize - 1) / kTileSize;
  tilesY_ = (croppedPixelBounds_.Height() + kTileSize - 1) / kTileSize;
  bool negative = false;
  if (s.tableSize > 0) {
    for (float v : table_.tx) negative |= v < 0;
    for (float v : table_.ty) negative |= v < 0;
  } else {
    negative = SpecOf(s.filter.kind).negativeLobes;
  }
  lobePlanes_ = !negative ? 0 : s.lobes == LobePolicy::Positive ? kLobePlanesPositive : kLobePlanesWeight;
  planes_ = TilePlanes(lobePlanes_, s.stats);
  planeStride_ = PlaneStrideFor(croppedPixelBounds_);
  acc_ = HugeBuffer<double>(RequiredBytes(croppedPixelBounds_, planes_) / sizeof(double));
  touched_.reset(new std::atomic<uint8_t>[size_t(TileCount())]);
  for (int t = 0; t < TileCount(); ++t) touched_[size_t(t)].store(0, std::memory_order_relaxed);
}

Bounds2i Film::TileBounds(int tile) const {
  const int tx = tile % tilesX_, ty = tile / tilesX_;
  Bounds2i b;
  b.pMin = {croppedPixelBounds_.pMin.x + tx * kTileSize, croppedPixelBounds_.pMin.y + ty * kTileSize};
  b.pMax = {std::min(b.pMin.x + kTileSize, croppedPixelBounds_.pMax.x),
            std::min(b.pMin.y + kTileSize, croppedPixelBounds_.pMax.y)};
  return b;
}

size_t Film::PixelOffset(Point2i p) const {
  const int lx = p.x - croppedPixelBounds_.pMin.x, ly = p.y - croppedPixelBounds_.pMin.y;
  const int tile = (ly / kTileSize) * tilesX_ + lx / kTileSize;
  return size_t(tile) * TileDoubles() + size_t((ly % kTileSize) * kTileRowStride + lx % kTileSize);
}

std::array<double, 4> Film::PixelSums(Point2i p) const {
  const double* t = acc_.data() + PixelOffset(p);
  return {t[kPlaneR * planeStride_], t[kPlaneG * planeStride_], t[kPlaneB * planeStride_], t[kPlaneWeight * planeStride_]};
}

double Film::PlaneValue(Point2i p, int k) const { return acc_[PixelOffset(p) + size_t(k) * planeStride_]; }

void Film::AddToPlane(Point2i p, int k, double v) {
  const int lx = p.x - croppedPixelBounds_.pMin.x, ly = p.y - croppedPixelBounds_.pMin.y;
  touched_[size_t((ly / kTileSize) * tilesX_ + lx / kTileSize)].store(1, std::memory_order_relaxed);
  acc_[PixelOffset(p) + size_t(k) * planeStride_] += v;
}

void Film::AddToSplat(Point2i p, int c, double v) {
  if (splat_.empty()) splat_ = HugeBuffer<double>(size_t(croppedPixelBounds_.Area()) * 3);
  const size_t i = size_t(p.y - croppedPixelBounds_.pMin.y) * size_t(croppedPixelBounds_.Width()) +
                   size_t(p.x - croppedPixelBounds_.pMin.x);
  splat_[i * 3 + size_t(c)] += v;
}

void Film::AddSplat(Point2i p, const float v[3]) {
  for (int c = 0; c < 3; ++c) AddToSplat(p, c, double(v[c]));
}

const double* Film::SplatSums(Point2i p) const {
  if (splat_.empty()) return nullptr;
  const size_t i = size_t(p.y - croppedPixelBounds_.pMin.y) * size_t(croppedPixelBounds_.Width()) +
                   size_t(p.x - croppedPixelBounds_.pMin.x);
  return splat_.data() + i * 3;
}

}  // namespace pbrtfilm
