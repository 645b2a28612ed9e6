// The layout of a film tile's accumulators (film.h): 64x64 pixels over
// croppedPixelBounds, one contiguous block per tile (136 KiB for the four
// base planes: it stays in a core's L2 while the tile's records are
// accumulated), holding one plane of doubles per quantity. Each plane is 64
// rows of kTileRowStride doubles (64 pixels + 4 of padding, so the kernel can
// add four pixels of a row at a time without a tail); planes are 8 doubles
// apart more than their size so that the same pixel of two planes never
// shares a 4 KiB page offset (no false store-to-load dependencies between the
// plane updates). A film shorter than 64 rows has one row of tiles holding
// only its rows (Film::PlaneStride(): rows * kTileRowStride + 8).
#pragma once
#include <cstddef>

namespace pbrtfilm {

constexpr int kTileShift = 6;
constexpr int kTileSize = 1 << kTileShift;                  // 64
constexpr int kTileRowStride = kTileSize + 4;               // doubles per plane row
constexpr int kTilePlane = kTileSize * kTileRowStride + 8;  // doubles per plane

// The planes of a tile, in order. Every film has the four base planes: r, g,
// b (in the dump's colour space; consecutive, so channel c is kPlaneR + c)
// and the weight sum. A filter with negative lobes adds its lobe planes
// (Film::LobePlanes()): the sum of max(w, 0), and with --negative-lobes
// positive also the r, g, b sums through the positive part of the filter.
enum TilePlane : int {
  kPlaneR = 0,
  kPlaneG = 1,
  kPlaneB = 2,
  kPlaneWeight = 3,
  kPlanePositiveWeight = 4,  // lobe planes >= kLobePlanesWeight
  kPlanePositiveR = 5,       // lobe planes == kLobePlanesPositive
  kPlanePositiveG = 6,
  kPlanePositiveB = 7,
};
constexpr int kBasePlanes = 4;           // r, g, b, weight
constexpr int kLobePlanesWeight = 1;     // negative lobes: kPlanePositiveWeight
constexpr int kLobePlanesPositive = 4;   // --negative-lobes positive: kPlanePositiveWeight .. kPlanePositiveB

// Statistics (--aov count/variance, --partial) add four planes after the
// lobe planes, at StatsPlane(lobePlanes) + one of these: the number of
// samples whose footprint reached the pixel, sum w^2, sum w^2 Y, sum w^2 Y^2
// (Y the luminance of L * weight).
enum StatsOffset : int {
  kStatCount = 0,
  kStatW2 = 1,
  kStatW2Y = 2,
  kStatW2YY = 3,
};
constexpr int kStatsPlanes = 4;

// The first statistics plane of a film with `lobePlanes` lobe planes (0, 1 or 4).
constexpr int StatsPlane(int lobePlanes) { return kBasePlanes + lobePlanes; }
// Planes per tile.
constexpr int TilePlanes(int lobePlanes, bool stats) { return StatsPlane(lobePlanes) + (stats ? kStatsPlanes : 0); }

constexpr size_t kTileDoubles = size_t(kBasePlanes) * size_t(kTilePlane);  // per tile, the base planes

}  // namespace pbrtfilm
