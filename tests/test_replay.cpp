// --precision pbrt-v3 (src/replay.h) on dumps that are not pbrt-v3
// recordings: a dump whose blocks are pbrt-v3's tiles in tile order, the
// same records as one block, and as JSON give the same bits (blocks that are
// tiles are FilmTiles merged in file order; other records are tiled by their
// pixel and merged in tile order), for any thread count and chunking.
#include <catch2/catch.hpp>

#include <cstring>
#include <random>

#include "reconstruct.h"
#include "test_util.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

std::vector<float> Replay(const std::string& in, int threads, size_t chunk, FilterKind k) {
  ReconstructOptions o;
  o.read.inputs = {in};
  o.film.filter = DefaultFilterParams(k);
  o.film.pbrtReplay = true;
  o.read.threads = threads;
  o.read.chunkRecords = chunk;
  o.report.quiet = true;
  o.develop.splatScale = 0.5f;
  ReconstructResult r = Reconstruct(o);
  return std::vector<float>(r.image.rgb.begin(), r.image.rgb.end());
}

}  // namespace

TEST_CASE("replay: tile blocks, one block and JSON agree bit for bit", "[replay]") {
  for (FilterKind k : {FilterKind::Gaussian, FilterKind::Mitchell, FilterKind::Box}) {
    CAPTURE(FilterName(k));
    Header h;
    h.fullResolution = {37, 29};
    const Bounds2i cpb = CroppedPixelBounds(h.fullResolution, h.cropWindow);
    const Bounds2i sb = SampleBounds(cpb, DefaultFilterParams(k).radius);
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    // pbrt-v3's order: tiles of 16 x 16 pixels of the sample bounds, row by row; pixels row-major; 4 spp
    std::vector<std::vector<Record>> tiles;
    for (int ty = sb.pMin.y; ty < sb.pMax.y; ty += 16)
      for (int tx = sb.pMin.x; tx < sb.pMax.x; tx += 16) {
        tiles.emplace_back();
        for (int y = ty; y < std::min(ty + 16, sb.pMax.y); ++y)
          for (int x = tx; x < std::min(tx + 16, sb.pMax.x); ++x)
            for (int s = 0; s < 4; ++s)
              tiles.back().push_back(MakeRecord(float(x) + u(rng), float(y) + u(rng), 10 * u(rng) * u(rng), 1.f));
      }
    std::vector<Record> all, splats;
    for (auto& t : tiles) all.insert(all.end(), t.begin(), t.end());
    for (int i = 0; i < 300; ++i) splats.push_back(MakeRecord(u(rng) * 37, u(rng) * 29, u(rng), 1.f));
    std::string tiled = BinaryHeader(h);
    for (auto& t : tiles) tiled += BinaryBlock(1, t);
    tiled += BinaryBlock(2, splats);
    WriteFile(TempPath("replay-tiles.bin"), tiled);
    WriteFile(TempPath("replay-one.bin"), BinaryHeader(h) + BinaryBlock(1, all) + BinaryBlock(2, splats));
    WriteFile(TempPath("replay.json"), JsonDump(h, all, splats));
    const std::vector<float> a = Replay(TempPath("replay-tiles.bin"), 1, 1 << 20, k);
    REQUIRE(a.size() == size_t(37 * 29 * 3));
    for (const std::string& in : {TempPath("replay-tiles.bin"), TempPath("replay-one.bin"), TempPath("replay.json")})
      for (int threads : {1, 3})
        for (size_t chunk : {size_t(1 << 20), size_t(777)}) {
          CAPTURE(in, threads, chunk);
          const std::vector<float> b = Replay(in, threads, chunk, k);
          CHECK(std::memcmp(a.data(), b.data(), a.size() * 4) == 0);
        }
    // and it is pbrt-v3's float film, not the exact default: they differ in the last bits
    ReconstructOptions d;
    d.read.inputs = {TempPath("replay-tiles.bin")};
    d.film.filter = DefaultFilterParams(k);
    d.report.quiet = true;
    d.develop.splatScale = 0.5f;
    const ReconstructResult e = Reconstruct(d);
    size_t differ = 0;
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      differ += a[i] != e.image.rgb[i];
      if (e.image.rgb[i] > 1e-3f) worst = std::max(worst, std::abs(double(a[i]) - e.image.rgb[i]) / e.image.rgb[i]);
    }
    CHECK(differ > 0);
    CHECK(worst < 2e-5);
  }
}

TEST_CASE("replay: options it does not have are refused", "[replay]") {
  ReconstructOptions o;
  o.read.inputs = {"x.bin"};
  o.film.pbrtReplay = true;
  o.write.partial = true;
  CHECK_THROWS_WITH(o.Validate(), Catch::Contains("no partial films"));
  o.write.partial = false;
  o.film.tableSize = 0;
  CHECK_THROWS_WITH(o.Validate(), Catch::Contains("16-bin"));
}
