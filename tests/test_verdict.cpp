// The verdict (src/image/verdict.h): thresholds -> pass / warn / fail / cannot judge.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "image/compare.h"
#include "base/errors.h"
#include "image/verdict.h"
#include "image/image_writer.h"
#include "test_util.h"

using namespace pbrtfilm;

namespace {

// A and B of `n` grey pixels: B = 1, A = 1 + d[i] on every channel of pixel i.
DiffStats Tally(const std::vector<float>& d, const PixelRules& rules) {
  DiffAccumulator acc(rules);
  for (size_t i = 0; i < d.size(); ++i) {
    const float a[3] = {1 + d[i], 1 + d[i], 1 + d[i]}, b[3] = {1, 1, 1};
    acc.AddPixel(a, b, 3, int(i), 0);
  }
  return acc.Finish();
}

VerdictOptions Options(std::vector<std::pair<std::string, double>> numbers, bool defaultPixelTest = true,
                       std::string allowFailures = "") {
  ThresholdArgs t;
  t.numbers = std::move(numbers);
  t.allowFailures = std::move(allowFailures);
  return MakeVerdictOptions(t, defaultPixelTest);
}

Verdict JudgeDiffs(const std::vector<float>& d, const VerdictOptions& o) { return Judge(Tally(d, o.rules), o); }

}  // namespace

TEST_CASE("verdict: no options fails any difference over 1e-6, passes identical images", "[verdict]") {
  const VerdictOptions o = Options({});
  CHECK(o.rules.fail.on);
  CHECK(JudgeDiffs({0, 0, 0}, o).level == Verdict::Pass);
  CHECK(JudgeDiffs({0, 0, 0}, o).ExitCode() == kExitOk);
  CHECK(JudgeDiffs({0, 5e-7f, 0}, o).level == Verdict::Pass);  // under idiff's default
  const Verdict v = JudgeDiffs({0, 1e-3f, 0}, o);
  CHECK(v.level == Verdict::Fail);
  CHECK(v.ExitCode() == kExitDiffer);
  REQUIRE(v.failed.size() == 1);
  CHECK(v.failed[0].find("1 of 3 pixels") != std::string::npos);
}

TEST_CASE("verdict: only metric thresholds judge alone; reconstruct has no default", "[verdict]") {
  const VerdictOptions rmse = Options({{"--fail-rmse", 0.5}});
  CHECK_FALSE(rmse.rules.fail.on);
  CHECK(JudgeDiffs({0.1f, 0.1f}, rmse).level == Verdict::Pass);
  CHECK(JudgeDiffs({1, 1}, rmse).level == Verdict::Fail);
  const VerdictOptions none = Options({}, false);
  CHECK_FALSE(none.Active());
  CHECK(JudgeDiffs({100, 100}, none).level == Verdict::Pass);
}

TEST_CASE("verdict: relative threshold is idiff's, against the mean of |A| and |B|", "[verdict]") {
  // A = 1.5, B = 1: |A-B| = 0.5, mean of the magnitudes 1.25, relative 0.4
  CHECK(JudgeDiffs({0.5f}, Options({{"--fail-relative", 0.39}})).level == Verdict::Fail);
  CHECK(JudgeDiffs({0.5f}, Options({{"--fail-relative", 0.41}})).level == Verdict::Pass);
  // both tests must be met: the absolute one alone passes it
  CHECK(JudgeDiffs({0.5f}, Options({{"--fail-relative", 0.1}, {"--fail-threshold", 0.6}})).level == Verdict::Pass);
  PixelRule r;
  r.threshold = 0;
  r.relative = 0.5;
  CHECK(r.Over(3, 1));        // 2 > 0.5 * 2
  CHECK_FALSE(r.Over(1.1, 1));  // 0.1 < 0.5 * 1.05
}

