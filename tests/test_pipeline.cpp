#include <catch2/catch.hpp>

#include <OpenImageIO/imagebuf.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <random>
#include <fstream>
#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "base/color.h"
#include "film/engine_options.h"
#include "base/errors.h"
#include "base/output_file.h"
#include "pipeline/reconstruct.h"
#include "pipeline/run.h"
#include "pipeline/report.h"
#include "film/tile_scheduler.h"
#include "test_util.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

bool Exists(const std::string& p) {
  struct stat st {};
  return stat(p.c_str(), &st) == 0;
}

std::string Slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

ReconstructOptions Opts(const std::string& in, const std::string& out, FilterKind k = FilterKind::Gaussian) {
  ReconstructOptions o;
  o.read.inputs = {in};
  o.write.output = out;
  o.film.filter = DefaultFilterParams(k);
  o.report.quiet = true;
  return o;
}

}  // namespace

TEST_CASE("binary and JSON encodings give identical images, and threads and chunks do not matter",
          "[pipeline]") {
  Header h;
  h.fullResolution = {41, 29};
  h.cropWindow = {0.1f, 0.95f, 0.f, 0.8f};
  auto s = RandomSamples({{-3, -3}, {44, 32}}, 9000, 21);
  auto sp = RandomSamples({{0, 0}, {41, 29}}, 200, 22);
  WriteFile(TempPath("e.bin"), BinaryDump(h, s, sp, 517));
  WriteFile(TempPath("e.json"), JsonDump(h, s, sp));
  auto o = Opts(TempPath("e.bin"), "", FilterKind::Mitchell);
  o.read.threads = 1;
  Image a = Reconstruct(o).image;
  o.read.inputs = {TempPath("e.json")};
  o.read.threads = 2;
  o.read.chunkRecords = 1000;
  ReconstructResult rj = Reconstruct(o);
  REQUIRE(a.rgb.size() == rj.image.rgb.size());
  CHECK(std::memcmp(a.rgb.data(), rj.image.rgb.data(), a.rgb.size() * 4) == 0);
  CHECK(rj.stats.samples == 9000);
  CHECK(rj.stats.splats == 200);
  o.read.inputs = {TempPath("e.bin")};
  o.read.threads = 3;
  o.read.chunkRecords = 77;
  Image c = Reconstruct(o).image;
  CHECK(std::memcmp(a.rgb.data(), c.rgb.data(), a.rgb.size() * 4) == 0);
}

TEST_CASE("an ordered dump (tile lists of indices, three chunk buffers) gives the same bits in any chunking",
          "[pipeline]") {
  // pixel after pixel, 6 samples each, over 3 x 2 tiles: most chunks are
  // listed by index and accumulated from the reader's buffers
  Header h;
  h.fullResolution = {150, 100};
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  // scattered records first and in the middle: the listing changes between chunks
  std::vector<Record> s = RandomSamples({{-2, -2}, {152, 102}}, 20000, 10);
  for (int y = 0; y < 100; ++y) {
    if (y == 50) {
      auto more = RandomSamples({{-2, -2}, {152, 102}}, 20000, 11);
      s.insert(s.end(), more.begin(), more.end());
    }
    for (int x = 0; x < 150; ++x)
      for (int k = 0; k < 6; ++k) s.push_back(MakeRecord(x + u(rng), y + u(rng), 4 * u(rng), 0.5f + u(rng)));
  }
  WriteFile(TempPath("ord.bin"), BinaryDump(h, s, {}, 333));
  auto o = Opts(TempPath("ord.bin"), "", FilterKind::Gaussian);
  o.read.threads = 1;
  o.read.chunkRecords = s.size();
  Image a = Reconstruct(o).image;
  for (Listing listing : {Listing::Auto, Listing::Index, Listing::Copy})
    for (size_t chunk : {size_t(4096), size_t(1000), size_t(77)}) {
      CAPTURE(int(listing), chunk);
      o.engine.listing = listing;
      o.read.threads = 2;
      o.read.chunkRecords = chunk;
      Image b = Reconstruct(o).image;
      o.engine.listing = Listing::Auto;
      REQUIRE(a.rgb.size() == b.rgb.size());
      CHECK(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * 4) == 0);
    }
}

