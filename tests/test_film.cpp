#include <catch2/catch.hpp>

#include <algorithm>

#include <cmath>
#include <cstring>
#include <random>

#include "base/color.h"
#include "image/develop.h"
#include "film/engine_options.h"
#include "base/errors.h"
#include "film/film.h"
#include "test_util.h"
#include "film/tile_scheduler.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

FilmSettings Settings(int w, int h, FilterKind k, std::array<float, 4> crop = {0, 1, 0, 1}, int table = 16) {
  FilmSettings s;
  s.header.fullResolution = {w, h};
  s.crop = crop;
  s.filter = DefaultFilterParams(k);
  s.tableSize = table;
  return s;
}

// Runs samples through the tiled pipeline in chunks of `chunk` records.
void Run(Film& film, std::vector<Record> samples, int threads, size_t chunk, std::vector<Record> splats = {},
         SchedulerStats* stats = nullptr, const EngineOptions& engine = EngineOptions()) {
  TileScheduler sched(film, threads, engine);
  for (size_t i = 0; i < std::max(samples.size(), size_t(1)); i += chunk) {
    SampleChunk c;
    c.samples.assign(samples.begin() + long(std::min(i, samples.size())),
                     samples.begin() + long(std::min(samples.size(), i + chunk)));
    c.firstSample = i;
    if (i == 0) c.splats.assign(splats.begin(), splats.end());
    sched.AddChunk(c);
  }
  if (stats) *stats = sched.Stats();
}

Record Rec(float x, float y, float L = 1.f, float w = 1.f) { return MakeRecord(x, y, L, w); }

}  // namespace

TEST_CASE("croppedPixelBounds and sample bounds follow pbrt-v3", "[film]") {
  Bounds2i c = CroppedPixelBounds({333, 250}, {0.2f, 0.7f, 0.3f, 0.9f});
  CHECK(c.pMin.x == 67);
  CHECK(c.pMax.x == 234);
  CHECK(c.pMin.y == 75);
  CHECK(c.pMax.y == 225);
  Bounds2i full = CroppedPixelBounds({1920, 1080}, {0, 1, 0, 1});
  Bounds2i g = SampleBounds(full, {2, 2});
  CHECK(g.pMin.x == -2);
  CHECK(g.pMax.x == 1922);
  CHECK(g.pMax.y == 1082);
  Bounds2i b = SampleBounds(full, {0.5f, 0.5f});
  CHECK(b == full);
  Bounds2i s = SampleBounds(full, {4, 4});
  CHECK(s.pMin.x == -4);
  CHECK(s.pMax.x == 1924);
  Bounds2i t = SampleBounds(c, {1.5f, 1.f});  // case C of the reference data
  CHECK(t.pMin.x == 66);
  CHECK(t.pMax.x == 235);
  CHECK(t.pMin.y == 74);
  CHECK(t.pMax.y == 226);
}

TEST_CASE("box r=0.5: a sample on a pixel edge reaches both pixels, x = W the last", "[film]") {
  Film film(Settings(8, 4, FilterKind::Box));
  Run(film, {Rec(3.f, 1.5f, 2.f), Rec(8.f, 2.5f, 5.f)}, 1, 100);
  CHECK(film.PixelSums({2, 1})[3] == 1.0);
  CHECK(film.PixelSums({3, 1})[3] == 1.0);
  CHECK(film.PixelSums({2, 1})[0] == 2.0);
  CHECK(film.PixelSums({4, 1})[3] == 0.0);
  CHECK(film.PixelSums({7, 2})[3] == 1.0);
  CHECK(film.PixelSums({7, 2})[1] == 5.0);
}

TEST_CASE("the sample weight scales L only, not the weight sum", "[film]") {
  Film film(Settings(4, 4, FilterKind::Box));
  Run(film, {Rec(1.5f, 1.5f, 2.f, 0.25f)}, 1, 10);
  CHECK(film.PixelSums({1, 1})[0] == 0.5);
  CHECK(film.PixelSums({1, 1})[3] == 1.0);
}

TEST_CASE("gaussian: the pixel at distance exactly r gets bin 15", "[film]") {
  Film film(Settings(16, 16, FilterKind::Gaussian));
  Run(film, {Rec(8.5f, 8.5f)}, 1, 10);  // pFD = (8, 8): pixels 6..10 in x
  const FilterTable& t = film.Table();
  CHECK(film.PixelSums({6, 8})[3] == double(t.tx[15] * t.ty[0]));
  CHECK(film.PixelSums({10, 10})[3] == double(t.tx[15] * t.ty[15]));
  CHECK(film.PixelSums({5, 8})[3] == 0.0);
  CHECK(film.PixelSums({8, 8})[3] == double(t.tx[0] * t.ty[0]));
}