TEST_CASE("verdict: allowed failures as a count or a share, and the hard limit", "[verdict]") {
  const std::vector<float> d = {0, 0.1f, 0.1f, 0, 0, 0, 0, 0, 0, 0};  // 2 of 10 pixels off
  CHECK(JudgeDiffs(d, Options({}, true, "2")).level == Verdict::Pass);
  CHECK(JudgeDiffs(d, Options({}, true, "1")).level == Verdict::Fail);
  CHECK(JudgeDiffs(d, Options({}, true, "20%")).level == Verdict::Pass);
  CHECK(JudgeDiffs(d, Options({}, true, "19%")).level == Verdict::Fail);
  CHECK(JudgeDiffs(d, Options({{"--fail-percent", 20}})).level == Verdict::Pass);
  const Verdict hard = JudgeDiffs(d, Options({{"--hard-fail", 0.05}}, true, "100%"));
  CHECK(hard.level == Verdict::Fail);
  REQUIRE(hard.failed.size() == 1);
  CHECK(hard.failed[0].find("--hard-fail 0.05: 2 pixels") == 0);
  CHECK(JudgeDiffs(d, Options({{"--hard-fail", 0.2}}, true, "100%")).level == Verdict::Pass);
  double count = -1, share = -1;
  ParseAllowance("--allow-failures", "0.5%", count, share);
  CHECK(share == Approx(0.005));
  CHECK(count == -1);
  CHECK_THROWS_AS(ParseAllowance("--allow-failures", "1.5", count, share), UsageError);
  CHECK_THROWS_AS(ParseAllowance("--allow-failures", "101%", count, share), UsageError);
  CHECK_THROWS_AS(ParseAllowance("--allow-failures", "x", count, share), UsageError);
}

TEST_CASE("verdict: warnings exit 0 and say why, a failure wins", "[verdict]") {
  const std::vector<float> d = {0, 0.1f, 0};
  const Verdict w = JudgeDiffs(d, Options({{"--fail-threshold", 1}, {"--warn-threshold", 0.05}}));
  CHECK(w.level == Verdict::Warn);
  CHECK(w.ExitCode() == kExitOk);
  REQUIRE(w.warned.size() == 1);
  CHECK(w.warned[0].find("--warn-threshold 0.05: 1 of 3 pixels") == 0);
  CHECK(JudgeDiffs(d, Options({{"--fail-threshold", 1}, {"--hard-warn", 0.2}})).level == Verdict::Pass);
  CHECK(JudgeDiffs(d, Options({{"--fail-threshold", 1}, {"--hard-warn", 0.05}})).level == Verdict::Warn);
  const Verdict f = JudgeDiffs(d, Options({{"--fail-threshold", 0.05}, {"--warn-threshold", 0.05}}));
  CHECK(f.level == Verdict::Fail);
  CHECK(f.warned.size() == 1);
  CHECK(Worse(w, f).level == Verdict::Fail);
  CHECK(Worse(f, CannotJudge("x")).ExitCode() == kExitCannotJudge);
}

TEST_CASE("verdict: nothing comparable or a NaN only in A cannot be judged", "[verdict]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  DiffAccumulator all;
  const float a[3] = {1, 2, 3}, bnan[3] = {nan, nan, nan};
  all.AddPixel(a, bnan, 3, 0, 0);
  const DiffStats s = all.Finish();
  CHECK_FALSE(s.Comparable());
  CHECK(s.rmse == 0);  // no figure: the verdict says why, never "pass"
  for (bool dflt : {true, false}) {
    const Verdict v = Judge(s, Options({}, dflt));
    CHECK(v.level == Verdict::CannotJudge);
    CHECK(v.ExitCode() == kExitCannotJudge);
    CHECK(std::string(v.Name()) == "cannot-judge");
  }
  DiffAccumulator one;
  const float anan[3] = {nan, 1, 1}, b[3] = {1, 1, 1};
  one.AddPixel(anan, b, 3, 0, 0);
  one.AddPixel(b, b, 3, 1, 0);
  const DiffStats m = one.Finish();
  CHECK(m.mismatch == 1);
  CHECK(m.values == 5);
  CHECK(Judge(m, Options({{"--fail-threshold", 10}})).level == Verdict::CannotJudge);
  CHECK(Judge(m, Options({}, false)).level == Verdict::Pass);  // reconstruct without thresholds: figures only
  // the same NaN in both is not a mismatch
  DiffAccumulator same;
  same.AddPixel(bnan, bnan, 3, 0, 0);
  same.AddPixel(b, b, 3, 1, 0);
  CHECK(Judge(same.Finish(), Options({})).level == Verdict::Pass);
}

TEST_CASE("verdict: the figures are over the values finite in both", "[verdict]") {
  DiffAccumulator acc;
  const float a0[3] = {1, 2, 3}, b0[3] = {1, 2, 5}, a1[3] = {0, 0, 0}, b1[3] = {1, 0, 0};
  acc.AddPixel(a0, b0, 3, 4, 7);
  acc.AddPixel(a1, b1, 3, 5, 7);
  const DiffStats s = acc.Finish();
  CHECK(s.values == 6);
  CHECK(s.maxAbs == 2);
  CHECK(s.maxX == 4);
  CHECK(s.maxC == 2);
  CHECK(s.rmse == Approx(std::sqrt(5.0 / 6)));
  CHECK(s.meanAbs == Approx(0.5));
  CHECK(s.Psnr(1) == Approx(20 * std::log10(1 / std::sqrt(5.0 / 6))));
  const Verdict v = Judge(s, Options({{"--fail-psnr", 10}, {"--warn-max", 1}}));
  CHECK(v.level == Verdict::Fail);
  CHECK(v.warned.size() == 1);
}

