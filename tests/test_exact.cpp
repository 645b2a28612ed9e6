// The film adds no error of its own (issue: exact by default): a constant
// stays constant, a pixel of 1e7 samples is its exact mean to the last bit
// the float output shows, --filter-table exact is the continuous filter in
// double (checked against a double implementation written here, from the
// formulas in shared/FILM_SEMANTICS.md section 11), and pbrt-v3's float rule
// decides which pixels a sample reaches.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>

#include "image/develop.h"
#include "film/film.h"
#include "pipeline/reconstruct.h"
#include "test_util.h"
#include "film/tile_scheduler.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

FilmSettings Make(int w, int h, FilterParams f, int table) {
  FilmSettings s;
  s.header.fullResolution = {w, h};
  s.filter = f;
  s.tableSize = table;
  return s;
}

void Feed(Film& film, const std::vector<Record>& recs, int threads = 2) {
  TileScheduler sched(film, threads);
  for (size_t i = 0; i < recs.size(); i += 100000) {
    SampleChunk c;
    c.samples.assign(recs.begin() + long(i), recs.begin() + long(std::min(recs.size(), i + 100000)));
    c.firstSample = i;
    sched.AddChunk(c);
  }

}

// The filters of pbrt-v3 in double (one axis), as the test's own reference.
double RefFilter(FilterKind k, const FilterParams& p, double r, double d) {
  const double a = std::fabs(d);
  switch (k) {
    case FilterKind::Box: return 1;
    case FilterKind::Triangle: return a < r ? r - a : 0;
    case FilterKind::Gaussian: {
      const double g = std::exp(-double(p.alpha) * a * a) - std::exp(-double(p.alpha) * r * r);
      return g > 0 ? g : 0;
    }
    case FilterKind::Mitchell: {
      const double x = 2 * a / r, B = p.B, C = p.C;
      if (x >= 2) return 0;
      if (x > 1) return (-B - 6 * C) / 6 * x * x * x + (B + 5 * C) * x * x - (2 * B + 8 * C) * x + (8 * B + 24 * C) / 6;
      return (12 - 9 * B - 6 * C) / 6 * x * x * x + (-3 + 2 * B + C) * x * x + (1 - B / 3);
    }
    case FilterKind::Sinc: {
      if (a > r) return 0;
      const double pi = std::acos(-1.0);
      const double s1 = a == 0 ? 1 : std::sin(pi * a) / (pi * a);
      const double t = a / p.tau;
      const double s2 = t == 0 ? 1 : std::sin(pi * t) / (pi * t);
      return s1 * s2;
    }
  }
  return 0;
}

// Distance in float ulps.
int64_t Ulps(float a, float b) {
  int32_t ia, ib;
  std::memcpy(&ia, &a, 4);
  std::memcpy(&ib, &b, 4);
  if (ia < 0) ia = int32_t(0x80000000u) - ia;
  if (ib < 0) ib = int32_t(0x80000000u) - ib;
  return std::llabs(int64_t(ia) - int64_t(ib));
}

const FilterKind kAll[] = {FilterKind::Box, FilterKind::Triangle, FilterKind::Gaussian, FilterKind::Mitchell,
                           FilterKind::Sinc};

}  // namespace

TEST_CASE("a constant dump is exactly constant for every filter and table", "[exact]") {
  for (FilterKind k : kAll)
    for (int table : {16, 64, 0}) {
      CAPTURE(FilterName(k), table);
      FilmSettings s = Make(40, 30, DefaultFilterParams(k), table);
      Film film(s);
      // dense samples over the sample bounds (every pixel well covered), one RGB constant
      auto recs = RandomSamples(film.GetSampleBounds(), 40 * 30 * 64, 3);
      for (Record& r : recs) {
        r.L[0] = 0.5f;
        r.L[1] = 0.7f;
        r.L[2] = 0.1234567f;
        r.weight = 1.f;
      }
      Feed(film, recs);
      const Image img = Develop(film, {});
      size_t off = 0;
      for (size_t i = 0; i < img.rgb.size(); i += 3)
        off += img.rgb[i] != 0.5f || img.rgb[i + 1] != 0.7f || img.rgb[i + 2] != 0.1234567f;
      CHECK(off == 0);
    }
}

TEST_CASE("a pixel of 1e7 samples is within 1 ulp of its exact mean", "[exact]") {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(0.001f, 0.999f), v(0.f, 3.f);
  std::vector<Record> recs(10000000);
  long double sum = 0;
  for (Record& r : recs) {
    r = MakeRecord(5.f + u(rng), 4.f + u(rng), v(rng), 1.f);
    sum += r.L[0];
  }
  Film film(Make(12, 9, DefaultFilterParams(FilterKind::Box), 16));
  Feed(film, recs);
  const Image img = Develop(film, {});
  const float got = img.rgb[(4 * 12 + 5) * 3];
  const float want = float(sum / 1e7L);  // long double: ~1e-12 relative, far below a float ulp
  std::printf("exact 1e7 samples: pixel %.9g, exact mean %.9g, %lld ulp\n", got, want, (long long)Ulps(got, want));
  CHECK(Ulps(got, want) <= 1);
}