TEST_CASE("engine options come from the environment, and a bad value is a usage error", "[pipeline]") {
  const char* names[] = {"PBRTFILM_KERNEL", "PBRTFILM_LISTING", "PBRTFILM_FAST_PATHS"};
  std::vector<std::pair<bool, std::string>> saved;
  for (const char* n : names) {
    const char* v = std::getenv(n);
    saved.push_back({v != nullptr, v ? v : ""});
    unsetenv(n);
  }
  const EngineOptions d = EngineOptions::FromEnvironment();
  CHECK(d.kernel == BestKernelIsa());
  CHECK(d.listing == Listing::Auto);
  CHECK(d.fastPaths);
  setenv("PBRTFILM_KERNEL", "portable", 1);
  setenv("PBRTFILM_LISTING", "copy", 1);
  setenv("PBRTFILM_FAST_PATHS", "0", 1);
  const EngineOptions e = EngineOptions::FromEnvironment();
  CHECK(e.kernel == KernelIsa::Portable);
  CHECK(e.listing == Listing::Copy);
  CHECK(!e.fastPaths);
  setenv("PBRTFILM_LISTING", "", 1);  // empty: the default
  CHECK(EngineOptions::FromEnvironment().listing == Listing::Auto);
  for (const char* n : names) {
    const std::string before = std::getenv(n);
    setenv(n, "bogus", 1);
    CAPTURE(n);
    CHECK_THROWS_AS(EngineOptions::FromEnvironment(), UsageError);
    setenv(n, before.c_str(), 1);
  }
  for (size_t k = 0; k < saved.size(); ++k) {
    if (saved[k].first)
      setenv(names[k], saved[k].second.c_str(), 1);
    else
      unsetenv(names[k]);
  }
}

TEST_CASE("EXR carries the windows and the metadata, and --crop overrides the dump", "[output]") {
  Header h;
  h.fullResolution = {50, 40};
  auto s = RandomSamples({{-2, -2}, {52, 42}}, 5000, 1);
  WriteFile(TempPath("w.bin"), BinaryDump(h, s));
  auto o = Opts(TempPath("w.bin"), TempPath("w.exr"));
  o.film.crop = std::array<float, 4>{0.2f, 0.7f, 0.3f, 0.9f};
  RunReconstruct(o);
  OIIO::ImageBuf b(TempPath("w.exr"));
  REQUIRE(b.init_spec(TempPath("w.exr"), 0, 0));
  const OIIO::ImageSpec& sp = b.spec();
  CHECK(sp.x == 10);
  CHECK(sp.y == 12);
  CHECK(sp.width == 25);
  CHECK(sp.height == 24);
  CHECK(sp.full_width == 50);
  CHECK(sp.full_height == 40);
  CHECK(sp.format == OIIO::TypeDesc::FLOAT);
  CHECK(sp.get_string_attribute("pbrtfilm:filter") == "gaussian");
  CHECK(sp.get_float_attribute("pbrtfilm:filter_alpha") == 2.f);
  CHECK(sp.get_string_attribute("pbrtfilm:filter_table") == "16");
  CHECK(sp.get_string_attribute("pbrtfilm:samples") == "5000");
  CHECK(sp.get_string_attribute("pbrtfilm:version") != "");
  o.write.half = true;
  o.write.output = TempPath("wh.exr");
  RunReconstruct(o);
  OIIO::ImageBuf bh(o.write.output);
  REQUIRE(bh.init_spec(o.write.output, 0, 0));
  CHECK(bh.spec().format == OIIO::TypeDesc::HALF);
}

