// libFuzzer target for merge: the input mutates a real partial film (made
// once, in memory, from a small synthetic dump): which metadata fields it
// rewrites and to what (strings, floats: NaN, inf, huge, negative), where its
// data window and display window go, and which accumulator values it replaces
// (NaN, inf, huge). The mutated film is written through OpenEXR and merged
// with an intact copy. Every input must either merge or be refused with an
// InputError or UsageError; anything else (a crash, a sanitizer report,
// another exception, an allocation beyond the budget) is a finding.
// The mutations are structured on purpose: they exercise pbrtfilm's checks of
// what a partial claims, not OpenEXR's decoder.
//   build: CXX=clang++ cmake -B build-fuzz -DPBRTFILM_FUZZ=ON && cmake --build build-fuzz
//   run:   scripts/fuzz.sh [seconds] merge
#include <fuzzer/FuzzedDataProvider.h>
#include <unistd.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "image/develop.h"
#include "base/errors.h"
#include "film/film.h"
#include "image/partial.h"
#include "film/tile_scheduler.h"

using namespace pbrtfilm;

namespace {

const std::string& Dir() {
  static const std::string d = [] {
    char t[] = "/tmp/pbrtfilm-fuzz-merge-XXXXXX";
    return std::string(mkdtemp(t) ? t : "/tmp");
  }();
  return d;
}

// A partial film of a 24 x 16 image with samples in every pixel and a few splats.
const std::string& Seed() {
  static const std::string path = [] {
    FilmSettings fs;
    fs.header.fullResolution = {24, 16};
    fs.filter = DefaultFilterParams(FilterKind::Mitchell);
    fs.stats = true;
    Film film(fs);
    TileScheduler sched(film, 1);
    SampleChunk c;
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 24; ++x) c.samples.push_back(Record{x + 0.3f, y + 0.6f, {0.5f, 0.25f, float(x) / 24}, 1.f});
    c.splats.push_back(Record{3.5f, 4.5f, {1, 2, 3}, 1.f});
    sched.AddChunk(c);
    Metadata md;
    md.strings = {{"filter", "mitchell"}, {"filter_table", "16"}, {"color", "rgb"}, {"invalid_policy", "drop"},
                  {"negative_policy", "keep"}, {"negative_lobes_policy", "pbrt"}, {"precision", "double"},
                  {"samples", "384"}, {"splats", "1"}};
    md.floats = {{"filter_xradius", 2}, {"filter_yradius", 2}, {"filter_B", 1.f / 3}, {"filter_C", 1.f / 3},
                 {"max_sample_luminance", std::numeric_limits<float>::infinity()}, {"splat_scale", 1}, {"scale", 1}};
    const std::string p = Dir() + "/seed.exr";
    WritePartial(p, film, md, WriteOptions{});
    return p;
  }();
  return path;
}

float SpecialFloat(FuzzedDataProvider& f) {
  switch (f.ConsumeIntegralInRange<int>(0, 6)) {
    case 0: return std::numeric_limits<float>::quiet_NaN();
    case 1: return std::numeric_limits<float>::infinity();
    case 2: return -std::numeric_limits<float>::infinity();
    case 3: return std::numeric_limits<float>::max();
    case 4: return -f.ConsumeFloatingPoint<float>();
    case 5: return 0.f;
    default: return f.ConsumeFloatingPoint<float>();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider f(data, size);
  const std::string& seed = Seed();
  const std::string out = Dir() + "/mutated.exr";
  try {
    Imf::InputFile in(seed.c_str());
    Imf::Header h = in.header();
    const Imath::Box2i dw = h.dataWindow();
    const int w = dw.max.x - dw.min.x + 1, ht = dw.max.y - dw.min.y + 1;
    std::vector<std::string> names;
    for (auto c = h.channels().begin(); c != h.channels().end(); ++c) names.push_back(c.name());
    std::vector<float> px(size_t(w) * size_t(ht) * names.size());
    Imf::FrameBuffer fb;
    const size_t xs = sizeof(float) * names.size(), ys = xs * size_t(w);
    for (size_t k = 0; k < names.size(); ++k)
      fb.insert(names[k], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px.data()) + k * sizeof(float), xs, ys));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);

    static const char* keys[] = {"filter", "filter_table", "color", "invalid_policy", "negative_policy",
                                 "negative_lobes_policy", "precision", "samples", "splats", "cropped_pixel_bounds",
                                 "filter_xradius", "filter_yradius", "filter_B", "filter_C", "filter_alpha",
                                 "filter_tau", "max_sample_luminance", "splat_scale", "scale", "partial"};
    Imath::Box2i nd = dw, nw = h.displayWindow();
    const int edits = f.ConsumeIntegralInRange<int>(0, 8);
    for (int e = 0; e < edits && f.remaining_bytes() > 0; ++e) {
      const std::string key = std::string("pbrtfilm:") + keys[f.ConsumeIntegralInRange<size_t>(0, 19)];
      h.erase(key);  // OpenEXR leaks the copy when insert() refuses a change of type
      switch (f.ConsumeIntegralInRange<int>(0, 4)) {
        case 0: h.insert(key, Imf::StringAttribute(f.ConsumeRandomLengthString(24))); break;
        case 1: h.insert(key, Imf::FloatAttribute(SpecialFloat(f))); break;
        case 2: break;  // erased
        case 3: {  // move or resize the data window
          const int dx = f.ConsumeIntegralInRange<int>(-20000, 20000), dy = f.ConsumeIntegralInRange<int>(-20000, 20000);
          nd.min.x += dx, nd.max.x += dx, nd.min.y += dy, nd.max.y += dy;
          break;
        }
        default: {  // the display window
          nw.max.x = f.ConsumeIntegralInRange<int>(-1, 1 << 22);
          nw.max.y = f.ConsumeIntegralInRange<int>(-1, 1 << 22);
          break;
        }
      }
    }
    const int pixelEdits = f.ConsumeIntegralInRange<int>(0, 4);
    for (int e = 0; e < pixelEdits; ++e) px[f.ConsumeIntegralInRange<size_t>(0, px.size() - 1)] = SpecialFloat(f);
    if (nw.max.x < nw.min.x || nw.max.y < nw.min.y) nw = h.displayWindow();  // OpenEXR refuses to write those
    h.displayWindow() = nw;
    h.dataWindow() = nd;
    h.compression() = Imf::NO_COMPRESSION;
    Imf::FrameBuffer ob;
    char* base = reinterpret_cast<char*>(px.data()) - ptrdiff_t(nd.min.x) * ptrdiff_t(xs) - ptrdiff_t(nd.min.y) * ptrdiff_t(ys);
    for (size_t k = 0; k < names.size(); ++k) ob.insert(names[k], Imf::Slice(Imf::FLOAT, base + k * sizeof(float), xs, ys));
    {
      Imf::OutputFile o(out.c_str(), h);
      o.setFrameBuffer(ob);
      o.writePixels(nd.max.y - nd.min.y + 1);
    }
  } catch (const std::exception&) {
    return 0;  // OpenEXR would not write this header: nothing to merge
  }
  try {
    MergeResult m = MergePartials({out, seed});
    Develop(*m.film, {});
  } catch (const InputError&) {
  } catch (const UsageError&) {
  }
  return 0;
}
