#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "base/errors.h"
#include "filter/filter_table.h"
#include "filter/filters.h"
#include "base/gauss_legendre.h"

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

namespace {

// Adaptive Simpson on [a, b] (with Richardson's correction), at least 4
// levels deep so that a lucky first estimate cannot end it; kinks only cost
// more levels.
template <typename Fn>
double AdaptiveSimpson(const Fn& fn, double a, double b, double fa, double fm, double fb, double whole, double eps,
                       int depth) {
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = fn(lm), frm = fn(rm);
  const double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
  const double delta = left + right - whole;
  if (depth >= 50 || (depth >= 4 && std::abs(delta) <= 15 * eps)) return left + right + delta / 15;
  return AdaptiveSimpson(fn, a, m, fa, flm, fm, left, eps / 2, depth + 1) +
         AdaptiveSimpson(fn, m, b, fm, frm, fb, right, eps / 2, depth + 1);
}

template <typename Fn>
double Integrate(const Fn& fn, double a, double b, double eps) {
  const double fa = fn(a), fm = fn(0.5 * (a + b)), fb = fn(b);
  return AdaptiveSimpson(fn, a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), eps, 0);
}

// Every filter of the spec (a new row is tested without a change here) at
// several radii, with its defaults and each parameter moved both ways.
std::vector<FilterParams> SpecFilterCases() {
  std::vector<FilterParams> cases;
  for (const FilterSpec& s : AllFilters()) {
    std::vector<FilterParams> params = {DefaultFilterParams(s.kind)};
    for (const FilterParamSpec& p : s.params)
      for (float scale : {0.5f, 1.7f}) {
        FilterParams f = DefaultFilterParams(s.kind);
        f.*p.field = p.positive ? p.defaultValue * scale : p.defaultValue + (scale - 1.1f);
        params.push_back(f);
      }
    for (FilterParams f : params)
      for (Point2f r : {Point2f{0.5f, 0.5f}, Point2f{1.3f, 2.f}, Point2f{s.defaultRadius, 3.7f}, Point2f{6.f, 1.f}}) {
        f.radius = r;
        cases.push_back(f);
      }
  }
  return cases;
}

// Every case's integral along each axis by `integrate(f, axis, r, want)`
// within `tolerance` of FilterIntegral1D (relative); prints the worst.
template <typename Integrate>
void CheckIntegrals(const char* what, double tolerance, const Integrate& integrate) {
  double worst = 0;
  std::string worstFilter;
  for (const FilterParams& f : SpecFilterCases()) {
    CAPTURE(DescribeFilter(f));
    for (int axis = 0; axis < 2; ++axis) {
      const double r = axis == 0 ? f.radius.x : f.radius.y, want = FilterIntegral1D(f, axis);
      const double got = integrate(f, axis, r, want);
      CAPTURE(axis, got, want);
      REQUIRE(want > 0);
      CHECK(std::abs(got - want) <= tolerance * want);
      if (std::abs(got - want) / want > worst) worst = std::abs(got - want) / want, worstFilter = DescribeFilter(f);
    }
    CHECK(FilterIntegral(f) == FilterIntegral1D(f, 0) * FilterIntegral1D(f, 1));
  }
  std::printf("filter integrals: %s vs Integral, max relative error %.3g (%s)\n", what, worst, worstFilter.c_str());
}

}  // namespace

TEST_CASE("every filter's exact evaluation integrates to its Integral", "[filters]") {
  CheckIntegrals("exact evaluation", 1e-9, [](const FilterParams& f, int axis, double r, double) {
    return Integrate([&](double d) { return Evaluate1DExact(f, axis, d); }, -r, r, 1e-13 * r);
  });
}

TEST_CASE("the closed forms of the integrals", "[filters]") {
  FilterParams f = DefaultFilterParams(FilterKind::Box);
  f.radius = {0.5f, 1.5f};
  CHECK(FilterIntegral(f) == 1.0 * 3.0);
  f = DefaultFilterParams(FilterKind::Triangle);
  f.radius = {2.f, 0.5f};
  CHECK(FilterIntegral(f) == Approx(4.0 * 0.25).epsilon(1e-15));
  // Mitchell-Netravali cubics integrate to r / 2 whatever B and C
  f = DefaultFilterParams(FilterKind::Mitchell);
  for (float b : {0.f, 1.f / 3.f, 0.9f})
    for (float c : {-0.3f, 0.f, 0.5f}) {
      f.B = b, f.C = c;
      CHECK(FilterIntegral1D(f, 0) == Approx(1.0).epsilon(1e-14));  // radius 2
    }
  // alpha -> 0 and the gaussian's integral tends to that of a parabola: 4/3 alpha r^3
  f = DefaultFilterParams(FilterKind::Gaussian);
  f.alpha = 1e-3f;
  f.radius = {1.f, 1.f};
  CHECK(FilterIntegral1D(f, 0) == Approx(4.0 / 3 * 1e-3).epsilon(1e-3));
  // the sinc has none: FilterIntegral1D is the quadrature
  f = DefaultFilterParams(FilterKind::Sinc);
  CHECK(SpecOf(FilterKind::Sinc).integral1D == nullptr);
  CHECK(FilterIntegral1D(f, 1) == FilterQuadrature1D(f, 1));
}

