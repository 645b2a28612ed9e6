// --precision pbrt-v3: pbrt-v3's own float film, replayed, so that pbrtfilm
// reproduces the image a pbrt-v3 render wrote bit for bit
// (shared/FILM_SEMANTICS.md sections 5-9, in pbrt-v3's float arithmetic).
//
// A dump recorded from pbrt-v3 has one block of camera samples per FilmTile,
// in merge order. Each such block is built as a FilmTile (float contribSum
// and filterWeightSum, pbrt-v3's 16-bin table and index math, the luminance
// clamp) and merged into the film in file order (float RGB -> XYZ of the
// tile's sums, added to float film sums). A block whose samples do not all
// lie in one 16 x 16 tile of the sample bounds (any other renderer's dump, a
// JSON dump) is tiled as pbrt-v3's SamplerIntegrator::Render tiles the sample
// bounds: each sample goes to the FilmTile of its pixel floor(pFilm), in dump
// order, and those tiles are merged after the blocks, in tile order (row by
// row). Splats are added in file order in float (Film::AddSplat), and the
// image is developed with pbrt-v3's float WriteImage (XYZ -> RGB, 1 / weight
// sum, max(0, .), splat scale, scale).
//
// Tiles are built on the worker threads and merged in a fixed order, so the
// bits do not depend on the thread count. Memory: the film's float sums, the
// fallback tiles (allocated when first reached), and one chunk of records.
#pragma once
#include "image/develop.h"
#include "film/film.h"
#include "dump/sample_reader.h"
#include "film/tile_scheduler.h"

namespace pbrtfilm {

struct ReplayOptions {
  FilmSettings film;          // header, crop, filter (table 16), clamp, policies
  float splatScale = 1.f, scale = 1.f;
  int threads = 1;
};

struct ReplayResult {
  Image image;
  SchedulerStats stats;
  DevelopStats develop;
  uint64_t tileBlocks = 0;      // blocks built as pbrt-v3 FilmTiles
  uint64_t fallbackBlocks = 0;  // blocks tiled by the sample's pixel
  uint64_t fallbackTiles = 0;   // FilmTiles made for them
};

// Reads `src` to the end. Throws PolicyError (completed by the caller) for a
// record refused by --invalid error / --negative error.
ReplayResult ReplayPbrtV3(SampleSource& src, const ReplayOptions& opts, uint64_t firstSample = 0,
                          const std::vector<InputInfo>* inputs = nullptr);

}  // namespace pbrtfilm