TEST_CASE("tiled pipeline equals the brute-force film bit for bit", "[film][pipeline]") {
  struct Case {
    FilterKind k;
    std::array<float, 4> crop;
    int table;
    Point2f radius;
  };
  const Case cases[] = {
      {FilterKind::Box, {0, 1, 0, 1}, 16, {0.5f, 0.5f}},
      {FilterKind::Gaussian, {0, 1, 0, 1}, 16, {2, 2}},
      {FilterKind::Mitchell, {0.1f, 0.8f, 0.25f, 0.9f}, 16, {2, 2}},
      {FilterKind::Sinc, {0, 1, 0, 1}, 64, {4, 4}},
      {FilterKind::Triangle, {0.2f, 0.7f, 0.3f, 0.9f}, 0, {1.5f, 1.f}},
      {FilterKind::Gaussian, {0, 1, 0, 1}, 16, {20.f, 3.f}},  // radius larger than a tile
  };
  for (const Case& c : cases)
    for (Listing listing : {Listing::Auto, Listing::Index, Listing::Copy})
    for (bool fast : {true, false}) {
      // 150 x 90: several 64x64 tiles, so footprints cross tile edges
      FilmSettings s = Settings(150, 90, c.k, c.crop, c.table);
      s.filter.radius = c.radius;
      if (!fast && c.k != FilterKind::Box) continue;  // the fast paths only concern unit weights
      CAPTURE(FilterName(c.k), c.table, c.radius.x, fast, int(listing));
      EngineOptions engine;
      engine.fastPaths = fast;
      engine.listing = listing;
      Film film(s);
      auto samples = RandomSamples(film.GetSampleBounds(), 8000, 7);
      // runs of samples in one pixel, pixel after pixel (an ordered dump), some on pixel edges
      std::mt19937 rng(5);
      std::uniform_real_distribution<float> u(0.f, 1.f);
      for (int y = 50; y < 80; ++y)
        for (int x = 40; x < 100; ++x)
          for (int k = 0; k < 5; ++k)
            samples.push_back(Rec(k == 4 ? float(x) : x + u(rng), y + u(rng), u(rng) * 4, 0.5f + u(rng)));
      // exact pixel edges and the far edge of the sample bounds
      samples.push_back(Rec(10.f, 10.f, 3.f));
      samples.push_back(Rec(16.f, 16.f, 1.f));
      samples.push_back(Rec(64.f, 63.5f, 2.f));
      samples.push_back(Rec(float(film.GetSampleBounds().pMax.x), 5.f, 1.f));
      Run(film, samples, 2, 1777, {}, nullptr, engine);
      BruteFilm ref(s, samples);
      const Bounds2i b = film.GetCroppedPixelBounds();
      size_t mismatches = 0;
      for (int y = b.pMin.y; y < b.pMax.y; ++y)
        for (int x = b.pMin.x; x < b.pMax.x; ++x)
          for (int k = 0; k < 4; ++k) mismatches += film.PixelSums({x, y})[k] != ref.At(x, y)[k];
      CHECK(mismatches == 0);
    }
}

TEST_CASE("box: the unit-weight path equals the general path, luminance clamp included", "[film][pipeline]") {
  FilmSettings s = Settings(150, 90, FilterKind::Box);
  s.maxSampleLuminance = 3.f;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Record> samples = RandomSamples(SampleBounds(CroppedPixelBounds({150, 90}, s.crop), s.filter.radius), 5000, 12);
  for (int y = 0; y < 90; ++y)  // runs of 7 per pixel, some on pixel edges, L up to 8 (clamped above 3)
    for (int x = 0; x < 150; ++x)
      for (int k = 0; k < 7; ++k)
        samples.push_back(Rec(k == 6 ? float(x) : x + u(rng), k == 5 ? float(y) : y + u(rng), 8 * u(rng), 0.5f + u(rng)));
  std::vector<KernelIsa> kernels = {KernelIsa::Portable};
  if (KernelIsaAvailable(KernelIsa::AVX2)) kernels.push_back(KernelIsa::AVX2);
  for (KernelIsa k : kernels) {
    CAPTURE(KernelIsaName(k));
    EngineOptions engine;
    engine.kernel = k;
    engine.fastPaths = false;
    Film general(s);
    Run(general, samples, 2, 3001, {}, nullptr, engine);
    engine.fastPaths = true;
    Film fast(s);
    Run(fast, samples, 2, 3001, {}, nullptr, engine);
    size_t mismatches = 0, clamped = 0;
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 150; ++x)
        for (int c = 0; c < 4; ++c) mismatches += fast.PixelSums({x, y})[c] != general.PixelSums({x, y})[c];
    for (const Record& r : samples) clamped += Luminance(r.L, ColorSpace::RGB) > 3.f;
    CHECK(clamped > 1000);
    CHECK(mismatches == 0);
  }
}