TEST_CASE("TIFF keeps the AOV names and the pbrtfilm metadata of the EXR, no channel is alpha", "[output]") {
  Header h;
  h.fullResolution = {30, 20};
  auto s = RandomSamples({{-2, -2}, {32, 22}}, 3000, 7);
  WriteFile(TempPath("aov.bin"), BinaryDump(h, s));
  auto o = Opts(TempPath("aov.bin"), TempPath("aov.tif"));
  o.develop.aovs = {"weight", "count", "variance"};
  RunReconstruct(o);
  o.write.output = TempPath("aov.exr");
  RunReconstruct(o);
  OIIO::ImageBuf t(TempPath("aov.tif")), e(TempPath("aov.exr"));
  REQUIRE(t.init_spec(TempPath("aov.tif"), 0, 0));
  REQUIRE(e.init_spec(TempPath("aov.exr"), 0, 0));
  CHECK(t.spec().nchannels == 9);  // + variance.R, .G, .B from the half buffers (docs/ERROR_ESTIMATE.md)
  CHECK(t.spec().alpha_channel == -1);
  const nlohmann::json d = nlohmann::json::parse(t.spec().get_string_attribute("ImageDescription"));
  CHECK(d["schema"] == "pbrtfilm-tiff/1");
  CHECK(d["channels"] == nlohmann::json({"R", "G", "B", "weight", "count", "variance", "variance.R", "variance.G",
                                         "variance.B"}));
  std::vector<std::string> exrNames = e.spec().channelnames;  // OpenEXR sorts them
  std::sort(exrNames.begin(), exrNames.end());
  CHECK(exrNames == std::vector<std::string>(
                        {"B", "G", "R", "count", "variance", "variance.B", "variance.G", "variance.R", "weight"}));
  // Every pbrtfilm:* key of the EXR, with the same value (timings aside, none are stored).
  size_t keys = 0;
  for (const auto& p : e.spec().extra_attribs) {
    const std::string name = p.name().string();
    if (name.rfind("pbrtfilm:", 0) != 0) continue;
    ++keys;
    CAPTURE(name);
    REQUIRE(d["metadata"].contains(name));
    if (p.type() == OIIO::TypeDesc::FLOAT) {
      const float v = p.get_float();
      if (std::isfinite(v)) CHECK(d["metadata"][name].get<float>() == v);
      else CHECK(d["metadata"][name].is_string());
    } else {
      CHECK(d["metadata"][name].get<std::string>() == p.get_string());
    }
  }
  CHECK(keys >= 20);
  CHECK(d["metadata"].size() == keys);
}

TEST_CASE("band-by-band writing gives the bytes of the whole-image writer", "[output]") {
  Header h;
  h.fullResolution = {150, 140};
  h.cropWindow = {0.1f, 0.9f, 0.05f, 0.85f};
  auto s = RandomSamples({{-2, -2}, {152, 142}}, 20000, 31);
  s.push_back(MakeRecord(40.5f, 40.5f, 3.4e38f, 2.f));  // an overflowing pixel (non-finite output)
  auto sp = RandomSamples({{0, 0}, {150, 140}}, 500, 32);
  WriteFile(TempPath("band.bin"), BinaryDump(h, s, sp));
  for (const std::string& ext : {std::string("exr"), std::string("pfm"), std::string("png")})
    for (int variant = 0; variant < 3; ++variant) {
      if (ext != "exr" && variant > 0) continue;
      CAPTURE(ext, variant);
      auto o = Opts(TempPath("band.bin"), TempPath("band-stream." + ext), FilterKind::Mitchell);
      o.develop.splatScale = 0.5f;
      o.develop.nonfinite = NonfinitePolicy::Zero;
      if (variant == 1) o.write.half = true;
      if (variant == 2) o.write.exrCompression = "zip";
      const ReconstructResult streamed = RunReconstruct(o);
      CHECK(streamed.image.rgb.empty());  // developed into the writer (EXR and PFM band by band), not kept
      CHECK(streamed.nonfinite.inf + streamed.nonfinite.nan > 0);
      // the whole image, written at once
      ReconstructResult whole = Reconstruct(o);
      REQUIRE(!whole.image.rgb.empty());
      CHECK(whole.develop.zeroWeightPixels == streamed.develop.zeroWeightPixels);
      CHECK(whole.develop.fragilePixels == streamed.develop.fragilePixels);
      CHECK(whole.nonfinite.inf == streamed.nonfinite.inf);
      CHECK(whole.nonfinite.nan == streamed.nonfinite.nan);
      CHECK(whole.nonfinite.first.x == streamed.nonfinite.first.x);
      CHECK(whole.nonfinite.first.y == streamed.nonfinite.first.y);
      OutputFile f(TempPath("band-whole." + ext));
      WriteImage(f, FormatFromPath(f.Target()), whole.image, WriteOptionsFor(o, whole.threads), MakeMetadata(streamed, o));
      f.Commit();
      CHECK(Slurp(TempPath("band-stream." + ext)) == Slurp(TempPath("band-whole." + ext)));
    }
}