TEST_CASE("the film's tables integrate to the filter's Integral", "[filters]") {
  // One quadrant in 16 x 16 bins of h = r / 16, the value at each bin centre:
  // the midpoint rule on [0, r] per axis, which integrates to the integral
  // minus (h^2 / 24) (f'(r) - f'(0)) + O(h^4) (Euler-Maclaurin; the kinks
  // of triangle and Mitchell, at 0 and r / 2, are bin ends and their f' is
  // continuous across r / 2). The tables must be within 1% of the integral,
  // and within 1e-4 of it once that leading term (f' by differences of the
  // exact evaluation) is taken off.
  double worst = 0, worstResidual = 0;
  std::string worstFilter;
  for (const FilterParams& f : SpecFilterCases()) {
    CAPTURE(DescribeFilter(f));
    const FilterTable t = FilterTable::Make(f, 16);
    double sum = 0;
    for (float wy : t.ty)
      for (float wx : t.tx) sum += double(wx * wy);  // the 2D table's entries (one float multiply)
    const double got = 4 * sum * (double(f.radius.x) / 16) * (double(f.radius.y) / 16), want = FilterIntegral(f);
    double predicted = 1;  // the midpoint rule's leading error term per axis
    for (int axis = 0; axis < 2; ++axis) {
      const double r = axis == 0 ? f.radius.x : f.radius.y, h = r / 16, e = 1e-6 * r;
      auto fn = [&](double d) { return Evaluate1DExact(f, axis, d); };
      const double slope0 = (fn(e) - fn(0)) / e, slopeR = (fn(r) - fn(r - e)) / e;
      predicted *= FilterIntegral1D(f, axis) - 2 * h * h / 24 * (slopeR - slope0);
    }
    CAPTURE(got, want, predicted);
    CHECK(std::abs(got - want) <= 0.01 * want);
    CHECK(std::abs(got - predicted) <= 1e-4 * want);  // what the leading term leaves: O(h^4)
    worstResidual = std::max(worstResidual, std::abs(got - predicted) / want);
    if (std::abs(got - want) / want > worst) worst = std::abs(got - want) / want, worstFilter = DescribeFilter(f);
  }
  std::printf("filter integrals: 16x16 table vs Integral, max relative error %.3g (%s), %.3g less the h^2 term\n",
              worst, worstFilter.c_str(), worstResidual);
}

TEST_CASE("the float evaluation integrates to the filter's Integral", "[filters]") {
  // Evaluate1D in float: relative rounding of a few 1e-7 per value (the
  // gaussian's difference of exponentials near its edge loses some more).
  // A fixed rule (adaptive Simpson would chase the rounding noise): 256
  // panels of 10 Gauss-Legendre points on [-r, r], the kinks at 0 and +-r/2
  // panel ends.
  static const GaussLegendre gl(10);
  CheckIntegrals("float evaluation", 2e-6, [](const FilterParams& f, int axis, double r, double) {
    const int panels = 256;
    const double h = 2 * r / panels;
    double sum = 0;
    for (int i = 0; i < panels; ++i)
      for (size_t k = 0; k < gl.x.size(); ++k)
        sum += gl.w[k] * double(Evaluate1D(f, axis, float(-r + (i + 0.5 + 0.5 * gl.x[k]) * h)));
    return sum * h / 2;
  });
}

TEST_CASE("the spec's rows are complete and in the order of FilterKind", "[filters]") {
  for (size_t i = 0; i < AllFilters().size(); ++i) {
    const FilterSpec& s = AllFilters()[i];
    CAPTURE(s.name);
    CHECK(size_t(s.kind) == i);
    CHECK(&SpecOf(s.kind) == &s);
    CHECK((s.eval && s.evalExact));
    CHECK(s.pbrtV4DefaultRadius > 0);
    for (const FilterParamSpec& p : s.params) {
      CHECK((p.pbrtV3Name && p.pbrtV4Name));
      CHECK(bool(p.fromPbrtV4) == bool(p.toPbrtV4));
      // pbrt-v4's differently named parameter is converted, and back
      if (p.fromPbrtV4) CHECK(p.fromPbrtV4(p.toPbrtV4(double(p.defaultValue))) == p.defaultValue);
      if (!p.fromPbrtV4) CHECK(std::string(p.pbrtV3Name) == p.pbrtV4Name);
    }
    // one definition: float and double agree to float rounding over the support
    const FilterParams f = DefaultFilterParams(s.kind);
    for (int i2 = 0; i2 <= 64; ++i2) {
      const float d = f.radius.x * float(i2) / 64;
      CHECK(double(Evaluate1D(f, 0, d)) == Approx(Evaluate1DExact(f, 0, double(d))).margin(2e-6));
    }
  }
  CHECK(FilterNameList(true) == "box, gaussian, mitchell, sinc, triangle");
  CHECK(FilterNameList(false) == "box, triangle, gaussian, mitchell, sinc");
  CHECK(PbrtOnlyFilterNames(false) == std::vector<std::string>{"xwidth", "ywidth", "alpha"});
  CHECK(PbrtOnlyFilterNames(true) == std::vector<std::string>{"xradius", "yradius", "sigma"});
  CHECK(AlphaFromSigma(0.5) == 2.f);  // pbrt-v4's default sigma is pbrt-v3's default alpha
  CHECK(SigmaFromAlpha(2.0) == 0.5);
  CHECK(FindPbrtParam(FilterKind::Gaussian, "sigma", true) == FindParam(FilterKind::Gaussian, "alpha"));
  CHECK(FindPbrtParam(FilterKind::Gaussian, "sigma", false) == nullptr);
  CHECK(FindPbrtParam(FilterKind::Gaussian, "alpha", true) == nullptr);
  CHECK(PbrtDefaultFilterParams(FilterKind::Gaussian, true).radius.x == 1.5f);
  CHECK(PbrtDefaultFilterParams(FilterKind::Gaussian, false).radius.x == 2.f);
}
