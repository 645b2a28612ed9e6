// Micro-benchmark of the accumulate kernel alone, on data hot in cache: one 64x64
// tile, 8 samples per pixel in pixel order (as a tile-ordered dump), repeated.
//   kernel_bench [filter] [portable|avx2] [ordered|shuffled] [reps]
// The environment's engine options apply as in pbrtfilm (PBRTFILM_KERNEL,
// PBRTFILM_FAST_PATHS=0); the second argument overrides the kernel.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "film/accumulate_kernel.h"
#include "film/engine_options.h"
#include "filter/filter_table.h"
#include "dump/samples.h"
#include "film/tile_layout.h"

using namespace pbrtfilm;

int main(int argc, char** argv) {
  const std::string name = argc > 1 ? argv[1] : "gaussian";
  EngineOptions engine = EngineOptions::FromEnvironment();
  if (argc > 2) engine.kernel = RequireKernelIsa(std::string(argv[2]) == "avx2" ? KernelIsa::AVX2 : KernelIsa::Portable);
  FilterTable table = FilterTable::Make(DefaultFilterParams(ParseFilterKind(name)), 16);
  std::vector<double> pixels(size_t(TilePlanes(kLobePlanesWeight, false)) * kTilePlane + 8);
  double* px = reinterpret_cast<double*>((reinterpret_cast<uintptr_t>(pixels.data()) + 31) & ~uintptr_t(31));
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Record> recs;
  for (int y = 0; y < kTileSize; ++y)
    for (int x = 0; x < kTileSize; ++x)
      for (int s = 0; s < 8; ++s) recs.push_back(Record{x + u(rng), y + u(rng), {u(rng), u(rng), u(rng)}, 1.f});
  if (argc > 3 && std::string(argv[3]) == "shuffled") std::shuffle(recs.begin(), recs.end(), rng);
  TileJob job;
  job.table = &table;
  job.tile = {{0, 0}, {kTileSize, kTileSize}};
  job.pixels = px;
  job.planeStride = kTilePlane;
  job.lobePlanes = (name == "sinc" || name == "mitchell") ? 1 : 0;
  // as TileScheduler: a table of ones (box) takes the unit-weight path unless PBRTFILM_FAST_PATHS=0
  job.unitWeights = table.UnitWeights();
  job.kernel = engine.kernel;
  job.fastPaths = engine.fastPaths;
  const int reps = argc > 4 ? std::atoi(argv[4]) : 200;
  std::vector<uint32_t> index(recs.size());
  for (size_t i = 0; i < index.size(); ++i) index[i] = uint32_t(i);
  auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) AddSamplesToTile(job, recs.data(), index.data(), recs.size());
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%-9s %-8s %.2f ns/record (checksum %g)\n", name.c_str(), KernelIsaName(job.kernel),
              s * 1e9 / (double(reps) * double(recs.size())), px[0]);
}
