// pbrtfilm explain: planted fireflies are found by record index and by byte
// offset (binary) or JSON index, in both encodings; the pixel value equals
// reconstruct's and the value without them equals reconstruct's on the dump
// without them.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "base/errors.h"
#include "tools/explain.h"
#include "pipeline/reconstruct.h"
#include "test_util.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

float Pixel(const std::string& in, FilterKind k, Point2i p, int c, float splatScale) {
  ReconstructOptions o;
  o.read.inputs = {in};
  o.film.filter = DefaultFilterParams(k);
  o.report.quiet = true;
  o.develop.splatScale = splatScale;
  const ReconstructResult r = Reconstruct(o);
  return r.image.rgb[(size_t(p.y - r.image.dataWindow.pMin.y) * size_t(r.image.Width()) +
                      size_t(p.x - r.image.dataWindow.pMin.x)) * 3 + size_t(c)];
}

}  // namespace

TEST_CASE("explain finds planted fireflies in binary and JSON dumps", "[explain]") {
  Header h;
  h.fullResolution = {40, 30};
  const Point2i target{17, 12};
  auto samples = RandomSamples({{-2, -2}, {42, 32}}, 30000, 5, 1.f);
  // three fireflies reaching the target pixel, at known indices; a bright splat on it
  const size_t planted[3] = {1234, 20000, 29999};
  const float bright[3] = {5000.f, 20000.f, 800.f};
  for (int i = 0; i < 3; ++i) samples[planted[i]] = MakeRecord(17.3f + 0.2f * float(i), 12.6f, bright[i], 1.f);
  std::vector<Record> splats = RandomSamples({{0, 0}, {40, 30}}, 200, 6, 1.f);
  splats[77] = MakeRecord(17.5f, 12.5f, 300.f, 1.f);
  const size_t kBlock = 1000;
  WriteFile(TempPath("ff.bin"), BinaryDump(h, samples, splats, kBlock));
  WriteFile(TempPath("ff.json"), JsonDump(h, samples, splats));
  // the same without them (the firefly samples replaced by nothing: dropped)
  std::vector<Record> cleanS, cleanP = splats;
  for (size_t i = 0; i < samples.size(); ++i)
    if (i != planted[0] && i != planted[1] && i != planted[2]) cleanS.push_back(samples[i]);
  cleanP.erase(cleanP.begin() + 77);
  WriteFile(TempPath("ff-clean.bin"), BinaryDump(h, cleanS, cleanP, kBlock));
  for (const std::string& in : {TempPath("ff.bin"), TempPath("ff.json")}) {
    CAPTURE(in);
    ExplainOptions o;
    o.rec.read.inputs = {in};
    o.rec.film.filter = DefaultFilterParams(FilterKind::Gaussian);
    o.rec.develop.splatScale = 0.25f;
    o.pixels = {target};
    o.top = 4;
    const std::vector<PixelExplanation> e = Explain(o);
    REQUIRE(e.size() == 1);
    REQUIRE(e[0].top.size() == 4);
    // by part of the value: 20000, 5000, then the splat (0.25 * 300 = 75 against ~800 * f / W), or the 800 one
    CHECK(e[0].top[0].kind == 1);
    CHECK(e[0].top[0].index == planted[1]);
    CHECK(e[0].top[1].index == planted[0]);
    bool splat = false, third = false;
    for (const Contribution& c : e[0].top) {
      if (c.kind == 2) splat |= c.index == 77;
      if (c.kind == 1) third |= c.index == planted[2];
    }
    CHECK(splat);
    CHECK(third);
    const bool json = in.find(".json") != std::string::npos;
    for (const Contribution& c : e[0].top) {
      CHECK(c.json == json);
      if (c.kind == 1) {
        // binary: 48-byte header, then blocks of kBlock records, each behind its 8-byte header
        const uint64_t want = json ? c.index : 48 + (c.index / kBlock + 1) * 8 + c.index * sizeof(Record);
        CHECK(c.offset == want);
        CHECK(c.rec.L[0] == samples[c.index].L[0]);
      } else {
        const uint64_t blocks = (samples.size() + kBlock - 1) / kBlock;
        const uint64_t want = json ? c.index : 48 + blocks * 8 + samples.size() * sizeof(Record) + 8 + c.index * sizeof(Record);
        CHECK(c.offset == want);
      }
    }
    double shares = 0;
    for (const Contribution& c : e[0].top) shares += c.share;
    CHECK(shares > 0.9);
    CHECK(shares < 1.0001);
    // the value is reconstruct's pixel; without the top four it is the clean dump's pixel
    for (int c = 0; c < 3; ++c) {
      CHECK(float(e[0].value[c]) == Pixel(in, FilterKind::Gaussian, target, c, 0.25f));
      const float clean = Pixel(TempPath("ff-clean.bin"), FilterKind::Gaussian, target, c, 0.25f);
      CHECK(std::abs(float(e[0].without[c]) - clean) <= 1e-5f * clean);
    }
  }
}