TEST_CASE("verdict: usage errors name the option", "[verdict]") {
  CHECK_THROWS_WITH(Options({{"--fail-threshold", -1}}), Catch::Contains("--fail-threshold"));
  CHECK_THROWS_WITH(Options({{"--fail-relative", NAN}}), Catch::Contains("--fail-relative"));
  CHECK_THROWS_WITH(Options({{"--hard-fail", 0}}), Catch::Contains("--hard-fail"));
  CHECK_THROWS_WITH(Options({{"--fail-percent", 300}}), Catch::Contains("--fail-percent must be in [0, 100]"));
  CHECK_NOTHROW(Options({{"--hard-fail", INFINITY}}));
}

TEST_CASE("verdict: viridis runs dark to bright and the stream formats are recognised", "[verdict]") {
  float lo[3], mid[3], hi[3];
  Viridis(0, lo);
  Viridis(0.5, mid);
  Viridis(1, hi);
  const auto lum = [](const float* c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
  CHECK(lum(lo) < lum(mid));
  CHECK(lum(mid) < lum(hi));
  CHECK(hi[2] < hi[0]);  // yellow at the top, purple at the bottom
  CHECK(lo[2] > lo[1]);
  CHECK(SniffImageFormat(std::string("\x76\x2f\x31\x01rest", 8)) == "exr");
  CHECK(SniffImageFormat("PF\n4 4\n-1\n") == "pfm");
  CHECK(SniffImageFormat("\x89PNG\r\n") == "png");
  CHECK(SniffImageFormat("PBRTSMP") == "");
}

namespace {

// An image of `full` with data window `dw`: values from a hash of the pixel,
// some huge (half overflows), some NaN and Inf, negative ones.
Image Pattern(Point2i full, Bounds2i dw, unsigned seed) {
  Image img;
  img.fullResolution = full;
  img.dataWindow = dw;
  img.rgb.resize(size_t(dw.Area()) * 3);
  for (size_t i = 0; i < img.rgb.size(); ++i) {
    const unsigned h = (unsigned(i) + seed) * 2654435761u;
    img.rgb[i] = h % 97 == 0   ? std::numeric_limits<float>::quiet_NaN()
                 : h % 89 == 0 ? std::numeric_limits<float>::infinity()
                 : h % 83 == 0 ? 1e6f
                               : float(int(h % 2001) - 1000) / 7.f;
  }
  return img;
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  REQUIRE(f);
  REQUIRE(std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size());
  REQUIRE(std::fclose(f) == 0);
}

// The same image by both readers: pixels (bit for bit), windows and counts.
void SameReading(const std::string& a, const std::string& b, bool native) {
  INFO(a << " vs " << b);
  CompareOptions o;
  o.keepPixels = true;
  const CompareResult got = CompareImages(a, b, o);
  CHECK(got.readNatively == native);
  o.reader = CompareReader::OpenImageIO;
  const CompareResult want = CompareImages(a, b, o);
  CHECK_FALSE(want.readNatively);
  CHECK(got.channelsA == want.channelsA);
  CHECK(got.channelsB == want.channelsB);
  CHECK(got.sameDataWindow == want.sameDataWindow);
  CHECK(got.fullResolution.x == want.fullResolution.x);
  CHECK(got.fullResolution.y == want.fullResolution.y);
  CHECK(got.window == want.window);
  REQUIRE(got.a.size() == want.a.size());
  REQUIRE(got.b.size() == want.b.size());
  CHECK(std::memcmp(got.a.data(), want.a.data(), got.a.size() * sizeof(float)) == 0);
  CHECK(std::memcmp(got.b.data(), want.b.data(), got.b.size() * sizeof(float)) == 0);
  CHECK(got.stats.values == want.stats.values);
  CHECK(got.stats.maxAbs == want.stats.maxAbs);
}

std::string PfmBytes(const char* magic, int w, int h, const char* scale, const std::vector<float>& v, bool big) {
  std::string s = std::string(magic) + "\n" + std::to_string(w) + " " + std::to_string(h) + "\n" + scale + "\n";
  for (float f : v) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    if (big) u = __builtin_bswap32(u);
    s.append(reinterpret_cast<const char*>(&u), 4);
  }
  return s;
}

}  // namespace

