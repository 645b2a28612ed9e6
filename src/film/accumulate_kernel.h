// The accumulate kernel, the hot loop: FilmTile::AddSample (pbrt-v3 film.h
// 121-161) for a list of camera samples into one 64x64 tile of double
// accumulators. Two builds of the same source: portable (the compiler's
// baseline ISA) and AVX2 (x86-64 only, chosen at run time when the CPU has it). No FMA contraction anywhere, so
// both give the same bits; the job says which one runs (TileJob::kernel,
// from EngineOptions: --kernel, PBRTFILM_KERNEL).
#pragma once
#include <cstddef>
#include <cstdint>

#include "film/engine_options.h"
#include "filter/filter_table.h"
#include "base/geometry.h"
#include "dump/samples.h"

namespace pbrtfilm {

struct TileJob {
  const FilterTable* table = nullptr;
  Bounds2i tile;                // pixels this job may write
  double* pixels = nullptr;     // the tile's block: planes of Film::TileRows() rows x kTileRowStride doubles
  size_t planeStride = 0;       // doubles from one plane to the next (Film::PlaneStride())
  bool clampLuminance = false;  // maxSampleLuminance finite
  float maxSampleLuminance = 0;
  ColorSpace color = ColorSpace::RGB;
  int lobePlanes = 0;           // 0, 1 (+ sum of max(w,0)) or 4 (+ positive-part r, g, b)
  bool stats = false;           // + count, sum w^2, sum w^2 Y, sum w^2 Y^2 after the lobe planes
  bool floatAccumulation = false;  // --precision float: pbrt-v3's float sums (for comparisons)
  bool unitWeights = false;     // every table entry is 1 (box): the weights need no lookup
  // How to run it (EngineOptions); the results are identical either way.
  KernelIsa kernel = BestKernelIsa();  // must be available (RequireKernelIsa)
  // The fast paths the kernel may take when the job allows (unit weights:
  // no weight arithmetic, runs of records on one pixel summed in registers);
  // off, the general path (tests compare the two, benchmarks measure the gain).
  bool fastPaths = true;
};

// Adds records base[index[0]], ..., base[index[n - 1]] to the job's tile, in
// that order; base[0..n) when index is null.
void AddSamplesToTile(const TileJob& job, const Record* base, const uint32_t* index, size_t n);

// Its builds (accumulate_kernel_portable.cpp, accumulate_kernel_avx2.cpp: one
// translation unit per ISA), for AddSamplesToTile to choose from.
void AddSamplesPortable(const TileJob& job, const Record* base, const uint32_t* index, size_t n);
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
void AddSamplesAvx2(const TileJob& job, const Record* base, const uint32_t* index, size_t n);
#endif


}  // namespace pbrtfilm
