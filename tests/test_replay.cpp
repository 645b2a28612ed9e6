// --precision pbrt-v3 (src/pipeline/replay.h) on dumps that are not pbrt-v3
// recordings: a dump whose blocks are pbrt-v3's tiles in tile order, the
// same records as one block, and as JSON give the same bits (blocks that are
// tiles are FilmTiles merged in file order; other records are tiled by their
// pixel and merged in tile order), for any thread count and chunking.
#include <catch2/catch.hpp>

#include <cstring>
#include <limits>
#include <random>

#include "tools/explain.h"
#include "tools/info.h"
#include "pipeline/reconstruct.h"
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

// One verdict per record on every path (validity.h RecordAction): each record
// class as a camera sample and as a splat, under every --invalid x --negative
// policy, through the default film, the pbrt-v3 replay, explain and info. The
// expected verdict is written out here (not taken from the library), and each
// path's image must equal that path's image of the dump the verdict describes:
// the bad record left out (drop), made black with weight 0 (zero) or kept.
namespace {

enum class Expect { Add, Zero, Drop, Stop };

struct BadRecord {
  const char* name;
  int cls;  // InvalidClass
  Record rec;
};

ReconstructOptions PolicyRun(const std::string& in, InvalidPolicy inv, InvalidPolicy neg, bool replay) {
  ReconstructOptions o;
  o.read.inputs = {in};
  o.film.filter = DefaultFilterParams(FilterKind::Gaussian);
  o.film.invalid = inv;
  o.film.negative = neg;
  o.film.pbrtReplay = replay;
  o.read.threads = 2;
  o.report.quiet = true;
  o.develop.splatScale = 0.5f;
  return o;
}

}  // namespace

