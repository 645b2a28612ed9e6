#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "base/errors.h"
#include "image/partial.h"
#include "pipeline/reconstruct.h"
#include "pipeline/run.h"
#include "test_util.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

// float ulps between a and b (same sign assumed or both tiny)
int64_t Ulps(float a, float b) {
  int32_t ia, ib;
  std::memcpy(&ia, &a, 4);
  std::memcpy(&ib, &b, 4);
  if ((ia < 0) != (ib < 0)) return a == b ? 0 : INT64_MAX;
  return std::abs(int64_t(ia) - int64_t(ib));
}

ReconstructOptions Opts(std::vector<std::string> in, const std::string& out) {
  ReconstructOptions o;
  o.read.inputs = std::move(in);
  o.write.output = out;
  o.film.filter = DefaultFilterParams(FilterKind::Mitchell);
  o.report.quiet = true;
  o.read.threads = 2;
  return o;
}

Header H() {
  Header h;
  h.fullResolution = {61, 43};
  return h;
}

}  // namespace

TEST_CASE("four shards merged equal the single run within 1 ulp", "[merge]") {
  auto s = RandomSamples({{-2, -2}, {63, 45}}, 40000, 5, 20.f);
  auto sp = RandomSamples({{0, 0}, {61, 43}}, 800, 6);
  WriteFile(TempPath("all.bin"), BinaryDump(H(), s, sp));
  std::vector<std::string> parts;
  for (int k = 0; k < 4; ++k) {
    std::vector<Record> a(s.begin() + long(k * 10000), s.begin() + long((k + 1) * 10000));
    std::vector<Record> b(sp.begin() + long(k * 200), sp.begin() + long((k + 1) * 200));
    WriteFile(TempPath("shard" + std::to_string(k) + ".bin"), BinaryDump(H(), a, b, 999));
    auto o = Opts({TempPath("shard" + std::to_string(k) + ".bin")}, TempPath("part" + std::to_string(k) + ".exr"));
    o.write.partial = true;
    RunReconstruct(o);
    parts.push_back(o.write.output);
  }
  Image single = Reconstruct(Opts({TempPath("all.bin")}, "")).image;
  MergeResult m = MergePartials(parts);
  CHECK(m.samples == 40000);
  CHECK(m.splats == 800);
  Image merged = Develop(*m.film, {m.splatScale, m.scale, 2});
  REQUIRE(merged.rgb.size() == single.rgb.size());
  int64_t worst = 0;
  for (size_t i = 0; i < single.rgb.size(); ++i) worst = std::max(worst, Ulps(merged.rgb[i], single.rgb[i]));
  std::printf("merge shards: worst difference %lld ulp over %zu values\n", (long long)worst, single.rgb.size());
  CHECK(worst <= 1);
}

TEST_CASE("a frame split into 4 crop windows merges into the full frame with no seam", "[merge]") {
  auto s = RandomSamples({{-2, -2}, {63, 45}}, 30000, 7);
  WriteFile(TempPath("frame.bin"), BinaryDump(H(), s));
  Image full = Reconstruct(Opts({TempPath("frame.bin")}, "")).image;
  std::vector<std::string> parts;
  const std::array<float, 4> crops[] = {{0, 0.4f, 0, 0.55f}, {0.4f, 1, 0, 0.55f}, {0, 0.4f, 0.55f, 1}, {0.4f, 1, 0.55f, 1}};
  for (int k = 0; k < 4; ++k) {
    auto o = Opts({TempPath("frame.bin")}, TempPath("crop" + std::to_string(k) + ".exr"));
    o.film.crop = crops[k];
    o.write.partial = true;
    RunReconstruct(o);
    parts.push_back(o.write.output);
  }
  MergeResult m = MergePartials(parts);
  CHECK(m.film->GetCroppedPixelBounds() == Bounds2i{{0, 0}, {61, 43}});
  Image merged = Develop(*m.film, {});
  REQUIRE(merged.rgb.size() == full.rgb.size());
  int64_t worst = 0;
  for (size_t i = 0; i < full.rgb.size(); ++i) worst = std::max(worst, Ulps(merged.rgb[i], full.rgb[i]));
  std::printf("merge crops: worst difference %lld ulp\n", (long long)worst);
  CHECK(worst <= 1);
  // and a merged partial merges again to the same image
  WritePartial(TempPath("merged.exr"), *m.film, m.metadata, {});
  MergeResult again = MergePartials({TempPath("merged.exr")});
  Image twice = Develop(*again.film, {});
  CHECK(std::memcmp(twice.rgb.data(), merged.rgb.data(), merged.rgb.size() * 4) == 0);
}