TEST_CASE("pixels are bit-identical for every thread count, chunk size and kernel", "[film][pipeline]") {
  // 200 x 140: 4 x 3 tiles, so tiles are accumulated in parallel
  FilmSettings s = Settings(200, 140, FilterKind::Sinc);
  auto samples = RandomSamples(SampleBounds(CroppedPixelBounds({200, 140}, s.crop), s.filter.radius), 60000, 3);
  std::vector<Record> splats = RandomSamples(CroppedPixelBounds({200, 140}, s.crop), 500, 4);
  Film ref(s);
  Run(ref, samples, 1, samples.size(), splats);
  Image a = Develop(ref, {});
  std::vector<KernelIsa> kernels = {KernelIsa::Portable};
  if (KernelIsaAvailable(KernelIsa::AVX2)) kernels.push_back(KernelIsa::AVX2);
  for (KernelIsa k : kernels)
    for (int threads : {1, 2, 3, 8})
      for (size_t chunk : {size_t(997), size_t(8192), samples.size()})
        for (Listing listing : {Listing::Index, Listing::Copy}) {
          CAPTURE(KernelIsaName(k), threads, chunk, int(listing));
          EngineOptions engine;
          engine.kernel = k;
          engine.listing = listing;
          Film f(s);
          Run(f, samples, threads, chunk, splats, nullptr, engine);
          Image b = Develop(f, {});
          REQUIRE(a.rgb.size() == b.rgb.size());
          CHECK(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0);
        }
}

TEST_CASE("develop follows WriteImage: normalise, clamp at 0, splats after, then scale", "[film]") {
  FilmSettings s = Settings(4, 1, FilterKind::Box);
  Film film(s);
  Record sp = Rec(0.25f, 0.5f, 2.f);
  Run(film, {Rec(1.5f, 0.5f, 3.f), Rec(1.5f, 0.5f, 1.f)}, 1, 10, {sp, Rec(9.f, 0.5f, 1.f)});
  Image img = Develop(film, {0.5f, 2.f});
  // pixel 1: mean 2, through the XYZ round trip (~1e-6)
  CHECK(img.rgb[3] == Approx(4.0).epsilon(2e-6));
  // pixel 0: no samples, splat 2 * splatScale 0.5 * scale 2
  CHECK(img.rgb[0] == Approx(2.0).epsilon(2e-6));
  CHECK(img.rgb[6] == 0.f);
}

TEST_CASE("develop: a tile no record reached gives what a reached pixel of weight 0 gives, bit for bit", "[film]") {
  // 130 x 3: tiles 0 and 2 reached, tile 1 (pixels 64..127) not; a negative
  // scale makes the zeros -0.f, which a plain memset would get wrong
  for (int splats = 0; splats < 2; ++splats) {
    CAPTURE(splats);
    FilmSettings s = Settings(130, 3, FilterKind::Box);
    Film film(s);
    std::vector<Record> sp;
    if (splats) sp = {Rec(70.5f, 1.5f, 2.f), Rec(5.5f, 0.5f, 1.f)};
    Run(film, {Rec(1.5f, 0.5f, 3.f), Rec(129.5f, 2.5f, 1.f)}, 1, 10, sp);
    CHECK(film.TileTouched(0));
    CHECK(!film.TileTouched(1));
    DevelopStats st;
    const Image img = Develop(film, {0.5f, -2.f}, &st);
    CHECK(st.zeroWeightPixels == 130 * 3 - 2);
    const float zero = -0.f;
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 130; ++x) {
        if ((x == 1 && y == 0) || (x == 129 && y == 2) || (splats && ((x == 70 && y == 1) || (x == 5 && y == 0))))
          continue;
        for (int c = 0; c < 3; ++c) {
          const float v = img.rgb[(size_t(y) * 130 + size_t(x)) * 3 + size_t(c)];
          CAPTURE(x, y, c);
          CHECK(std::memcmp(&v, &zero, sizeof v) == 0);  // reached (tiles 0, 2) or not (tile 1): the same bits
        }
      }
    if (splats) CHECK(img.rgb[(130 + 70) * 3] == Approx(-2.0).epsilon(2e-6));  // splat 2 * 0.5 * -2, in tile 1
  }
}

TEST_CASE("luminance clamp applies to L before the sample weight", "[film]") {
  FilmSettings s = Settings(2, 2, FilterKind::Box);
  s.maxSampleLuminance = 5.f;
  Film film(s);
  Record r = Rec(0.5f, 0.5f, 100.f, 2.f);
  Run(film, {r}, 1, 10);
  const double lum = double(0.212671f + 0.715160f + 0.072169f) * film.PixelSums({0, 0})[0];
  CHECK(lum == Approx(10.0).epsilon(1e-5));  // clamped to 5, then weight 2
}