TEST_CASE("the exact filter table (--filter-table exact) is the continuous filter in double", "[exact]") {
  SECTION("the weights against the test's own double filters, several radii") {
    for (FilterKind k : kAll)
      for (float r : {0.5f, 1.f, 1.5f, 2.f, 3.25f, 4.f}) {
        FilterParams f = DefaultFilterParams(k);
        f.radius = {r, r * 0.75f};
        if (k == FilterKind::Mitchell) f.B = 0.5f, f.C = 0.25f;
        if (k == FilterKind::Gaussian) f.alpha = 1.5f;
        if (k == FilterKind::Sinc) f.tau = 2.5f;
        double worst = 0;
        for (int i = -200; i <= 200; ++i) {
          const double d = double(r) * i / 200.0;
          const double want = RefFilter(k, f, double(r), d), got = Evaluate1DExact(f, 0, d);
          const double err = std::fabs(got - want);
          worst = std::max(worst, err);
          CHECK(err <= 1e-14 * std::max(1.0, std::fabs(want)));
        }
        CAPTURE(FilterName(k), r, worst);
      }
  }
  SECTION("a few samples' pixel against the double weighted mean, to the last float bit") {
    std::mt19937 rng(29);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    for (FilterKind k : kAll)
      for (float r : {0.5f, 1.5f, 2.f, 3.f}) {
        FilterParams f = DefaultFilterParams(k);
        f.radius = {r, r};
        if (k == FilterKind::Mitchell) f.B = 0.5f, f.C = 0.25f;
        FilmSettings s = Make(16, 16, f, 0);
        Film film(s);
        std::vector<Record> recs;
        for (int i = 0; i < 7; ++i) recs.push_back(MakeRecord(7.f + 2 * u(rng), 7.f + 2 * u(rng), 0.25f + u(rng), 0.5f + u(rng)));
        Feed(film, recs, 1);
        const Image img = Develop(film, {});
        for (int y = 7; y <= 9; ++y)
          for (int x = 7; x <= 9; ++x) {
            double num = 0, den = 0;
            for (const Record& q : recs) {
              const float dx = q.px - 0.5f, dy = q.py - 0.5f;  // pbrt-v3's support rule decides who reaches
              if (!(float(x) >= dx - f.radius.x && float(x) <= dx + f.radius.x && float(y) >= dy - f.radius.y &&
                    float(y) <= dy + f.radius.y))
                continue;
              const double w = RefFilter(k, f, r, x + 0.5 - double(q.px)) * RefFilter(k, f, r, y + 0.5 - double(q.py));
              num += double(q.L[0]) * double(q.weight) * w;
              den += w;
            }
            if (den == 0) continue;
            const double want = std::max(0.0, num / den);
            const float got = img.rgb[(size_t(y) * 16 + size_t(x)) * 3];
            CAPTURE(FilterName(k), r, x, y, got, want);
            CHECK(Ulps(got, float(want)) <= 1);
          }
      }
  }
  SECTION("the 16-bin table is pbrt-v3's float table, not the exact filter") {
    FilterParams f = DefaultFilterParams(FilterKind::Mitchell);
    FilmSettings t = Make(8, 8, f, 16), e = Make(8, 8, f, 0);
    Film a(t), b(e);
    const std::vector<Record> one = {MakeRecord(3.3f, 4.6f, 1.f)};
    Feed(a, one, 1);
    Feed(b, one, 1);
    CHECK(a.PixelSums({4, 4})[3] != b.PixelSums({4, 4})[3]);
  }
}

TEST_CASE("pbrt-v3's float rule decides which pixels a sample reaches", "[exact]") {
  // pFilm a hair below the sample bounds: pbrt-v3's float pFilm - 0.5 rounds
  // to -0.5, so with box 0.5 the sample reaches pixel 0 (weight 1).
  FilmSettings s = Make(4, 4, DefaultFilterParams(FilterKind::Box), 16);
  Film film(s);
  SchedulerStats st;
  TileScheduler sched(film, 1);
  SampleChunk c;
  c.samples = {MakeRecord(-1e-10f, 1.5f, 2.f), MakeRecord(-0.01f, 2.5f, 3.f), MakeRecord(4.f, 3.5f, 5.f)};
  sched.AddChunk(c);
  st = sched.Stats();
  CHECK(film.PixelSums({0, 1})[0] == 2.0);  // counted, as pbrt-v3 counts it
  CHECK(film.PixelSums({0, 2})[3] == 0.0);  // -0.01 - 0.5 is below -0.5: out of reach
  CHECK(film.PixelSums({3, 3})[0] == 5.0);  // exactly on the far edge: the last pixel
  CHECK(st.sampleInvalid.OutOfReach() == 1);
}