TEST_CASE("PFM is pbrt-v3's layout and PNG is pbrt-v3's 8-bit sRGB", "[output]") {
  Image img;
  img.fullResolution = {2, 2};
  img.dataWindow = {{0, 0}, {2, 2}};
  img.rgb = {0.f, 0.001f, 0.5f, 1.f, 2.f, NAN, 0.25f, 0.75f, 0.0031308f, 0.9f, 0.1f, -1.f};
  WriteImage(TempPath("l.pfm"), img, {}, {});
  std::string pfm = Slurp(TempPath("l.pfm"));
  const std::string head = "PF\n2 2\n-1.000000\n";
  REQUIRE(pfm.size() == head.size() + 12 * 4);
  CHECK(pfm.substr(0, head.size()) == head);
  float first[3];
  std::memcpy(first, pfm.data() + head.size(), 12);
  CHECK(first[0] == 0.25f);  // bottom row first
  WriteStats ws = WriteImage(TempPath("l.png"), img, {}, {});
  CHECK(ws.nanWritten == 1);
  OIIO::ImageBuf png(TempPath("l.png"));
  REQUIRE(png.read(0, 0, true, OIIO::TypeDesc::UINT8));
  const uint8_t* px = static_cast<const uint8_t*>(png.localpixels());
  for (size_t i = 0; i < 12; ++i) {
    CAPTURE(i);
    CHECK(px[i] == ToSRGB8(img.rgb[i]));
  }
  CHECK(px[0] == 0);
  CHECK(px[2] == 188);  // 255 * (1.055 * 0.5^(1/2.4) - 0.055) + 0.5 = 188.4
  CHECK(px[3] == 255);
  CHECK(px[5] == 0);    // NaN
}

TEST_CASE("a failed run leaves no partial image and never touches an existing one", "[output]") {
  Header h;
  h.fullResolution = {8, 8};
  auto s = RandomSamples({{0, 0}, {8, 8}}, 100, 1);
  std::string bytes = BinaryDump(h, s);
  bytes.resize(bytes.size() - 5);
  WriteFile(TempPath("bad.bin"), bytes);
  auto o = Opts(TempPath("bad.bin"), TempPath("keep.exr"));
  WriteFile(TempPath("keep.exr"), "precious");
  CHECK_THROWS_AS(RunReconstruct(o), InputError);
  CHECK(Slurp(TempPath("keep.exr")) == "precious");
  o.write.output = TempPath("never.exr");
  CHECK_THROWS_AS(RunReconstruct(o), InputError);
  CHECK_FALSE(Exists(o.write.output));
  WriteFile(TempPath("good.bin"), BinaryDump(h, s));
  o.write.output = TempPath("nodir/x.exr");
  o.read.inputs = {TempPath("good.bin")};
  CHECK_THROWS_AS(RunReconstruct(o), InputError);
  o.write.output = TempPath("x.jpg2");
  CHECK_THROWS_AS(RunReconstruct(o), UsageError);
  o.write.output = TempPath("bad.bin");
  o.read.inputs = {TempPath("bad.bin")};
  CHECK_THROWS_AS(RunReconstruct(o), UsageError);
}

