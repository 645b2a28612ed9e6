// Stress tests with known answers (issue: accurate under stress). Each prints
// its error figures for pbrtfilm and for a float accumulation like pbrt-v3's,
// so docs/ACCURACY.md can quote them (ctest -V -R stress).
#include <catch2/catch.hpp>

#include <cfloat>
#include <cmath>
#include <cstdio>

#include "base/color.h"
#include "image/develop.h"
#include "film/film.h"
#include "test_util.h"
#include "film/tile_scheduler.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

FilmSettings Box(int w, int h) {
  FilmSettings s;
  s.header.fullResolution = {w, h};
  s.filter = DefaultFilterParams(FilterKind::Box);
  return s;
}

void Feed(Film& film, const std::vector<Record>& recs, size_t chunk = 1 << 16, int threads = 2) {
  TileScheduler sched(film, threads);
  for (size_t i = 0; i < recs.size(); i += chunk) {
    SampleChunk c;
    c.samples.assign(recs.begin() + long(i), recs.begin() + long(std::min(recs.size(), i + chunk)));
    c.firstSample = i;
    sched.AddChunk(c);
  }
}

// What develop does to a constant colour: nothing (an RGB dump's weighted
// mean is its pixel; no colour round trip).
double Developed(double c) { return c; }

Record R(float x, float y, float L, float w = 1.f) { return MakeRecord(x, y, L, w); }

}  // namespace

TEST_CASE("1e7 samples of a constant in one pixel stay exact to 1e-9", "[stress]") {
  const float c = 0.7f;
  std::vector<Record> recs(10000000);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.001f, 0.999f);
  for (auto& r : recs) r = R(2.f + u(rng), 3.f + u(rng), c);
  Film film(Box(8, 8));
  Feed(film, recs, 1 << 20);
  // the accumulators' mean (the image itself is float, one more rounding)
  const double got = film.PixelSums({2, 3})[0] / film.PixelSums({2, 3})[3], want = double(c);
  const double rel = std::abs(got - want) / want;
  // pbrt-v3: float sums of L * w and of w
  float fs = 0, fw = 0;
  for (size_t i = 0; i < recs.size(); ++i) {
    fs += c * 1.f;
    fw += 1.f;
  }
  const double frel = std::abs(double(fs / fw) - double(c)) / double(c);
  std::printf("stress constant-1e7: pbrtfilm rel err %.3g, float accumulation rel err %.3g (float weight sum %g)\n",
              rel, frel, double(fw));
  CHECK(film.PixelSums({2, 3})[3] == 1e7);
  CHECK(rel <= 1e-9);

  // 1e7 samples of varying L and weight through a Gaussian: against a long double reference
  FilmSettings g = Box(8, 8);
  g.filter = DefaultFilterParams(FilterKind::Gaussian);
  Film gf(g);
  std::uniform_real_distribution<float> l(0.f, 10.f);
  long double num = 0, den = 0;
  float fnum = 0, fden = 0;
  for (auto& r : recs) {
    r = R(3.f + u(rng), 4.f + u(rng), l(rng), 0.5f + u(rng));
    const float dx = r.px - 0.5f, dy = r.py - 0.5f;
    const FilterTable& t = gf.Table();
    const float w = t.Weight(0, 3, dx) * t.Weight(1, 4, dy);  // pixel (3, 4)
    num += (long double)r.L[0] * r.weight * w;
    den += w;
    fnum += r.L[0] * r.weight * w;
    fden += w;
  }
  Feed(gf, recs, 1 << 20);
  const auto ps = gf.PixelSums({3, 4});
  const double ref = double(num / den);
  const double grel = std::abs(ps[0] / ps[3] - ref) / ref, gfrel = std::abs(double(fnum / fden) - ref) / ref;
  std::printf("stress gaussian-1e7 varying L: pbrtfilm rel err %.3g, float accumulation rel err %.3g\n", grel, gfrel);
  CHECK(grel <= 1e-9);
}

TEST_CASE("values from 1e-30 to 1e30 in one dump, and mixed in one pixel", "[stress]") {
  std::vector<Record> recs;
  std::vector<double> want;
  int k = 0;
  for (int e = -30; e <= 30; e += 5, ++k) {
    const float v = std::pow(10.f, float(e));
    for (int s = 0; s < 64; ++s) recs.push_back(R(float(k) + 0.1f + 0.8f * float(s) / 64, 0.5f, v));
    want.push_back(double(v));
  }
  // one pixel: 1000 samples of 1e-30 and one of 1e30
  for (int s = 0; s < 1000; ++s) recs.push_back(R(0.5f, 1.5f, 1e-30f));
  recs.push_back(R(0.5f, 1.5f, 1e30f));
  Film film(Box(16, 2));
  Feed(film, recs);
  Image img = Develop(film, {});
  double worst = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    const double got = img.rgb[i * 3], ref = Developed(want[i]);
    worst = std::max(worst, std::abs(got - ref) / ref);
  }
  const double mixRef = Developed((1000.0 * double(1e-30f) + double(1e30f)) / 1001.0);
  const double mix = std::abs(double(img.rgb[16 * 3]) - mixRef) / mixRef;
  // float products L * w * f overflow nowhere here; the float sum of 1e30 and 1e-30 loses the small ones
  std::printf("stress range-1e-30..1e30: worst rel err %.3g over 13 decades; mixed pixel rel err %.3g\n", worst, mix);
  CHECK(worst <= 1e-7);  // the result is a float: one float rounding
  CHECK(mix <= 1e-7);
}

