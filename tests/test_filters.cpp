#include <catch2/catch.hpp>

#include <cmath>

#include "base/errors.h"
#include "filter/filter_table.h"
#include "filter/filters.h"

using namespace pbrtfilm;

static const FilterKind kAll[] = {FilterKind::Box, FilterKind::Triangle, FilterKind::Gaussian, FilterKind::Mitchell,
                                  FilterKind::Sinc};

TEST_CASE("filter defaults are pbrt-v3's", "[filters]") {
  CHECK(DefaultFilterParams(FilterKind::Box).radius.x == 0.5f);
  CHECK(DefaultFilterParams(FilterKind::Triangle).radius.x == 2.f);
  CHECK(DefaultFilterParams(FilterKind::Gaussian).radius.y == 2.f);
  CHECK(DefaultFilterParams(FilterKind::Gaussian).alpha == 2.f);
  CHECK(DefaultFilterParams(FilterKind::Mitchell).B == 1.f / 3.f);
  CHECK(DefaultFilterParams(FilterKind::Sinc).radius.x == 4.f);
  CHECK(DefaultFilterParams(FilterKind::Sinc).tau == 3.f);
  for (FilterKind k : kAll) CHECK(ParseFilterKind(FilterName(k)) == k);
  CHECK(ParseFilterKind("lanczos") == FilterKind::Sinc);  // pbrtfilm's alias on the command line (no pbrt name)
  CHECK_THROWS_AS(ParseFilterKind("lanczo"), UsageError);
}

TEST_CASE("filter values match the closed forms", "[filters]") {
  FilterParams g = DefaultFilterParams(FilterKind::Gaussian);
  const double e = std::exp(-8.0);
  CHECK(Evaluate(g, {0, 0}) == Approx((1 - e) * (1 - e)).epsilon(1e-6));
  CHECK(Evaluate(g, {1, 0.5f}) == Approx((std::exp(-2.0) - e) * (std::exp(-0.5) - e)).epsilon(1e-5));
  FilterParams m = DefaultFilterParams(FilterKind::Mitchell);
  // M(0) = (6 - 2B) / 6 with B = 1/3
  CHECK(Evaluate(m, {0, 0}) == Approx((16.0 / 18) * (16.0 / 18)).epsilon(1e-6));
  // M at |2x| = 1 from both branches: (12-9B-6C + -18+12B+6C + 6-2B)/6 = B/6 ... = (1/18)
  CHECK(Evaluate1D(m, 0, 1.f) == Approx(1.0 / 18).epsilon(1e-5));
  FilterParams s = DefaultFilterParams(FilterKind::Sinc);
  CHECK(Evaluate(s, {0, 0}) == 1.f);
  CHECK(std::abs(Evaluate1D(s, 0, 1.f)) < 1e-6);  // sinc zero at 1
  CHECK(Evaluate1D(s, 0, 1.5f) < 0);              // negative lobe
  // between tau = 3 and r = 4 the window is negative too, the product positive again
  CHECK(Evaluate1D(s, 0, 3.5f) == Approx((-1 / (3.5 * M_PI)) * (-0.5 / (3.5 / 3 * M_PI))).epsilon(1e-4));
  FilterParams t = DefaultFilterParams(FilterKind::Triangle);
  t.radius = {1.5f, 1.f};
  CHECK(Evaluate(t, {0.5f, 0.25f}) == Approx(1.0 * 0.75));
  CHECK(Evaluate(DefaultFilterParams(FilterKind::Box), {0.3f, 0.1f}) == 1.f);
}

TEST_CASE("filters are zero past their radius and symmetric", "[filters]") {
  for (FilterKind k : kAll) {
    if (k == FilterKind::Box) continue;  // pbrt's box is 1 everywhere; support limits it
    FilterParams f = DefaultFilterParams(k);
    CAPTURE(FilterName(k));
    CHECK(Evaluate1D(f, 0, f.radius.x * 1.0001f) == Approx(0).margin(1e-6));
    for (float d : {0.1f, 0.7f, 1.3f})
      CHECK(Evaluate1D(f, 0, d) == Evaluate1D(f, 0, -d));
  }
}

TEST_CASE("the 16-bin table reproduces pbrt-v3's 2D table and index math", "[filters]") {
  for (FilterKind k : kAll) {
    FilterParams f = DefaultFilterParams(k);
    f.radius = {f.radius.x, f.radius.y * 0.75f};
    FilterTable t = FilterTable::Make(f, 16);
    CAPTURE(FilterName(k));
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        Point2f p{(x + 0.5f) * f.radius.x / 16, (y + 0.5f) * f.radius.y / 16};
        REQUIRE(t.tx[size_t(x)] * t.ty[size_t(y)] == Evaluate(f, p));  // bit-exact
      }
    // distance exactly r -> fx = 16 -> clamped to bin 15 (pbrt's min(., 15))
    CHECK(t.Weight(0, 2, 2.f - f.radius.x) == t.tx[15]);
    CHECK(t.Weight(0, 0, 0.f) == t.tx[0]);
  }
  FilterTable ex = FilterTable::Make(DefaultFilterParams(FilterKind::Gaussian), 0);
  CHECK(ex.Weight(0, 3, 2.25f) == Evaluate1D(ex.filter, 0, 0.75f));
}

TEST_CASE("unusable filter parameters are usage errors", "[filters]") {
  FilterParams f = DefaultFilterParams(FilterKind::Gaussian);
  f.radius.x = 0;
  CHECK_THROWS_AS(ValidateFilterParams(f), UsageError);
  f.radius.x = -1;
  CHECK_THROWS_AS(FilterTable::Make(f, 16), UsageError);
  f.radius.x = NAN;
  CHECK_THROWS_AS(ValidateFilterParams(f), UsageError);
  CHECK_THROWS_AS(FilterTable::Make(DefaultFilterParams(FilterKind::Box), -3), UsageError);
}