TEST_CASE("several films of one pass equal their own runs: one classification, counts per film", "[pipeline]") {
  Header h;
  h.fullResolution = {97, 70};
  auto s = RandomSamples({{-3, -3}, {100, 73}}, 30000, 41);  // some beyond the image: in reach of some films only
  // invalid records: NaN, infinite, negative L, negative weight, far out of reach
  s[17].L[1] = std::nanf("");
  s[230].weight = INFINITY;
  s[4000].L[0] = -2.f;
  s[9000].weight = -0.5f;
  s[12000].px = 1e30f;
  // negative, left of the image: only a radius >= 2.9 on x reaches the first,
  // and the second (also above the image) only the widest footprint {3, 3},
  // which no film has
  s[5000] = MakeRecord(-2.4f, 30.f, 1.f, 1.f);
  s[5000].L[2] = -1.f;
  s[5001] = MakeRecord(-2.4f, -2.4f, 1.f, 1.f);
  s[5001].L[2] = -1.f;
  s[5002] = MakeRecord(-2.4f, -2.4f, 1.f, 1.f);  // the same, valid
  auto sp = RandomSamples({{-1, -1}, {98, 71}}, 300, 42);
  sp[7].L[0] = -5.f;  // a negative-luminance splat
  for (int crop = 0; crop < 2; ++crop) {
    Header hc = h;
    if (crop) hc.cropWindow = {0.1f, 0.8f, 0.05f, 0.9f};
    WriteFile(TempPath("mf.bin"), BinaryDump(hc, s, sp));
    for (int variant = 0; variant < 4; ++variant) {
      CAPTURE(crop, variant);
      std::vector<ReconstructOptions> films;
      for (FilterKind k : {FilterKind::Box, FilterKind::Gaussian, FilterKind::Sinc, FilterKind::Mitchell}) {
        ReconstructOptions o = Opts(TempPath("mf.bin"), "", k);
        o.read.threads = 3;
        o.read.chunkRecords = variant % 2 ? 777 : 8192;  // many chunks: records held across calls
        if (variant >= 2) {
          o.film.invalid = InvalidPolicy::Zero;  // records zeroed in place, once for all the films
          o.film.negative = InvalidPolicy::Zero;
        }
        if (k == FilterKind::Box) o.film.filter.radius = {0.3f, 0.3f};  // misses records between pixel centres
        if (k == FilterKind::Sinc) o.film.filter.radius = {1.5f, 3.f};
        if (k == FilterKind::Mitchell) o.film.filter.radius = {3.f, 1.f};
        films.push_back(o);
      }
      const std::vector<ReconstructResult> all = ReconstructFilms(films);
      REQUIRE(all.size() == films.size());
      for (size_t k = 0; k < films.size(); ++k) {
        CAPTURE(k);
        const ReconstructResult one = Reconstruct(films[k]);
        REQUIRE(all[k].image.rgb.size() == one.image.rgb.size());
        CHECK(std::memcmp(all[k].image.rgb.data(), one.image.rgb.data(), one.image.rgb.size() * sizeof(float)) == 0);
        const SchedulerStats &a = all[k].stats, &b = one.stats;
        for (int c = 0; c < kInvalidClasses; ++c) {
          CHECK(a.sampleInvalid.count[c] == b.sampleInvalid.count[c]);
          CHECK(a.sampleInvalid.first[c] == b.sampleInvalid.first[c]);
          CHECK(a.splatInvalid.count[c] == b.splatInvalid.count[c]);
        }
        CHECK(a.samplesZeroed == b.samplesZeroed);
        CHECK(a.splatsOutside == b.splatsOutside);
        CHECK(a.samples == s.size());
        if (variant >= 2) CHECK(b.samplesZeroed > 0);
      }
      // the films' counts differ where their radii do: the test sees what it checks
      CHECK(all[0].stats.sampleInvalid.OutOfReach() > all[1].stats.sampleInvalid.OutOfReach());
      if (!crop)  // record 5000 (negative) is reached by Mitchell's radius 3 on x, not by sinc's 1.5
        CHECK(all[3].stats.sampleInvalid.count[kInvalidNegative] == all[2].stats.sampleInvalid.count[kInvalidNegative] + 1);
    }
  }
}