TEST_CASE("products cannot overflow for finite inputs up to float max", "[stress]") {
  Film film(Box(2, 1));
  Feed(film, {R(0.5f, 0.5f, FLT_MAX, FLT_MAX), R(0.5f, 0.5f, FLT_MAX, FLT_MAX)});
  // L * weight = 1.16e77 per sample: fine in double, inf in float
  const double sum = film.PixelSums({0, 0})[0];
  CHECK(std::isfinite(sum));
  CHECK(sum == Approx(2.0 * double(FLT_MAX) * double(FLT_MAX)).epsilon(1e-15));
  const float pbrt = FLT_MAX * FLT_MAX;
  std::printf("stress overflow: pbrtfilm sum %.4g (finite), float product %g\n", sum, double(pbrt));
}

TEST_CASE("denormal inputs give exact results", "[stress]") {
  const float d = 1e-40f;  // below FLT_MIN: denormal
  REQUIRE(std::fpclassify(d) == FP_SUBNORMAL);
  std::vector<Record> recs;
  for (int s = 0; s < 1000; ++s) recs.push_back(R(1.5f, 0.5f, d));
  Film film(Box(4, 1));
  Feed(film, recs);
  const double mean = film.PixelSums({1, 0})[0] / film.PixelSums({1, 0})[3];
  std::printf("stress denormal: mean %.6g, want %.6g, rel err %.3g\n", mean, double(d),
              std::abs(mean - double(d)) / double(d));
  CHECK(mean == Approx(double(d)).epsilon(1e-12));
}

TEST_CASE("samples on pixel and tile edges and at the far edge of the radius", "[stress]") {
  // box r = 0.5: x = 16 is both a pixel edge and the tile edge: pixels 15 (tile 0) and 16 (tile 1)
  Film box(Box(40, 40));
  Feed(box, {R(16.f, 16.f, 1.f), R(32.f, 5.5f, 2.f)});
  for (int y : {15, 16})
    for (int x : {15, 16}) CHECK(box.PixelSums({x, y})[3] == 1.0);
  CHECK(box.PixelSums({31, 5})[0] == 2.0);
  CHECK(box.PixelSums({32, 5})[0] == 2.0);
  CHECK(box.PixelSums({14, 16})[3] == 0.0);
  // gaussian r = 2: a pixel centre exactly r away is inside the (closed) support, at bin 15
  FilmSettings g = Box(40, 40);
  g.filter = DefaultFilterParams(FilterKind::Gaussian);
  Film gf(g);
  Feed(gf, {R(16.5f, 16.5f, 1.f)});
  const FilterTable& t = gf.Table();
  CHECK(gf.PixelSums({14, 16})[3] == double(t.tx[15] * t.ty[0]));
  CHECK(gf.PixelSums({18, 18})[3] == double(t.tx[15] * t.ty[15]));
  CHECK(gf.PixelSums({13, 16})[3] == 0.0);
  CHECK(gf.PixelSums({19, 16})[3] == 0.0);
}

TEST_CASE("a radius larger than a tile reaches pixels three tiles away", "[stress]") {
  FilmSettings s = Box(100, 20);
  s.filter = DefaultFilterParams(FilterKind::Triangle);
  s.filter.radius = {40.f, 1.f};
  Film film(s);
  Feed(film, {R(50.5f, 10.5f, 1.f)});
  // triangle weight at distance d: (40 - d) table-quantised; the support is |x - 50| <= 40
  CHECK(film.PixelSums({10, 10})[3] > 0.0);
  CHECK(film.PixelSums({90, 10})[3] > 0.0);
  CHECK(film.PixelSums({9, 10})[3] == 0.0);
  CHECK(film.PixelSums({91, 10})[3] == 0.0);
}