TEST_CASE("explain: --top-pixels finds the firefly, and bad pixels and stdin are refused", "[explain]") {
  Header h;
  h.fullResolution = {20, 20};
  auto samples = RandomSamples({{-2, -2}, {22, 22}}, 8000, 8, 1.f);
  samples[4321] = MakeRecord(6.5f, 9.5f, 1e6f, 1.f);
  WriteFile(TempPath("tp.bin"), BinaryDump(h, samples));
  ReconstructOptions r;
  r.read.inputs = {TempPath("tp.bin")};
  r.film.filter = DefaultFilterParams(FilterKind::Box);
  const std::vector<Point2i> px = BrightestPixels(r, 1);
  REQUIRE(px.size() == 1);
  CHECK(px[0].x == 6);
  CHECK(px[0].y == 9);
  ExplainOptions o;
  o.rec = r;
  o.pixels = {{20, 3}};
  CHECK_THROWS_AS(Explain(o), UsageError);
  o.pixels = {{6, 9}};
  o.top = 1;
  const auto e = Explain(o);
  CHECK(e[0].top[0].index == 4321);
  CHECK(e[0].top[0].share > 0.99);
  r.read.inputs = {"-"};
  CHECK_THROWS_AS(BrightestPixels(r, 1), UsageError);
}

TEST_CASE("explain ranks samples and splats by their part of the value", "[explain]") {
  // a bdpt-like pixel: 64 camera samples (weight sum 64 under the box) and a
  // splat scale of 1/64; the splat of luminance 10 is a tenth of the value,
  // a sample of L = 1 one sixty-fourth of it
  Header h;
  h.fullResolution = {4, 4};
  std::vector<Record> s, sp;
  for (int i = 0; i < 64; ++i) s.push_back(MakeRecord(1.1f + 0.01f * float(i % 8), 1.1f + 0.01f * float(i / 8), 1.f, 1.f));
  sp.push_back(MakeRecord(1.5f, 1.5f, 10.f, 1.f));
  WriteFile(TempPath("rank.bin"), BinaryDump(h, s, sp));
  ExplainOptions o;
  o.rec.read.inputs = {TempPath("rank.bin")};
  o.rec.develop.splatScale = 1.f / 64;
  o.pixels = {{1, 1}};
  o.top = 1;
  auto e = Explain(o);
  REQUIRE(e[0].top.size() == 1);
  CHECK(e[0].top[0].kind == 2);
  CHECK(std::abs(e[0].top[0].share - (10.0 / 64) / (1 + 10.0 / 64)) < 1e-6);
  // all the samples and the splat removed: nothing is left, exactly
  o.top = 100;
  e = Explain(o);
  CHECK(e[0].top.size() == 65);
  for (int c = 0; c < 3; ++c) CHECK(e[0].without[c] == 0.0);
  // many pixels at once (the pixel map): the same answer for each
  o.top = 1;
  o.pixels.clear();
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) o.pixels.push_back({x, y});
  e = Explain(o);
  REQUIRE(e.size() == 16);
  CHECK(e[5].pixel.x == 1);
  CHECK(e[5].top[0].kind == 2);
  CHECK(e[0].top.empty());
}