TEST_CASE("compare: its own EXR and PFM reading is OpenImageIO's, and it declines what it cannot vouch for",
          "[verdict]") {
  const Point2i full{37, 23};
  const Bounds2i all{{0, 0}, {37, 23}}, crop{{5, 3}, {30, 20}}, other{{1, 9}, {36, 22}};
  const std::string d = test::TempPath("compare-readers");
  Metadata md;
  WriteOptions half;
  half.half = true;
  WriteOptions zip;
  zip.exrCompression = "piz";
  WriteImage(d + "-full.exr", Pattern(full, all, 1), {}, md);
  WriteImage(d + "-full2.exr", Pattern(full, all, 2), zip, md);
  WriteImage(d + "-half.exr", Pattern(full, all, 3), half, md);
  WriteImage(d + "-crop.exr", Pattern(full, crop, 4), {}, md);
  WriteImage(d + "-other.exr", Pattern(full, other, 5), half, md);
  WriteImage(d + "-aov.exr", Pattern(full, crop, 6), {}, md,
             {{"variance.R", std::vector<float>(size_t(crop.Area()), 0.5f)},
              {"half0.B", std::vector<float>(size_t(crop.Area()), -2.f)},
              {"A", std::vector<float>(size_t(crop.Area()), 1.f)}});
  WriteImage(d + "-full.pfm", Pattern(full, all, 7), {}, md);
  WriteImage(d + "-crop.pfm", Pattern({25, 17}, {{0, 0}, {25, 17}}, 8), {}, md);
  const Image small = Pattern({4, 3}, {{0, 0}, {4, 3}}, 9);
  const std::vector<float> v(small.rgb.begin(), small.rgb.end());
  WriteBytes(d + "-le.pfm", PfmBytes("PF", 4, 3, "-1.0", v, false));
  WriteBytes(d + "-be.pfm", PfmBytes("PF", 4, 3, "1", v, true));

  // read by pbrtfilm: the same as OpenImageIO, pair by pair
  SameReading(d + "-full.exr", d + "-full2.exr", true);
  SameReading(d + "-full.exr", d + "-half.exr", true);
  SameReading(d + "-crop.exr", d + "-full.exr", true);
  SameReading(d + "-crop.exr", d + "-other.exr", true);  // the union of two windows
  SameReading(d + "-aov.exr", d + "-crop.exr", true);    // R, G, B first, whatever the channels' names
  SameReading(d + "-full.pfm", d + "-full.exr", true);   // rows bottom to top
  SameReading(d + "-le.pfm", d + "-be.pfm", true);       // either byte order
  // pbrt-v3's own images (its EXR and PFM of each case, cropped ones too)
  for (const char* c : {"A-killeroo-path-gaussian", "C-killeroo-path-triangle-crop"}) {
    const std::string base = std::string(PBRTFILM_SHARED_DATA) + "/pbrt-v3/" + c;
    SameReading(base + ".exr", base + ".exr", true);
    SameReading(base + ".pfm", base + ".pfm", true);
  }

  // declined, and read by OpenImageIO to the same result
  WriteBytes(d + "-scale2.pfm", PfmBytes("PF", 4, 3, "-2", v, false));  // OpenImageIO multiplies by 2
  SameReading(d + "-scale2.pfm", d + "-le.pfm", false);
  WriteBytes(d + "-trail.pfm", PfmBytes("PF", 4, 3, "-1", v, false) + "tail");
  SameReading(d + "-trail.pfm", d + "-le.pfm", false);
  WriteImage(d + "-crop.png", Pattern(full, all, 10), {}, md);
  SameReading(d + "-crop.png", d + "-full.exr", false);
  // refusals are OpenImageIO's, with its messages
  WriteBytes(d + "-short.pfm", PfmBytes("PF", 4, 3, "-1", v, false).substr(0, 40));
  CompareOptions o;
  CHECK_THROWS_AS(CompareImages(d + "-short.pfm", d + "-le.pfm", o), CannotJudgeError);
  CHECK_THROWS_WITH(CompareImages(d + "-full.exr", d + "-crop.pfm", o), Catch::Contains("display windows differ"));
  for (const char* s : {"-full.exr", "-full2.exr", "-half.exr", "-crop.exr", "-other.exr", "-aov.exr", "-full.pfm",
                        "-crop.pfm", "-le.pfm", "-be.pfm", "-scale2.pfm", "-trail.pfm", "-crop.png", "-short.pfm"})
    std::remove((d + s).c_str());
}