TEST_CASE("negative lobes: a sparse grid under Mitchell gives known fragile pixels", "[stress][lobes]") {
  // Samples only at the centres of pixels (4i, 4j). With pbrt-v3's Mitchell
  // table an offset of 1 pixel falls in bin 8 (positive) and an offset of 2 in
  // bin 15 (negative lobe). Per axis a pixel's factor is negative iff it sits
  // 2 pixels from the sample lines on that axis, so the weight sum is negative
  // iff exactly one of x mod 4, y mod 4 is 2.
  for (LobePolicy policy : {LobePolicy::Pbrt, LobePolicy::Positive}) {
    FilmSettings s = Box(48, 48);
    s.filter = DefaultFilterParams(FilterKind::Mitchell);
    s.lobes = policy;
    Film film(s);
    REQUIRE(film.Table().tx[8] > 0);
    REQUIRE(film.Table().tx[15] < 0);
    std::vector<Record> recs;
    for (int y = 0; y < 48; y += 4)
      for (int x = 0; x < 48; x += 4) recs.push_back(R(float(x) + 0.5f, float(y) + 0.5f, (x / 4 + y / 4) % 2 ? 1.f : 0.25f));
    Feed(film, recs);
    DevelopStats st;
    Image img = Develop(film, {}, &st);
    int expectNeg = 0, gotNeg = 0, mismatch = 0;
    for (int y = 4; y < 44; ++y)  // away from the image border
      for (int x = 4; x < 44; ++x) {
        const bool negative = (x % 4 == 2) != (y % 4 == 2);
        expectNeg += negative;
        const bool isNeg = film.PixelSums({x, y})[3] < 0;
        gotNeg += isNeg;
        mismatch += negative != isNeg;
      }
    std::printf("stress lobes (%s): %d interior pixels with negative weight sum (expected %d), %llu fragile in all, "
                "%llu repaired\n",
                LobePolicyName(policy), gotNeg, expectNeg, (unsigned long long)st.fragilePixels,
                (unsigned long long)st.fragileRepaired);
    CHECK(mismatch == 0);
    CHECK(expectNeg == 10 * 10 * 6);  // per 4x4 cell: 3 + 3
    CHECK(st.fragilePixels >= uint64_t(expectNeg));
    if (policy == LobePolicy::Positive) {
      // a negative-sum pixel only saw negative weights: nothing positive to develop, written as 0
      CHECK(st.fragileUnresolved >= uint64_t(expectNeg));
      CHECK(img.rgb[(4 * 48 + 6) * 3] == 0.f);
    } else {
      // pbrt-v3: the negative sum flips the sign back to a positive value
      CHECK(img.rgb[(4 * 48 + 6) * 3] > 0.f);
    }
  }
}

TEST_CASE("sinc on a checkerboard: positive-part repair stays within the data range", "[stress][lobes]") {
  // One sample per pixel centre on a 2x2 checkerboard of 0 and 1 under sinc:
  // ringing and weight sums are fine in the interior, but near a missing
  // region (a hole of 6x6 unsampled pixels) weight sums approach zero.
  FilmSettings s = Box(40, 40);
  s.filter = DefaultFilterParams(FilterKind::Sinc);
  s.lobes = LobePolicy::Positive;
  Film film(s);
  std::vector<Record> recs;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      if (x >= 17 && x < 23 && y >= 17 && y < 23) continue;
      recs.push_back(R(float(x) + 0.5f, float(y) + 0.5f, ((x / 2 + y / 2) % 2) ? 1.f : 0.f));
    }
  Feed(film, recs);
  DevelopStats st;
  Image img = Develop(film, {}, &st);
  float maxRepaired = 0;
  for (float v : img.rgb) maxRepaired = std::max(maxRepaired, v);
  std::printf("stress sinc hole: %llu fragile pixels, %llu repaired, max value %.4g\n",
              (unsigned long long)st.fragilePixels, (unsigned long long)st.fragileRepaired, double(maxRepaired));
  CHECK(st.fragilePixels > 0);
  CHECK(st.fragileRepaired == st.fragilePixels - st.fragileUnresolved);
  CHECK(maxRepaired < 2.f);  // no exploding pixels
}

TEST_CASE("float precision (--precision float): an overflowing L * weight stays in its footprint", "[stress]") {
  // float(3e38 * 4) = inf, as pbrt-v3's float product; the pixels beside the
  // one-pixel box footprint must not get 0 * inf = NaN
  FilmSettings s = Box(8, 4);
  s.floatAccumulation = true;
  Film film(s);
  Feed(film, {R(1.5f, 1.5f, 3e38f, 4.f)});
  CHECK(std::isinf(film.PixelSums({1, 1})[0]));
  CHECK(film.PixelSums({1, 1})[3] == 1.0);
  for (int x = 0; x < 8; ++x)
    if (x != 1) CHECK(film.PixelSums({x, 1})[0] == 0.0);
}

TEST_CASE("float precision (--precision float) reproduces float accumulation exactly", "[stress]") {
  FilmSettings s = Box(4, 4);
  s.floatAccumulation = true;
  Film film(s);
  std::vector<Record> recs;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.01f, 0.99f), l(0.f, 3.f);
  float sum = 0, wsum = 0;
  for (int i = 0; i < 200000; ++i) {
    recs.push_back(R(1.f + u(rng), 2.f + u(rng), l(rng), 0.5f + u(rng)));
    const Record& r = recs.back();
    sum += (r.L[0] * r.weight) * 1.f;  // box weight 1
    wsum += 1.f;
  }
  Feed(film, recs);
  CHECK(film.PixelSums({1, 2})[0] == double(sum));
  CHECK(film.PixelSums({1, 2})[3] == double(wsum));
  Film exact(Box(4, 4));
  Feed(exact, recs);
  std::printf("stress precision: float accumulation %.9g vs double %.9g (rel diff %.3g)\n", double(sum),
              exact.PixelSums({1, 2})[0], std::abs(double(sum) - exact.PixelSums({1, 2})[0]) / exact.PixelSums({1, 2})[0]);
}
