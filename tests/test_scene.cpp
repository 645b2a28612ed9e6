// --pbrt-scene: the pbrt scene-file reader (src/scene/pbrt_scene.h) on each
// statement that decides a setting (Film, PixelFilter, Sampler, Integrator,
// Include), pbrt-v3's syntax rules, pbrt-v4's names, and malformed files.
#include <catch2/catch.hpp>

#include <fstream>

#include "base/errors.h"
#include "scene/pbrt_scene.h"
#include "pipeline/reconstruct.h"
#include "test_util.h"

using namespace pbrtfilm;

namespace {

std::string ErrorOf(const std::string& text, const std::string& name = "s.pbrt") {
  try {
    ParsePbrtScene(text, name);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

}  // namespace

TEST_CASE("scene: Film statement", "[scene]") {
  SECTION("resolution, crop window, luminance clamp and scale, over several lines with comments") {
    const PbrtScene s = ParsePbrtScene(
        "# a comment\n"
        "LookAt 0 0 0   0 0 1   0 1 0 # another\n"
        "Camera \"perspective\" \"float fov\" [45]\n"
        "Film \"image\"\n"
        "   \"integer xresolution\" [ 320 ]  \"integer yresolution\" 200 # no brackets\n"
        "   \"float cropwindow\" [ 0.7 0.2\n 0.1 0.9 ]\n"
        "   \"float maxsampleluminance\" [10] \"float scale\" 2.5\n"
        "   \"string filename\" \"out.exr\"\n"
        "WorldBegin\n",
        "s.pbrt");
    CHECK(s.xresolution == 320);
    CHECK(s.yresolution == 200);
    CHECK(s.haveResolution);
    REQUIRE(s.cropWindow);
    // pbrt-v3 orders each pair: [0.7 0.2] -> [0.2 0.7]
    CHECK((*s.cropWindow)[0] == 0.2f);
    CHECK((*s.cropWindow)[1] == 0.7f);
    CHECK((*s.cropWindow)[2] == 0.1f);
    CHECK((*s.cropWindow)[3] == 0.9f);
    CHECK(s.maxSampleLuminance == 10.f);
    CHECK(s.scale == 2.5f);
    CHECK(s.pbrtVersion == 3);
    REQUIRE(s.notes.size() == 1);
    CHECK(s.notes[0].find("s.pbrt:4: Film: \"string filename\" ignored") == 0);
  }
  SECTION("defaults: pbrt's 1280 x 720, no crop, no clamp") {
    const PbrtScene s = ParsePbrtScene("Film \"image\"\nWorldBegin\n", "s.pbrt");
    CHECK(s.xresolution == 1280);
    CHECK(s.yresolution == 720);
    CHECK_FALSE(s.haveResolution);
    CHECK_FALSE(s.cropWindow);
    CHECK_FALSE(s.maxSampleLuminance);
  }
  SECTION("a crop window is clamped to [0, 1] as pbrt-v3 does") {
    const PbrtScene s = ParsePbrtScene("Film \"image\" \"float cropwindow\" [-0.5 0.5 0.25 2]", "s.pbrt");
    REQUIRE(s.cropWindow);
    CHECK((*s.cropWindow)[0] == 0.f);
    CHECK((*s.cropWindow)[3] == 1.f);
  }
  SECTION("a parameter of another type is ignored, as pbrt-v3 ignores it, with a note") {
    const PbrtScene s = ParsePbrtScene("Film \"image\" \"float xresolution\" [64]", "s.pbrt");
    CHECK(s.xresolution == 1280);
    REQUIRE(s.notes.size() == 1);
    CHECK(s.notes[0].find("\"float xresolution\"") != std::string::npos);
  }
  SECTION("the last of two equal parameters counts; the last Film statement counts") {
    const PbrtScene s = ParsePbrtScene(
        "Film \"image\" \"integer xresolution\" 10 \"integer xresolution\" 20\n"
        "Film \"image\" \"integer yresolution\" 30\n",
        "s.pbrt");
    CHECK(s.xresolution == 1280);  // the second Film replaced the first, as in pbrt-v3
    CHECK(s.yresolution == 30);
    const PbrtScene t = ParsePbrtScene("Film \"image\" \"integer xresolution\" 10 \"integer xresolution\" 20\n", "s.pbrt");
    CHECK(t.xresolution == 20);
  }
  SECTION("escapes in quoted strings") {
    const PbrtScene s = ParsePbrtScene("Film \"image\" \"string filename\" \"a\\\"b\\\\c.exr\"", "s.pbrt");
    REQUIRE(s.notes.size() == 1);
  }
}

TEST_CASE("scene: PixelFilter statement", "[scene]") {
  SECTION("pbrt-v3 names and defaults") {
    PbrtScene s = ParsePbrtScene("PixelFilter \"gaussian\"", "s.pbrt");
    CHECK(s.filter.kind == FilterKind::Gaussian);
    CHECK(s.filter.radius.x == 2.f);
    CHECK(s.filter.alpha == 2.f);
    s = ParsePbrtScene("PixelFilter \"mitchell\" \"float xwidth\" [1.5] \"float ywidth\" 1.25 \"float B\" [0.5] \"float C\" [0.25]",
                       "s.pbrt");
    CHECK(s.filter.kind == FilterKind::Mitchell);
    CHECK(s.filter.radius.x == 1.5f);
    CHECK(s.filter.radius.y == 1.25f);
    CHECK(s.filter.B == 0.5f);
    CHECK(s.filter.C == 0.25f);
    s = ParsePbrtScene("PixelFilter \"sinc\" \"float tau\" 2", "s.pbrt");
    CHECK(s.filter.kind == FilterKind::Sinc);
    CHECK(s.filter.radius.x == 4.f);
    CHECK(s.filter.tau == 2.f);
    s = ParsePbrtScene("PixelFilter \"box\"", "s.pbrt");
    CHECK(s.filter.radius.x == 0.5f);
    CHECK(s.haveFilter);
    s = ParsePbrtScene("Film \"image\"", "s.pbrt");
    CHECK_FALSE(s.haveFilter);
    CHECK(s.filter.kind == FilterKind::Box);
  }
  SECTION("a parameter of another filter is ignored with a note") {
    const PbrtScene s = ParsePbrtScene("PixelFilter \"box\" \"float alpha\" 3", "s.pbrt");
    REQUIRE(s.notes.size() == 1);
    CHECK(s.notes[0].find("not a parameter of the box filter") != std::string::npos);
  }
  SECTION("pbrt-v4 names: xradius/yradius, sigma, sinc; its gaussian default radius 1.5") {
    PbrtScene s = ParsePbrtScene("Film \"rgb\"\nPixelFilter \"gaussian\"", "s.pbrt");
    CHECK(s.pbrtVersion == 4);
    CHECK(s.filter.radius.x == 1.5f);
    CHECK(s.filter.alpha == 2.f);  // sigma 0.5
    s = ParsePbrtScene("PixelFilter \"gaussian\" \"float sigma\" 0.25 \"float xradius\" 1 \"float yradius\" 3", "s.pbrt");
    CHECK(s.pbrtVersion == 4);
    CHECK(s.filter.alpha == 8.f);
    CHECK(s.filter.radius.x == 1.f);
    CHECK(s.filter.radius.y == 3.f);
    // pbrt-v4 names the Lanczos-windowed sinc "sinc" (filters.cpp: LanczosSincFilter for "sinc")
    s = ParsePbrtScene("Film \"rgb\"\nPixelFilter \"sinc\" \"float tau\" [2] \"float xradius\" 3", "s.pbrt");
    CHECK(s.filter.kind == FilterKind::Sinc);
    CHECK(s.filter.tau == 2.f);
    CHECK(s.filter.radius.x == 3.f);
    CHECK(s.pbrtVersion == 4);
    CHECK(ErrorOf("Film \"rgb\"\nPixelFilter \"lanczos\"").find("s.pbrt:2: PixelFilter \"lanczos\": unknown filter") == 0);
  }
  SECTION("names of one version in a scene of the other are errors") {
    CHECK(ErrorOf("Film \"rgb\"\nPixelFilter \"gaussian\" \"float alpha\" 2") ==
          "s.pbrt:2: PixelFilter: \"float alpha\" is pbrt-v3's name, in a pbrt-v4 scene (xradius, yradius, sigma)");
    CHECK(ErrorOf("Film \"image\"\nPixelFilter \"sinc\" \"float xradius\" 2").find("s.pbrt:2: PixelFilter: pbrt-v4's") == 0);
  }
  SECTION("unknown or degenerate filters") {
    CHECK(ErrorOf("PixelFilter \"lanczos\"").find("s.pbrt:1: PixelFilter \"lanczos\": unknown filter") == 0);
    CHECK(ErrorOf("\n\nPixelFilter \"lanczosx\"").find("s.pbrt:3: PixelFilter \"lanczosx\": unknown filter") == 0);
    CHECK(ErrorOf("PixelFilter \"box\" \"float xwidth\" [0]").find("s.pbrt:1: PixelFilter \"box\": ") == 0);
  }
}

TEST_CASE("scene: Sampler and Integrator give the splat scale", "[scene]") {
  auto scale = [](const std::string& text) {
    const PbrtScene s = ParsePbrtScene(text, "s.pbrt");
    return s.splatScale ? *s.splatScale : -1.f;
  };
  CHECK(scale("Integrator \"path\"") == 1.f);
  CHECK(scale("Sampler \"halton\" \"integer pixelsamples\" 8\nIntegrator \"path\"") == 1.f);
  CHECK(scale("Sampler \"halton\" \"integer pixelsamples\" 8\nIntegrator \"bdpt\" \"integer maxdepth\" 3") == 1.f / 8);
  CHECK(scale("Integrator \"bdpt\"") == 1.f / 16);  // pbrt's default sampler: halton, 16
  CHECK(scale("Sampler \"halton\" \"integer pixelsamples\" 12 Integrator \"bdpt\"") == 1.f / 12);
  // Samplers that round their count: 02sequence and sobol up to a power of two.
  CHECK(scale("Sampler \"02sequence\" \"integer pixelsamples\" 12 Integrator \"bdpt\"") == 1.f / 16);
  CHECK(scale("Sampler \"sobol\" \"integer pixelsamples\" 5 Integrator \"bdpt\"") == 1.f / 8);
  CHECK(scale("Sampler \"maxmindist\" \"integer pixelsamples\" 3 Integrator \"bdpt\"") == 1.f / 4);
  CHECK(scale("Sampler \"stratified\" \"integer xsamples\" 3 \"integer ysamples\" 5 \"bool jitter\" \"false\" Integrator \"bdpt\"") ==
        1.f / 15);
  CHECK(scale("Sampler \"random\" Integrator \"bdpt\"") == 1.f / 4);
  // mlt's scale is estimated by the render: not in the scene.
  const PbrtScene mlt = ParsePbrtScene("Integrator \"mlt\" \"integer mutationsperpixel\" 64", "s.pbrt");
  CHECK_FALSE(mlt.splatScale);
  CHECK(mlt.splatScaleWhy.find("--splat-scale") != std::string::npos);
  CHECK(ErrorOf("Integrator \"sppm\"").find("s.pbrt:1: Integrator \"sppm\"") == 0);
  CHECK(ErrorOf("Sampler \"nope\"").find("s.pbrt:1: Sampler \"nope\": unknown sampler") == 0);

  ReconstructOptions o;
  CHECK_THROWS_AS(ApplyPbrtScene(mlt, "s.pbrt", {}, o), UsageError);
  o.develop.splatScale = 0.01f;
  ApplyPbrtScene(mlt, "s.pbrt", {"--splat-scale"}, o);
  CHECK(o.develop.splatScale == 0.01f);
}

TEST_CASE("scene: the world block is not read, but an Include before it is", "[scene]") {
  SECTION("anything after WorldBegin is ignored, even a Film statement or garbage") {
    const PbrtScene s = ParsePbrtScene(
        "Film \"image\" \"integer xresolution\" 64\nWorldBegin\nFilm \"image\" \"integer xresolution\" 99\n"
        "Include \"missing-geometry.pbrt\"\n[[[ \"unterminated\nWorldEnd\n",
        "s.pbrt");
    CHECK(s.xresolution == 64);
  }
  SECTION("Include paths resolve from the main scene's folder") {
    const std::string dir = test::TempPath("scene-inc");
    REQUIRE(system(("mkdir -p " + dir + "/sub").c_str()) == 0);
    Write(dir + "/film.pbrt", "Film \"image\" \"integer xresolution\" 77\n\"integer yresolution\" 55\n");
    Write(dir + "/sub/filter.pbrt", "PixelFilter \"triangle\"\n");
    Write(dir + "/main.pbrt",
          "Include \"film.pbrt\"\nInclude \"sub/filter.pbrt\"\nWorldBegin\nInclude \"geometry/absent.pbrt\"\n");
    const PbrtScene s = ReadPbrtScene(dir + "/main.pbrt");
    CHECK(s.xresolution == 77);
    CHECK(s.yresolution == 55);
    CHECK(s.filter.kind == FilterKind::Triangle);
    // An error inside an included file names that file and its line.
    Write(dir + "/bad.pbrt", "\n\nPixelFilter \"gaussian\" \"float alpha\" [1 2\n");
    Write(dir + "/main2.pbrt", "Include \"bad.pbrt\"\n");
    try {
      ReadPbrtScene(dir + "/main2.pbrt");
      FAIL("no error");
    } catch (const InputError& e) {
      CHECK(std::string(e.what()) == dir + "/bad.pbrt:3: PixelFilter: \"float alpha\": premature end of file, expected ']'");
    }
    Write(dir + "/loop.pbrt", "Include \"loop.pbrt\"\n");
    CHECK_THROWS_WITH(ReadPbrtScene(dir + "/loop.pbrt"), Catch::Contains("loop.pbrt:1: Include \"loop.pbrt\": a cycle"));
    CHECK_THROWS_WITH(ParsePbrtScene("Include \"nothere.pbrt\"", dir + "/m.pbrt"),
                      Catch::Contains("m.pbrt:1: Include \"nothere.pbrt\": " + dir + "/nothere.pbrt: cannot open"));
  }
}

TEST_CASE("scene: malformed files name file and line", "[scene]") {
  CHECK(ErrorOf("Film \"image\"\n\"integer xresolution\" [ 12 ") ==
        "s.pbrt:2: Film: \"integer xresolution\": premature end of file, expected ']'");
  CHECK(ErrorOf("Film \"image\" \"integer xresolution\" [ 12 ]\n  Bogus 3") == "s.pbrt:2: unknown statement 'Bogus'");
  CHECK(ErrorOf("LookAt 0 0 0 0 0 1 0 1\nFilm \"image\"") == "s.pbrt:2: LookAt: expected a number, found 'Film'");
  CHECK(ErrorOf("Film \"image\" \"integer xresolution\" [ 1 \"two\" ]") ==
        "s.pbrt:1: Film: \"integer xresolution\": mixed string and numeric values");
  CHECK(ErrorOf("Film \"image\n\"") == "s.pbrt:1: unterminated string");
  CHECK(ErrorOf("Film \"image\" \"integer xresolution\" [ 1x ]") ==
        "s.pbrt:1: Film: \"integer xresolution\": expected a number or a quoted string, found '1x'");
  CHECK(ErrorOf("Film \"image\" \"int xresolution\" 1") == "s.pbrt:1: Film: parameter \"int xresolution\": unknown type \"int\"");
  CHECK(ErrorOf("Film \"image\" \"float cropwindow\" [0 1 0]").find("s.pbrt:1: Film: \"cropwindow\": expected") == 0);
  CHECK(ErrorOf("Film 3") == "s.pbrt:1: Film: expected a quoted string, found '3'");
  CHECK(ErrorOf("Film \"movie\"").find("s.pbrt:1: Film \"movie\": unknown film") == 0);
  CHECK(ErrorOf("\"Film\"") == "s.pbrt:1: unexpected \"Film\" where a statement was expected");
  CHECK(ErrorOf("Transform [1 2 3]") == "s.pbrt:1: Transform: expected a number, found ']'");
  CHECK(ErrorOf("Film \"rgb\" \"float maxcomponentvalue\" 10").find("cannot reproduce") != std::string::npos);
  CHECK(ErrorOf("Film \"image\" \"integer xresolution\" 0").find("s.pbrt:1: Film: resolution 0 x 720") == 0);
  CHECK_THROWS_WITH(ReadPbrtScene("/nonexistent/dir/scene.pbrt"), Catch::StartsWith("/nonexistent/dir/scene.pbrt: cannot open"));
}

TEST_CASE("scene: hostile files are refused, bounded and shown escaped", "[scene]") {
  SECTION("numbers as pbrt reads them: no hex, inf or nan; no fraction for an integer") {
    CHECK(ErrorOf("Film \"image\" \"integer xresolution\" 0x10") ==
          "s.pbrt:1: Film: \"integer xresolution\": expected a number or a quoted string, found '0x10'");
    CHECK(ErrorOf("Film \"image\" \"float scale\" inf").find("found 'inf'") != std::string::npos);
    CHECK(ErrorOf("Film \"image\" \"float scale\" nan").find("found 'nan'") != std::string::npos);
    CHECK(ErrorOf("Film \"image\" \"integer xresolution\" [192.5]").find(
              "s.pbrt:1: Film: \"integer xresolution\": 192.5") == 0);
    CHECK(ErrorOf("Film \"image\" \"integer xresolution\" [192.5]").find("is not an integer") != std::string::npos);
    const PbrtScene ok = ParsePbrtScene("Film \"image\" \"integer xresolution\" [1.92e2] \"float scale\" -.5e+1", "s.pbrt");
    CHECK(ok.xresolution == 192);
    CHECK(*ok.scale == -5.f);
  }
  SECTION("a NUL byte or a byte order mark in a message is shown escaped") {
    const std::string nul = ErrorOf(std::string("Film \"im\0age\"", 13));
    CHECK(nul.find("Film \"im\\x00age\": unknown film") != std::string::npos);
    const std::string bom = ErrorOf("\xEF\xBB\xBF" "Film \"image\"");
    CHECK(bom == "s.pbrt:1: unknown statement '\\uFEFFFilm'");
    const std::string bad = ErrorOf("Film \"\xff\xfe\"");
    CHECK(bad.find("Film \"\\xFF\\xFE\": unknown film") != std::string::npos);
  }
  SECTION("only regular files: a device, a FIFO or a folder is refused naming it") {
    CHECK_THROWS_WITH(ReadPbrtScene("/dev/zero"), Catch::StartsWith("/dev/zero: is not a regular file"));
    CHECK_THROWS_WITH(ParsePbrtScene("Include \"/dev/zero\"", "m.pbrt"),
                      Catch::StartsWith("m.pbrt:1: Include \"/dev/zero\": /dev/zero: is not a regular file"));
    const std::string dir = test::TempPath("scene-fifo");
    REQUIRE(system(("mkdir -p " + dir + " && rm -f " + dir + "/f && mkfifo " + dir + "/f").c_str()) == 0);
    CHECK_THROWS_WITH(ReadPbrtScene(dir + "/f"), Catch::Contains("is not a regular file"));
    CHECK_THROWS_WITH(ReadPbrtScene(dir), Catch::Contains("is a directory"));
  }
}

TEST_CASE("scene: options given on the command line override the scene", "[scene]") {
  const PbrtScene s = ParsePbrtScene(
      "Film \"image\" \"integer xresolution\" 100 \"integer yresolution\" 50 \"float cropwindow\" [0 0.5 0 1] "
      "\"float scale\" 3 \"float maxsampleluminance\" 7\nPixelFilter \"mitchell\"\nIntegrator \"bdpt\"",
      "s.pbrt");
  ReconstructOptions o;
  ApplyPbrtScene(s, "s.pbrt", {}, o);
  CHECK(o.film.filter.kind == FilterKind::Mitchell);
  CHECK(o.develop.scale == 3.f);
  CHECK(o.film.maxSampleLuminance == 7.f);
  CHECK(o.develop.splatScale == 1.f / 16);
  REQUIRE(o.film.crop);
  CHECK((*o.film.crop)[1] == 0.5f);
  REQUIRE(o.report.sceneResolution);
  CHECK(o.report.sceneResolution->x == 100);

  ReconstructOptions p;
  p.develop.scale = 1.f;
  p.film.filter = DefaultFilterParams(FilterKind::Box);
  ApplyPbrtScene(s, "s.pbrt", {"--scale", "--filter", "--crop"}, p);
  CHECK(p.develop.scale == 1.f);
  CHECK(p.film.filter.kind == FilterKind::Box);
  CHECK_FALSE(p.film.crop);
  CHECK(p.film.maxSampleLuminance == 7.f);
}
