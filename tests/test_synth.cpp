#include <catch2/catch.hpp>

#include <cmath>

#include "pipeline/reconstruct.h"
#include "tools/synth.h"
#include "test_util.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

double Rmse(const Image& a, const Image& b) {
  REQUIRE(a.rgb.size() == b.rgb.size());
  double s = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) s += (double(a.rgb[i]) - double(b.rgb[i])) * (double(a.rgb[i]) - double(b.rgb[i]));
  return std::sqrt(s / double(a.rgb.size()));
}

double RunError(SceneKind scene, FilterKind f, int table, int spp, int res) {
  SynthOptions o;
  o.scene.kind = scene;
  o.scene.resolution = {res, res};
  o.spp = spp;
  o.seed = 11;
  const std::string dump = TempPath(std::string(SceneName(scene)) + std::to_string(spp) + ".bin");
  WriteSyntheticDump(dump, o);
  ReconstructOptions ro;
  ro.read.inputs = {dump};
  ro.film.filter = DefaultFilterParams(f);
  ro.film.tableSize = table;
  ro.report.quiet = true;
  Image img = Reconstruct(ro).image;
  return Rmse(img, ReferenceImage(o.scene, ro.film.filter, 12, 2));
}

}  // namespace

TEST_CASE("the reference of a constant scene is the constant", "[synth]") {
  SceneParams s;
  s.kind = SceneKind::Constant;
  s.resolution = {16, 12};
  for (FilterKind f : {FilterKind::Box, FilterKind::Gaussian, FilterKind::Mitchell, FilterKind::Sinc}) {
    Image ref = ReferenceImage(s, DefaultFilterParams(f));
    for (float v : ref.rgb) REQUIRE(v == 0.5f);
  }
  // and of the zone plate near its centre (frequency ~0): the value itself
  s.kind = SceneKind::ZonePlate;
  s.resolution = {64, 64};
  Image z = ReferenceImage(s, DefaultFilterParams(FilterKind::Box));
  CHECK(z.rgb[(32 * 64 + 32) * 3] == Approx(SceneValue(s, 32.5, 32.5)).epsilon(1e-3));
}

TEST_CASE("the reference's quadrature error is far below the measured errors", "[synth]") {
  SceneParams s;
  s.resolution = {32, 32};
  for (SceneKind k : {SceneKind::ZonePlate, SceneKind::SlantedEdge}) {
    s.kind = k;
    const double q = ReferenceError(s, DefaultFilterParams(FilterKind::Gaussian), 12, 2);
    std::printf("quadrature error %s: %.3g\n", SceneName(k), q);
    CHECK(q < 1e-6);
  }
}

TEST_CASE("error falls as spp grows", "[synth]") {
  for (SceneKind k : {SceneKind::ZonePlate, SceneKind::SlantedEdge}) {
    const double e4 = RunError(k, FilterKind::Gaussian, 0, 4, 32), e64 = RunError(k, FilterKind::Gaussian, 0, 64, 32),
                 e1024 = RunError(k, FilterKind::Gaussian, 0, 1024, 32);
    std::printf("%s RMSE: 4 spp %.3g, 64 spp %.3g, 1024 spp %.3g\n", SceneName(k), e4, e64, e1024);
    CHECK(e64 < e4 / 2);
    CHECK(e1024 < e64 / 2);
  }
}

TEST_CASE("exact filter evaluation beats the 16x16 table on the zone plate at high spp", "[synth]") {
  const double table = RunError(SceneKind::ZonePlate, FilterKind::Gaussian, 16, 1024, 32);
  const double exact = RunError(SceneKind::ZonePlate, FilterKind::Gaussian, 0, 1024, 32);
  std::printf("zone plate 1024 spp gaussian RMSE: 16x16 table %.3g, exact %.3g\n", table, exact);
  CHECK(exact < table);
}