TEST_CASE("several films of one pass: --negative error fails exactly when one of the films' own runs would",
          "[pipeline]") {
  Header h;
  h.fullResolution = {40, 30};
  auto s = RandomSamples({{0, 0}, {40, 30}}, 3000, 43);
  auto make = [&](std::vector<FilterParams> filters, int negativeAt, const char* name) {
    std::vector<Record> v = s;
    // left of the image (reached by a radius >= 2.9 on x), and also above it
    // (2.9 on y too) for the second: only the widest footprint of
    // Mitchell {3, 1} and sinc {1.5, 3} reaches that one, no film does
    v[1000] = MakeRecord(-2.4f, negativeAt == 1 ? -2.4f : 15.f, 1.f, 1.f);
    v[1000].L[0] = -1.f;
    WriteFile(TempPath(name), BinaryDump(h, v));
    std::vector<ReconstructOptions> films;
    for (const FilterParams& f : filters) {
      ReconstructOptions o = Opts(TempPath(name), "", f.kind);
      o.film.filter = f;
      o.film.negative = InvalidPolicy::Error;
      o.read.threads = 2;
      films.push_back(o);
    }
    return films;
  };
  FilterParams mitchell = DefaultFilterParams(FilterKind::Mitchell), sinc = DefaultFilterParams(FilterKind::Sinc);
  mitchell.radius = {3.f, 1.f};
  sinc.radius = {1.5f, 3.f};
  // reached by Mitchell only: its own run fails, sinc's does not, the pass fails
  auto films = make({sinc, mitchell}, 0, "mfe0.bin");
  CHECK_THROWS_AS(Reconstruct(films[1]), InputError);
  CHECK(Reconstruct(films[0]).stats.sampleInvalid.OutOfReach() == 1);
  CHECK_THROWS_WITH(ReconstructFilms(films), Catch::Contains("record index 1000"));
  // reached by no film (only by the widest footprint): no run fails, both count it out of reach
  films = make({sinc, mitchell}, 1, "mfe1.bin");
  const std::vector<ReconstructResult> all = ReconstructFilms(films);
  for (const ReconstructResult& r : all) {
    CHECK(r.stats.sampleInvalid.OutOfReach() == 1);
    CHECK(r.stats.sampleInvalid.count[kInvalidNegative] == 0);
  }
  // films over different pixel bounds cannot share a pass
  FilmSettings fa, fb;
  fa.header.fullResolution = fb.header.fullResolution = {40, 30};
  fb.crop = {0.f, 0.5f, 0.f, 1.f};
  Film a(fa), b(fb);
  CHECK_THROWS_AS(TileScheduler({&a, &b}, 1), UsageError);
}

TEST_CASE("several films of one pass on a tile-ordered dump: records splatted where they are, across chunks", "[pipeline]") {
  // Records in 64 x 64 tile order (as pbrt-v3's FilmTiles write them): a
  // batch of eight lies in one tile, so the schedulers list them by index and
  // splat the chunk where it is during their next call (the shared buffer
  // the feed keeps alive).
  Header h;
  h.fullResolution = {256, 192};
  std::vector<Record> s;
  unsigned seed = 5;
  auto rnd = [&] { seed = seed * 1664525u + 1013904223u; return float(seed >> 8) / float(1 << 24); };
  for (int ty = 0; ty < 3; ++ty)
    for (int tx = 0; tx < 4; ++tx)
      for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)  // pixel by pixel, as a FilmTile is filled
          for (int i = 0; i < 2; ++i)
            s.push_back(MakeRecord(float(tx * 64 + x) + 0.05f + 0.9f * rnd(), float(ty * 64 + y) + 0.05f + 0.9f * rnd(),
                                   4.f * rnd(), 0.5f + rnd()));
  WriteFile(TempPath("mft.bin"), BinaryDump(h, s));
  std::vector<ReconstructOptions> films;
  for (FilterKind k : {FilterKind::Gaussian, FilterKind::Box, FilterKind::Triangle}) {
    ReconstructOptions o = Opts(TempPath("mft.bin"), "", k);
    o.film.filter.radius = {0.5f, 0.5f};  // footprints inside their tile: index lists
    o.read.threads = 2;
    o.read.chunkRecords = 5000;  // chunks end inside tiles
    films.push_back(o);
  }
  const std::vector<ReconstructResult> all = ReconstructFilms(films);
  for (size_t k = 0; k < films.size(); ++k) {
    const ReconstructResult one = Reconstruct(films[k]);
    REQUIRE(all[k].image.rgb.size() == one.image.rgb.size());
    CHECK(std::memcmp(all[k].image.rgb.data(), one.image.rgb.data(), one.image.rgb.size() * sizeof(float)) == 0);
    CHECK(all[k].stats.samples == s.size());
  }
}