TEST_CASE("every policy x record class gives one verdict on every path", "[replay]") {
  Header h;
  h.fullResolution = {12, 10};
  const std::vector<Record> good = RandomSamples({{0, 0}, {12, 10}}, 600, 11, 2.f);  // all in reach
  const std::vector<Record> goodSplats = RandomSamples({{0, 0}, {12, 10}}, 40, 12, 1.f);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const Point2i pixel{5, 4};  // where the bad record lands (explain looks there)
  const std::vector<BadRecord> bad = {
      {"nan", kInvalidNaN, MakeRecord(5.4f, 4.6f, nan, 1.f)},
      {"inf", kInvalidInf, MakeRecord(5.4f, 4.6f, inf, 1.f)},
      {"negative", kInvalidNegative, MakeRecord(5.4f, 4.6f, -3.f, 1.f)},
      {"outside", kInvalidOutside, MakeRecord(-40.f, 4.6f, 1.f, 1.f)},
  };
  const InvalidPolicy invalids[] = {InvalidPolicy::Drop, InvalidPolicy::Zero, InvalidPolicy::Error};
  const InvalidPolicy negatives[] = {InvalidPolicy::Keep, InvalidPolicy::Drop, InvalidPolicy::Zero,
                                     InvalidPolicy::Error};
  auto byPolicy = [](InvalidPolicy p) {
    return p == InvalidPolicy::Error ? Expect::Stop
           : p == InvalidPolicy::Keep ? Expect::Add
           : p == InvalidPolicy::Zero ? Expect::Zero
                                      : Expect::Drop;
  };
  for (const BadRecord& b : bad)
    for (int asSplat = 0; asSplat < 2; ++asSplat) {
      if (asSplat && b.cls == kInvalidOutside) continue;  // a splat has no footprint: outside the crop is counted apart
      // camera samples 0-16, the middle block (the bad record, or what the
      // verdict makes of it), samples 17-599; the splats in one block. The
      // replay merges pbrt-v3's tiles block by block, so a record left out
      // must not move the others to other blocks.
      auto dump = [&](const std::vector<Record>& midSamples, const std::vector<Record>& splats) {
        std::string d = BinaryHeader(h) + BinaryBlock(1, {good.begin(), good.begin() + 17});
        if (!midSamples.empty()) d += BinaryBlock(1, midSamples);
        return d + BinaryBlock(1, {good.begin() + 17, good.end()}) + BinaryBlock(2, splats);
      };
      std::vector<Record> p = goodSplats;
      if (asSplat) p.insert(p.begin() + 17, b.rec);
      const std::string in = TempPath(std::string("pol-") + b.name + (asSplat ? "-splat" : "") + ".bin");
      WriteFile(in, dump(asSplat ? std::vector<Record>{} : std::vector<Record>{b.rec}, p));
      for (InvalidPolicy inv : invalids)
        for (InvalidPolicy neg : negatives) {
          CAPTURE(b.name, asSplat, InvalidPolicyName(inv), InvalidPolicyName(neg));
          const InvalidPolicy mine = b.cls == kInvalidNegative ? neg : inv;
          Expect e = b.cls == kInvalidOutside ? Expect::Drop : byPolicy(mine);
          if (asSplat && e != Expect::Stop) e = Expect::Drop;  // pbrt-v3 drops every bad splat
          // the dump the verdict describes
          std::vector<Record> mid;
          if (e == Expect::Add || e == Expect::Zero) {
            Record r = b.rec;
            if (e == Expect::Zero) r.L[0] = r.L[1] = r.L[2] = r.weight = 0.f;
            mid.push_back(r);
          }
          const std::string want = TempPath(std::string("pol-want-") + b.name + (asSplat ? "-splat" : "") + ".bin");
          WriteFile(want, dump(mid, goodSplats));
          for (bool replay : {false, true}) {
            CAPTURE(replay);
            const ReconstructOptions o = PolicyRun(in, inv, neg, replay);
            if (e == Expect::Stop) {
              CHECK_THROWS_WITH(Reconstruct(o), Catch::Contains(asSplat ? "splat (record index 17" : "camera sample (record index 17") &&
                                                    Catch::Contains(b.cls == kInvalidNegative ? "--negative error" : "--invalid error"));
              continue;
            }
            const ReconstructResult got = Reconstruct(o);
            ReconstructOptions wo = PolicyRun(want, InvalidPolicy::Drop, InvalidPolicy::Keep, replay);
            const ReconstructResult ref = Reconstruct(wo);
            CHECK(got.image.rgb == ref.image.rgb);  // bit for bit
            const InvalidStats& st = asSplat ? got.stats.splatInvalid : got.stats.sampleInvalid;
            CHECK(st.count[b.cls] == 1);
            CHECK(got.stats.samplesZeroed == (e == Expect::Zero ? 1u : 0u));
          }
          // explain: the same verdict, and the pixel's value as the default film's
          ExplainOptions x;
          x.rec = PolicyRun(in, inv, neg, false);
          x.pixels = {pixel};
          x.top = 3;
          if (e == Expect::Stop) {
            CHECK_THROWS_WITH(Explain(x), Catch::Contains(asSplat ? "splat (record index 17" : "camera sample (record index 17"));
          } else {
            ExplainOptions xw = x;
            xw.rec.read.inputs = {want};
            xw.rec.film.invalid = InvalidPolicy::Drop;
            xw.rec.film.negative = InvalidPolicy::Keep;
            const auto ex = Explain(x), exw = Explain(xw);
            REQUIRE(ex.size() == 1);
            REQUIRE(exw.size() == 1);
            for (int k = 0; k < 3; ++k) CHECK(ex[0].value[k] == exw[0].value[k]);
            CHECK(ex[0].samples == exw[0].samples);
            CHECK(ex[0].splats == exw[0].splats);
          }
        }
      // info counts the record in its class, whatever the policy
      const DumpInfo d = ComputeInfo({in}, ReaderOptions{}, [](const Header&) {
        return InfoFilter{DefaultFilterParams(FilterKind::Gaussian), "option"};
      });
      CHECK((asSplat ? d.splatInvalid : d.sampleInvalid).count[b.cls] == 1);
    }
}

TEST_CASE("replay: pixels whose float sums overflow are counted; the image stays pbrt-v3's", "[replay]") {
  Header h;
  h.fullResolution = {4, 4};
  std::vector<Record> s = RandomSamples({{0, 0}, {4, 4}}, 64, 3, 1.f);
  s.push_back(MakeRecord(2.5f, 1.5f, 3e38f, 1.f));  // two of them: 6e38 overflows a float sum
  s.push_back(MakeRecord(2.4f, 1.6f, 3e38f, 1.f));
  const std::string in = TempPath("overflow.bin");
  WriteFile(in, BinaryDump(h, s));
  ReconstructOptions o;
  o.read.inputs = {in};
  o.film.filter = DefaultFilterParams(FilterKind::Box);
  o.report.quiet = true;
  o.film.pbrtReplay = true;
  const ReconstructResult r = Reconstruct(o);
  CHECK(r.develop.overflowPixels == 1);
  const float* px = &r.image.rgb[(1 * 4 + 2) * 3];
  const bool trueMean = std::isfinite(px[1]) && px[1] > 1e30f;
  CHECK_FALSE(trueMean);  // pbrt-v3's inf or 0, not the mean
  o.film.pbrtReplay = false;  // the default sums exactly: no overflow, the true mean
  const ReconstructResult d = Reconstruct(o);
  CHECK(d.develop.overflowPixels == 0);
  const float* dp = &d.image.rgb[(1 * 4 + 2) * 3];
  CHECK(std::isfinite(dp[1]));
  CHECK(dp[1] > 1e37f);  // 6e38 over a handful of samples
}
