// Parity with pbrt-v3: every case of shared/data/pbrt-v3/manifest.json,
// reconstructed with the manifest's film and filter settings, must match the
// .pfm pbrt-v3 wrote to 2e-5 relative per channel (1e-6 absolute where the
// value is below 1e-3), and our EXR's windows must match pbrt-v3's EXR.
#include <catch2/catch.hpp>

#include <OpenImageIO/imagebuf.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "scene/pbrt_scene.h"
#include "pipeline/reconstruct.h"
#include "pipeline/run.h"
#include "test_util.h"

using namespace pbrtfilm;
static const std::string kData = std::string(PBRTFILM_SHARED_DATA) + "/pbrt-v3";
// Recorded with contrib/pbrt-v3 (pbrt-v3 writing its own dumps), one thread.
static const std::string kRecorded = std::string(PBRTFILM_SOURCE_DIR) + "/tests/data/pbrt-v3-recorded";

struct Case {
  std::string dir;
  nlohmann::json c;
};
// Every case of both manifests.
static std::vector<Case> AllCases() {
  std::vector<Case> all;
  for (const std::string& dir : {kData, kRecorded}) {
    std::ifstream mf(dir + "/manifest.json");
    REQUIRE(mf.good());
    const nlohmann::json m = nlohmann::json::parse(mf);
    for (const auto& c : m["cases"]) all.push_back({dir, c});
  }
  return all;
}

static float JsonFloat(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>() == "Infinity" ? std::numeric_limits<float>::infinity() : NAN;
  return v.get<float>();
}

// The case's dump with the film and filter settings its manifest states.
static ReconstructOptions ManifestOptions(const Case& cs) {
  const nlohmann::json& c = cs.c;
  const auto& f = c["filter"];
  ReconstructOptions o;
  o.read.inputs = {cs.dir + "/" + c["files"]["bin"]["path"].get<std::string>()};
  o.film.filter = DefaultFilterParams(ParseFilterKind(f["name"]));
  if (f.contains("xwidth")) o.film.filter.radius = {f["xwidth"].get<float>(), f["ywidth"].get<float>()};
  if (f.contains("alpha")) o.film.filter.alpha = f["alpha"].get<float>();
  if (f.contains("B")) o.film.filter.B = f["B"].get<float>();
  if (f.contains("C")) o.film.filter.C = f["C"].get<float>();
  if (f.contains("tau")) o.film.filter.tau = f["tau"].get<float>();
  o.film.maxSampleLuminance = JsonFloat(c["film"]["maxsampleluminance"]);
  o.develop.scale = JsonFloat(c["film"]["scale"]);
  o.develop.splatScale = JsonFloat(c["write_image_splat_scale"]);
  return o;
}