TEST_CASE("incompatible partial films are refused", "[merge]") {
  auto s = RandomSamples({{0, 0}, {61, 43}}, 2000, 8);
  WriteFile(TempPath("i.bin"), BinaryDump(H(), s));
  Header h2 = H();
  h2.fullResolution = {62, 43};
  WriteFile(TempPath("i2.bin"), BinaryDump(h2, s));
  auto base = Opts({TempPath("i.bin")}, TempPath("ia.exr"));
  base.write.partial = true;
  RunReconstruct(base);
  auto other = base;
  other.write.output = TempPath("ib.exr");
  other.film.filter.radius = {1.5f, 1.5f};
  RunReconstruct(other);
  CHECK_THROWS_WITH(MergePartials({TempPath("ia.exr"), TempPath("ib.exr")}),
                    Catch::Contains("cannot be merged with") && Catch::Contains("filter_xradius"));
  other = base;
  other.write.output = TempPath("ic.exr");
  other.film.filter = DefaultFilterParams(FilterKind::Gaussian);
  RunReconstruct(other);
  CHECK_THROWS_WITH(MergePartials({TempPath("ia.exr"), TempPath("ic.exr")}), Catch::Contains("filter gaussian vs mitchell"));
  other = base;
  other.read.inputs = {TempPath("i2.bin")};
  other.write.output = TempPath("id.exr");
  RunReconstruct(other);
  CHECK_THROWS_WITH(MergePartials({TempPath("ia.exr"), TempPath("id.exr")}), Catch::Contains("resolution 62 x 43 vs 61 x 43"));
  // a normal image is not a partial film
  auto img = Opts({TempPath("i.bin")}, TempPath("img.exr"));
  RunReconstruct(img);
  CHECK_THROWS_WITH(MergePartials({TempPath("img.exr")}), Catch::Contains("not a pbrtfilm partial film"));
}

TEST_CASE("count and variance channels match a direct computation", "[merge][aov]") {
  // box filter r = 0.5 but a pixel-centre offset of 0.3 with triangle r = 1 gives unequal weights
  FilmSettings fs;
  fs.header.fullResolution = {4, 4};
  fs.filter = DefaultFilterParams(FilterKind::Triangle);
  fs.filter.radius = {1.f, 1.f};
  fs.tableSize = 0;  // exact weights, so the direct computation below is the filter itself
  fs.stats = true;
  Film film(fs);
  std::vector<Record> recs;
  const float xs[] = {1.5f, 1.7f, 1.2f, 2.1f, 1.9f}, Ls[] = {1.f, 3.f, 0.5f, 2.f, 4.f}, ws[] = {1.f, 0.5f, 2.f, 1.f, 1.f};
  for (int i = 0; i < 5; ++i) {
    Record r;
    r.px = xs[i];
    r.py = 1.5f;
    r.L[0] = r.L[1] = r.L[2] = Ls[i];
    r.weight = ws[i];
    recs.push_back(r);
  }
  {
    TileScheduler sched(film, 1);
    SampleChunk c;
    c.samples.assign(recs.begin(), recs.end());
    sched.AddChunk(c);
  }
  // pixel (1, 1): centre 1.5
  double W = 0, WY = 0, W2 = 0, n = 0;
  std::vector<double> wi, yi;
  for (auto& r : recs) {
    const double w = double(Evaluate(fs.filter, {1.5f - r.px, 0.f}));
    if (std::abs(1.5 - double(r.px)) > 1.0) continue;
    const double y = double(0.212671f + 0.715160f + 0.072169f) * double(r.L[0]) * double(r.weight);
    wi.push_back(w);
    yi.push_back(y);
    W += w;
    WY += w * y;
    W2 += w * w;
    n += 1;
  }
  const double mu = WY / W;
  double var = 0;
  for (size_t i = 0; i < wi.size(); ++i) var += wi[i] * wi[i] * (yi[i] - mu) * (yi[i] - mu);
  var /= W * W;
  const auto count = AovChannel(film, "count"), variance = AovChannel(film, "variance"), weight = AovChannel(film, "weight");
  CHECK(count[1 * 4 + 1] == float(n));
  CHECK(weight[1 * 4 + 1] == Approx(W).epsilon(1e-6));
  CHECK(variance[1 * 4 + 1] == Approx(var).epsilon(1e-5));
  std::printf("variance: direct %.9g, channel %.9g (count %g)\n", var, double(variance[5]), n);
}