TEST_CASE("invalid samples are counted exactly and clean pixels are unchanged", "[film][invalid]") {
  FilmSettings s = Settings(32, 32, FilterKind::Gaussian);
  Film clean(s);
  auto samples = RandomSamples(clean.GetSampleBounds(), 4000, 11);
  std::vector<Record> dirty = samples;
  auto insert = [&](size_t at, Record r) { dirty.insert(dirty.begin() + long(at), r); };
  Record nanL = Rec(5.5f, 5.5f, NAN), infW = Rec(6.f, 7.f, 1.f, INFINITY), neg = Rec(3.f, 3.f, -1.f);
  Record far = Rec(1e30f, 2.f), nanP = Rec(NAN, 4.f);
  insert(10, nanL);
  insert(100, infW);
  insert(1000, neg);
  insert(2000, far);
  insert(3000, nanP);
  Run(clean, samples, 2, 1000);
  s.negative = InvalidPolicy::Drop;
  Film f(s);
  SchedulerStats st;
  Run(f, dirty, 2, 1000, {}, &st);
  CHECK(st.sampleInvalid.count[kInvalidNaN] == 2);
  CHECK(st.sampleInvalid.count[kInvalidInf] == 1);
  CHECK(st.sampleInvalid.count[kInvalidNegative] == 1);
  // Out of reach: far, and the samples near the edge of the (rounded-out)
  // sample bounds whose footprint misses every pixel, found here by trying
  // every pixel against pbrt-v3's closed support in float (pFD - r <= x <= pFD + r).
  const Bounds2i cpb = f.GetCroppedPixelBounds();
  const Point2f rad = s.filter.radius;
  auto reaches = [&](const Record& q) {
    if (!std::isfinite(q.px) || !std::isfinite(q.py) || std::abs(q.px) > 1e9f) return false;
    const float dx = q.px - 0.5f, dy = q.py - 0.5f;
    bool rx = false, ry = false;
    for (int x = cpb.pMin.x; x < cpb.pMax.x; ++x) rx |= float(x) >= dx - rad.x && float(x) <= dx + rad.x;
    for (int y = cpb.pMin.y; y < cpb.pMax.y; ++y) ry |= float(y) >= dy - rad.y && float(y) <= dy + rad.y;
    return rx && ry;
  };
  std::vector<uint64_t> unreached;
  for (size_t i = 0; i < dirty.size(); ++i)
    if (std::isfinite(dirty[i].L[0]) && std::isfinite(dirty[i].weight) && !std::isnan(dirty[i].px) && !reaches(dirty[i]))
      unreached.push_back(i);
  CHECK(unreached.size() > 10);  // the random samples fill the sample bounds, edges included
  CHECK(std::find(unreached.begin(), unreached.end(), 2000) != unreached.end());
  CHECK(st.sampleInvalid.count[kInvalidOutside] == unreached.size());
  CHECK(st.samplesZeroed == 0);
  CHECK(st.sampleInvalid.first[kInvalidNaN] == std::vector<uint64_t>{10, 3000});
  unreached.resize(std::min<size_t>(unreached.size(), InvalidStats::kFirst));
  CHECK(st.sampleInvalid.first[kInvalidOutside] == unreached);
  Image a = Develop(clean, {}), b = Develop(f, {});
  CHECK(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0);

  // pbrt-v3's policy: L = 0, filter weight kept (the pixel darkens)
  s.invalid = InvalidPolicy::Zero;
  Film z(s);
  Run(z, {Rec(5.5f, 5.5f, 1.f), Rec(5.5f, 5.5f, NAN)}, 1, 10, {}, &st);
  CHECK(st.samplesZeroed == 1);
  CHECK(z.PixelSums({5, 5})[0] * 2 == Approx(z.PixelSums({5, 5})[3]));

  s.invalid = InvalidPolicy::Error;
  Film e(s);
  CHECK_THROWS_WITH(Run(e, dirty, 2, 1000), Catch::Contains("camera sample (record index 10") && Catch::Contains("NaN in pFilm, L or weight, and --invalid error is set"));

  // Negative L is kept by default (pbrt-v3's film adds it) but counted.
  FilmSettings k = Settings(32, 32, FilterKind::Box);
  Film kf(k);
  Run(kf, {Rec(3.5f, 3.5f, -2.f)}, 1, 10, {}, &st);
  CHECK(st.sampleInvalid.count[kInvalidNegative] == 1);
  CHECK(kf.PixelSums({3, 3})[0] == -2.0);
}