// Values of `ours` further than 2e-5 relative (1e-6 absolute below 1e-3)
// from pbrt-v3's image `refPath`; prints the figures.
static size_t PixelsOutOfTolerance(const std::string& oursPath, const std::string& refPath, const std::string& name) {
  OIIO::ImageBuf ours(oursPath), ref(refPath);
  REQUIRE(ours.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  REQUIRE(ref.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  REQUIRE(ours.spec().width == ref.spec().width);
  REQUIRE(ours.spec().height == ref.spec().height);
  const size_t n = size_t(ref.spec().width) * size_t(ref.spec().height) * 3;
  const float* a = static_cast<const float*>(ours.localpixels());
  const float* b = static_cast<const float*>(ref.localpixels());
  size_t bad = 0;
  double maxRel = 0, maxAbs = 0;
  for (size_t i = 0; i < n; ++i) {
    const double d = std::abs(double(a[i]) - double(b[i])), v = std::abs(double(b[i]));
    maxAbs = std::max(maxAbs, d);
    if (v >= 1e-3) maxRel = std::max(maxRel, d / v);
    bad += v >= 1e-3 ? d > 2e-5 * v : d > 1e-6;
  }
  std::printf("parity %s: %zu values, max rel diff %.3g (values >= 1e-3), max abs diff %.3g, %zu out of tolerance\n",
              name.c_str(), n, maxRel, maxAbs, bad);
  return bad;
}

TEST_CASE("reconstruct matches every pbrt-v3 reference case", "[parity]") {
  const std::vector<Case> cases = AllCases();
  REQUIRE(cases.size() >= 8);
  for (const Case& cs : cases) {
    const nlohmann::json& c = cs.c;
    const std::string& dir = cs.dir;
    const std::string name = c["case"];
    CAPTURE(name);
    ReconstructOptions o = ManifestOptions(cs);
    o.read.threads = 2;
    o.report.quiet = true;
    o.write.output = test::TempPath(name + ".pfm");
    ReconstructResult r = RunReconstruct(o);
    CHECK(r.stats.samples == c["camera_samples"]["count"].get<uint64_t>());
    CHECK(r.stats.splats == c["splats"]["count"].get<uint64_t>());
    CHECK(r.croppedPixelBounds.pMin.x == c["cropped_pixel_bounds"]["x"][0].get<int>());
    CHECK(r.croppedPixelBounds.pMax.y == c["cropped_pixel_bounds"]["y"][1].get<int>());
    CHECK(r.sampleBounds.pMin.x == c["sample_bounds"]["x"][0].get<int>());
    CHECK(r.sampleBounds.pMax.y == c["sample_bounds"]["y"][1].get<int>());

    CHECK(PixelsOutOfTolerance(o.write.output, dir + "/" + c["files"]["pfm"]["path"].get<std::string>(), name) == 0);

    // The EXR's data window = croppedPixelBounds, display window = full resolution.
    if (!c["files"].contains("exr")) continue;
    o.write.output = test::TempPath(name + ".exr");
    RunReconstruct(o);
    OIIO::ImageBuf oe(o.write.output), re(dir + "/" + c["files"]["exr"]["path"].get<std::string>());
    REQUIRE(oe.init_spec(o.write.output, 0, 0));
    const OIIO::ImageSpec &s1 = oe.spec(), &s2 = re.spec();
    CHECK(s1.x == s2.x);
    CHECK(s1.y == s2.y);
    CHECK(s1.width == s2.width);
    CHECK(s1.height == s2.height);
    CHECK(s1.full_x == s2.full_x);
    CHECK(s1.full_y == s2.full_y);
    CHECK(s1.full_width == s2.full_width);
    CHECK(s1.full_height == s2.full_height);
    CHECK(s1.x == c["cropped_pixel_bounds"]["x"][0].get<int>());
    CHECK(s1.full_width == c["resolution"][0].get<int>());
  }
}

// --pbrt-scene: each case's scene_statements, in a scene file with a camera
// before them and a world block after, give the settings; the image must
// match pbrt-v3's as above.
TEST_CASE("--pbrt-scene on every pbrt-v3 case matches pbrt-v3's image", "[parity][scene]") {
  const std::vector<Case> cases = AllCases();
  REQUIRE(cases.size() >= 8);
  for (const Case& cs : cases) {
    const nlohmann::json& c = cs.c;
    const std::string& dir = cs.dir;
    const std::string name = c["case"];
    CAPTURE(name);
    std::string scenePath = test::TempPath(name + "-scene.pbrt");
    if (c["files"].contains("scene")) {
      scenePath = dir + "/" + c["files"]["scene"]["path"].get<std::string>();  // the real scene, Includes and all
    } else {
      std::ofstream sc(scenePath);
      sc << "# pbrt-v3 case " << name << "\nLookAt 400 20 30   0 63 -110   0 0 1\n"
         << "Rotate -5 0 0 1\nCamera \"perspective\" \"float fov\" [39]\n";
      for (const auto& st : c["scene_statements"]) sc << st.get<std::string>() << "\n";
      sc << "\nWorldBegin\nAttributeBegin\n  Material \"matte\" \"rgb Kd\" [.5 .5 .8]\n"
         << "  Shape \"sphere\" \"float radius\" 30\nAttributeEnd\nWorldEnd\n";
    }
    ReconstructOptions o;
    o.read.inputs = {dir + "/" + c["files"]["bin"]["path"].get<std::string>()};
    ApplyPbrtScene(ReadPbrtScene(scenePath), scenePath, {}, o);
    // The settings the manifest states.
    CHECK(FilterName(o.film.filter.kind) == c["filter"]["name"].get<std::string>());
    if (c["filter"].contains("xwidth")) CHECK(o.film.filter.radius.x == c["filter"]["xwidth"].get<float>());
    if (c["filter"].contains("ywidth")) CHECK(o.film.filter.radius.y == c["filter"]["ywidth"].get<float>());
    CHECK(o.develop.splatScale == JsonFloat(c["write_image_splat_scale"]));
    CHECK(o.develop.scale == JsonFloat(c["film"]["scale"]));
    CHECK(o.film.maxSampleLuminance == JsonFloat(c["film"]["maxsampleluminance"]));
    o.read.threads = 2;
    o.report.quiet = true;
    o.write.output = test::TempPath(name + "-scene.pfm");
    RunReconstruct(o);
    CHECK(PixelsOutOfTolerance(o.write.output, dir + "/" + c["files"]["pfm"]["path"].get<std::string>(), name + " --pbrt-scene") == 0);
  }
}

// --precision pbrt-v3: pbrt-v3's float film replayed gives the .pfm pbrt-v3
// wrote, byte for byte, on every case, for any thread count.
TEST_CASE("--precision pbrt-v3 reproduces pbrt-v3's image bit for bit on every case", "[parity][replay]") {
  const std::vector<Case> cases = AllCases();
  REQUIRE(cases.size() >= 8);
  for (const Case& cs : cases) {
    const nlohmann::json& c = cs.c;
    const std::string& dir = cs.dir;
    const std::string name = c["case"];
    const std::string ref = dir + "/" + c["files"]["pfm"]["path"].get<std::string>();
    std::ifstream rf(ref, std::ios::binary);
    const std::string want((std::istreambuf_iterator<char>(rf)), {});
    for (int threads : {1, 2, 5}) {
      CAPTURE(name, threads);
      ReconstructOptions o = ManifestOptions(cs);
      o.film.pbrtReplay = true;
      o.read.threads = threads;
      o.report.quiet = true;
      o.write.output = test::TempPath(name + "-replay.pfm");
      RunReconstruct(o);
      std::ifstream of(o.write.output, std::ios::binary);
      const std::string got((std::istreambuf_iterator<char>(of)), {});
      REQUIRE(got.size() == want.size());
      size_t differ = 0;
      for (size_t i = 0; i < got.size(); ++i) differ += got[i] != want[i];
      if (threads == 1) std::printf("replay %s: %zu bytes, %zu differ from pbrt-v3's .pfm\n", name.c_str(), got.size(), differ);
      CHECK(differ == 0);
    }
  }
}

// Before Catch2's session (catch_runner.cpp): without the data, exit 4.
extern "C" int pbrtfilm_test_prelude() {
  struct stat st {};
  if (stat((kData + "/manifest.json").c_str(), &st) != 0) {
    std::fprintf(stderr, "SKIPPED: no pbrt-v3 reference data at %s (set -DPBRTFILM_SHARED_DATA)\n", kData.c_str());
    return 4;
  }
  return -1;
}
