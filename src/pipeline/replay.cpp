#include "pipeline/replay.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "base/errors.h"
#include "filter/footprint.h"
#include "image/image.h"
#include "base/parallel.h"
#include "dump/validity.h"

namespace pbrtfilm {

namespace {

constexpr int kPbrtTile = 16;  // SamplerIntegrator::Render's tile size

// pbrt-v3's float colour conversions (spectrum.h 56-66), left to right.
inline void RGBToXYZf(const float c[3], float x[3]) {
  x[0] = 0.412453f * c[0] + 0.357580f * c[1] + 0.180423f * c[2];
  x[1] = 0.212671f * c[0] + 0.715160f * c[1] + 0.072169f * c[2];
  x[2] = 0.019334f * c[0] + 0.119193f * c[1] + 0.950227f * c[2];
}
inline void XYZToRGBf(const float x[3], float c[3]) {
  c[0] = 3.240479f * x[0] - 1.537150f * x[1] - 0.498535f * x[2];
  c[1] = -0.969256f * x[0] + 1.875991f * x[1] + 0.041556f * x[2];
  c[2] = 0.055648f * x[0] - 0.204043f * x[1] + 1.057311f * x[2];
}
// RGBSpectrum::y()
inline float Yf(const float c[3]) { return 0.212671f * c[0] + 0.715160f * c[1] + 0.072169f * c[2]; }

inline int FloorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// pbrt-v3's FilmTile: float sums (r, g, b, weight) over its pixel bounds.
struct FloatTile {
  Bounds2i pb;
  std::vector<float> sum;
  explicit FloatTile(const Bounds2i& b) : pb(b), sum(size_t(std::max<int64_t>(0, b.Area())) * 4, 0.f) {}
};

// Film::GetFilmTile (film.cpp 95-106): the pixels samples in `sb` reach.
Bounds2i TilePixelBounds(const Bounds2i& sb, Point2f r, const Bounds2i& cpb) {
  Bounds2i b;
  b.pMin.x = int(std::ceil(float(sb.pMin.x) - 0.5f - r.x));
  b.pMin.y = int(std::ceil(float(sb.pMin.y) - 0.5f - r.y));
  b.pMax.x = int(std::floor(float(sb.pMax.x) - 0.5f + r.x)) + 1;
  b.pMax.y = int(std::floor(float(sb.pMax.y) - 0.5f + r.y)) + 1;
  b.pMin.x = std::max(b.pMin.x, cpb.pMin.x);
  b.pMin.y = std::max(b.pMin.y, cpb.pMin.y);
  b.pMax.x = std::min(b.pMax.x, cpb.pMax.x);
  b.pMax.y = std::min(b.pMax.y, cpb.pMax.y);
  return b;
}

struct Consts {
  const FilterTable* table;
  Point2f radius, inv;
  float maxLum;
};

// FilmTile::AddSample (film.h 121-161), in float, step by step.
void AddSample(FloatTile& t, const Consts& c, const Record& r) {
  float L[3] = {r.L[0], r.L[1], r.L[2]};
  if (Yf(L) > c.maxLum) {
    const float s = c.maxLum / Yf(L);
    for (float& ch : L) ch *= s;
  }
  const float dx = DiscretePosition(r.px), dy = DiscretePosition(r.py);  // for the table index
  const PixelSpan fp = SampleFootprint(r.px, r.py, c.radius, t.pb);  // pbrt-v3's rule (footprint.h)
  if (fp.Empty()) return;  // (pbrt-v3 would ALLOCA a negative count here)
  const int x0 = fp.x0, x1 = fp.x1, y0 = fp.y0, y1 = fp.y1;
  int ifx[kPbrtTile + 2 * 1024 + 2], ify[kPbrtTile + 2 * 1024 + 2];
  for (int x = x0; x < x1; ++x) {
    const float fx = std::abs((float(x) - dx) * c.inv.x * 16.f);
    ifx[x - x0] = std::min(int(std::floor(fx)), 15);
  }
  for (int y = y0; y < y1; ++y) {
    const float fy = std::abs((float(y) - dy) * c.inv.y * 16.f);
    ify[y - y0] = std::min(int(std::floor(fy)), 15);
  }
  const int w = t.pb.Width();
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      // the 2D table entry: a float product of the two 1D factors, as pbrt-v3's table holds
      const float fw = c.table->tx[size_t(ifx[x - x0])] * c.table->ty[size_t(ify[y - y0])];
      float* p = &t.sum[(size_t(y - t.pb.pMin.y) * size_t(w) + size_t(x - t.pb.pMin.x)) * 4];
      p[0] += L[0] * r.weight * fw;
      p[1] += L[1] * r.weight * fw;
      p[2] += L[2] * r.weight * fw;
      p[3] += fw;
    }
}

// The film's float pixels (film.h 83-89): xyz, filterWeightSum, splatXYZ.
struct FloatFilm {
  Bounds2i cpb;
  std::vector<float> xyz, w, splat;
  explicit FloatFilm(const Bounds2i& b)
      : cpb(b), xyz(size_t(b.Area()) * 3, 0.f), w(size_t(b.Area()), 0.f), splat(size_t(b.Area()) * 3, 0.f) {}
  size_t Index(int x, int y) const { return size_t(y - cpb.pMin.y) * size_t(cpb.Width()) + size_t(x - cpb.pMin.x); }
  // Film::MergeFilmTile (film.cpp 117-130)
  void Merge(const FloatTile& t) {
    const int tw = t.pb.Width();
    for (int y = t.pb.pMin.y; y < t.pb.pMax.y; ++y)
      for (int x = t.pb.pMin.x; x < t.pb.pMax.x; ++x) {
        const float* s = &t.sum[(size_t(y - t.pb.pMin.y) * size_t(tw) + size_t(x - t.pb.pMin.x)) * 4];
        float x3[3];
        RGBToXYZf(s, x3);
        const size_t i = Index(x, y);
        for (int k = 0; k < 3; ++k) xyz[i * 3 + size_t(k)] += x3[k];
        w[i] += s[3];
      }
  }
};

struct ReadyBlock {
  int tile;  // index in the sample-bounds tile grid
  std::vector<Record> recs;
};

// The block being read: its records while they all lie in one tile.
struct OpenBlock {
  bool open = false, scattered = false;
  uint32_t input = 0;
  uint64_t block = 0;
  int minX = 0, maxX = 0, minY = 0, maxY = 0;
  std::vector<Record> recs;
};

// pbrt-v3's 16 x 16 tiles of the sample bounds, and where each camera sample
// goes: a block whose records all lie in one tile becomes that tile's
// FilmTile, as pbrt-v3 rendered it; the records of the other blocks go to a
// fallback tile per tile, in dump order.
class TileRouter {
 public:
  TileRouter(const Bounds2i& sb, const Bounds2i& cpb, const Consts& c, int threads, ReplayResult& res)
      : sb_(sb), cpb_(cpb), c_(c), threads_(threads), res_(res),
        tilesX_((sb.Width() + kPbrtTile - 1) / kPbrtTile), tilesY_((sb.Height() + kPbrtTile - 1) / kPbrtTile),
        fallback_(size_t(tilesX_) * size_t(tilesY_)), pending_(fallback_.size()) {}

  void Add(const Record& r, uint32_t input, uint64_t block) {
    if (!cur_.open || cur_.input != input || cur_.block != block) {
      Close();
      cur_.open = true;
      cur_.input = input;
      cur_.block = block;
    }
    if (cur_.scattered) return ToFallback(r);
    const int x = FloorToInt(r.px), y = FloorToInt(r.py);
    if (cur_.recs.empty()) {
      cur_.minX = cur_.maxX = x;
      cur_.minY = cur_.maxY = y;
    } else {
      cur_.minX = std::min(cur_.minX, x);
      cur_.maxX = std::max(cur_.maxX, x);
      cur_.minY = std::min(cur_.minY, y);
      cur_.maxY = std::max(cur_.maxY, y);
    }
    if (FittingTile(cur_) < 0) {  // not one pbrt-v3 tile: this block is tiled by pixel
      cur_.scattered = true;
      for (const Record& q : cur_.recs) ToFallback(q);
      std::vector<Record>().swap(cur_.recs);
      ToFallback(r);
      return;
    }
    cur_.recs.push_back(r);
  }

  void Close() {
    if (!cur_.open) return;
    if (!cur_.scattered && !cur_.recs.empty()) {
      ready_.push_back({FittingTile(cur_), std::move(cur_.recs)});
      ++res_.tileBlocks;
    } else if (cur_.scattered) {
      ++res_.fallbackBlocks;
    }
    cur_ = OpenBlock{};
  }

  // Builds the finished blocks' FilmTiles on the workers and merges them in
  // file order; adds the pending records to their fallback tiles (one worker
  // per tile, records in dump order).
  void Flush(FloatFilm& film) {
    std::vector<std::unique_ptr<FloatTile>> built(ready_.size());
    ParallelFor(threads_, ready_.size(), [&](size_t i) {
      built[i] = std::make_unique<FloatTile>(TilePixelBounds(TileSampleBounds(ready_[i].tile), c_.radius, cpb_));
      for (const Record& r : ready_[i].recs) AddSample(*built[i], c_, r);
    });
    for (auto& t : built) film.Merge(*t);
    ready_.clear();
    ParallelFor(threads_, pendingTiles_.size(), [&](size_t k) {
      const size_t tile = size_t(pendingTiles_[k]);
      if (!fallback_[tile]) {
        fallback_[tile] = std::make_unique<FloatTile>(TilePixelBounds(TileSampleBounds(int(tile)), c_.radius, cpb_));
        ++res_.fallbackTiles;  // (one worker per tile: no race)
      }
      for (const Record& r : pending_[tile]) AddSample(*fallback_[tile], c_, r);
      std::vector<Record>().swap(pending_[tile]);
    });
    pendingTiles_.clear();
  }

  // The fallback tiles, after the blocks, in tile order.
  void MergeFallback(FloatFilm& film) const {
    for (auto& t : fallback_)
      if (t) film.Merge(*t);
  }

 private:
  Bounds2i TileSampleBounds(int tile) const {
    const int tx = tile % tilesX_, ty = tile / tilesX_;
    Bounds2i b;
    b.pMin = {sb_.pMin.x + kPbrtTile * tx, sb_.pMin.y + kPbrtTile * ty};
    b.pMax = {std::min(b.pMin.x + kPbrtTile, sb_.pMax.x), std::min(b.pMin.y + kPbrtTile, sb_.pMax.y)};
    return b;
  }
  void ToFallback(const Record& r) {
    const int x = std::min(std::max(FloorToInt(r.px), sb_.pMin.x), sb_.pMax.x - 1);
    const int y = std::min(std::max(FloorToInt(r.py), sb_.pMin.y), sb_.pMax.y - 1);
    const int tile = ((y - sb_.pMin.y) / kPbrtTile) * tilesX_ + (x - sb_.pMin.x) / kPbrtTile;
    if (pending_[size_t(tile)].empty()) pendingTiles_.push_back(tile);
    pending_[size_t(tile)].push_back(r);
  }
  // The tile whose closed 16 x 16 box holds pixels [minX, maxX] x [minY, maxY]
  // (a pixel on the far edge: pFilm = pixel + u rounded up to the next
  // integer), or -1.
  int FittingTile(const OpenBlock& b) const {
    if (b.minX < sb_.pMin.x || b.minY < sb_.pMin.y) return -1;
    const int tx = FloorDiv(b.minX - sb_.pMin.x, kPbrtTile), ty = FloorDiv(b.minY - sb_.pMin.y, kPbrtTile);
    if (tx >= tilesX_ || ty >= tilesY_) return -1;
    if (b.maxX > sb_.pMin.x + kPbrtTile * tx + kPbrtTile || b.maxY > sb_.pMin.y + kPbrtTile * ty + kPbrtTile) return -1;
    return ty * tilesX_ + tx;
  }

  const Bounds2i sb_, cpb_;
  const Consts& c_;
  const int threads_;
  ReplayResult& res_;
  const int tilesX_, tilesY_;
  std::vector<std::unique_ptr<FloatTile>> fallback_;
  std::vector<std::vector<Record>> pending_;
  std::vector<int> pendingTiles_;
  std::vector<ReadyBlock> ready_;
  OpenBlock cur_;
};

// Film::AddSplat (film.cpp 142-167): a splat outside the crop is counted, a
// bright one clamped, the rest added in XYZ.
void AddSplatV3(FloatFilm& film, const Bounds2i& cpb, float maxSampleLuminance, const Record& r, float* v,
                SchedulerStats& st) {
  const Point2i p{FloorToInt(r.px), FloorToInt(r.py)};
  if (!cpb.InsideExclusive(p)) {
    ++st.splatsOutside;
    return;
  }
  if (Yf(v) > maxSampleLuminance) {
    const float s = maxSampleLuminance / Yf(v);
    for (int k = 0; k < 3; ++k) v[k] *= s;
  }
  float x3[3];
  RGBToXYZf(v, x3);
  const size_t pi = film.Index(p.x, p.y);
  for (int k = 0; k < 3; ++k) film.splat[pi * 3 + size_t(k)] += x3[k];
}

// Film::WriteImage (film.cpp 169-211), in float.
void DevelopV3(const FloatFilm& film, const ReplayOptions& o, ReplayResult& res) {
  const Bounds2i& cpb = film.cpb;
  Image& img = res.image;
  img.fullResolution = o.film.header.fullResolution;
  img.dataWindow = cpb;
  img.rgb.resize(size_t(cpb.Area()) * 3);
  for (int y = cpb.pMin.y; y < cpb.pMax.y; ++y)
    for (int x = cpb.pMin.x; x < cpb.pMax.x; ++x) {
      const size_t i = film.Index(x, y);
      float rgb[3];
      XYZToRGBf(&film.xyz[i * 3], rgb);
      const float ws = film.w[i];
      bool overflow = !std::isfinite(ws);
      for (int k = 0; k < 3; ++k)
        overflow |= !std::isfinite(film.xyz[i * 3 + size_t(k)]) || !std::isfinite(film.splat[i * 3 + size_t(k)]);
      res.develop.overflowPixels += overflow;
      if (ws != 0) {
        const float invWt = 1.f / ws;
        for (float& ch : rgb) ch = std::max(0.f, ch * invWt);
        if (ws < 0) ++res.develop.negativeWeightPixels;
      } else {
        ++res.develop.zeroWeightPixels;
      }
      float srgb[3];
      XYZToRGBf(&film.splat[i * 3], srgb);
      for (int k = 0; k < 3; ++k) {
        rgb[k] += o.splatScale * srgb[k];
        rgb[k] *= o.scale;
        img.rgb[i * 3 + size_t(k)] = rgb[k];
      }
    }
}

}  // namespace

ReplayResult ReplayPbrtV3(SampleSource& src, const ReplayOptions& o, uint64_t firstSample,
                          const std::vector<InputInfo>* inputs) {
  const FilmSettings& fs = o.film;
  if (fs.tableSize != 16) throw UsageError("--precision pbrt-v3 uses pbrt-v3's 16-bin filter table (--filter-table 16)");
  const Bounds2i cpb = CroppedPixelBounds(fs.header.fullResolution, fs.crop);
  if (cpb.Empty()) throw UsageError("the crop window covers no pixel");
  const Bounds2i sb = SampleBounds(cpb, fs.filter.radius);
  const FilterTable table = FilterTable::Make(fs.filter, 16);
  const Consts c{&table, fs.filter.radius, {1 / fs.filter.radius.x, 1 / fs.filter.radius.y}, fs.maxSampleLuminance};
  const bool xyzInput = fs.header.color == ColorSpace::XYZ;
  FloatFilm film(cpb);
  ReplayResult res;
  SchedulerStats& st = res.stats;
  TileRouter router(sb, cpb, c, o.threads, res);
  SampleChunk chunk;
  uint64_t nSamples = firstSample, nSplats = 0;
  const std::vector<InputInfo> names = inputs ? *inputs : src.Inputs();
  const RecordRules rules{cpb, fs.filter.radius, ColorSpace::RGB, {fs.invalid, fs.negative}, false};
  RecordTally tally;
  while (src.Next(chunk)) try {
    DecodeBlocks(chunk);  // a run's source leaves compressed blocks to its consumer
    chunk.firstSample = nSamples;
    chunk.firstSplat = nSplats;
    if (xyzInput)  // pbrt-v3 films are RGB: each record's XYZ to RGB first, in float
      for (RecordVector* v : {&chunk.samples, &chunk.splats})
        for (Record& r : *v) {
          float rgb[3];
          XYZToRGBf(r.L, rgb);
          for (int k = 0; k < 3; ++k) r.L[k] = rgb[k];
        }
    // camera samples in file order, each with its span's block; splats in file order
    size_t span = 0;
    VisitRecords(
        chunk, rules, tally,
        [&](const Record& r, size_t i, int) {
          const std::vector<RecordSpan>& sp = chunk.spans;
          while (span < sp.size() && (sp[span].kind != 1 || i >= sp[span].first + sp[span].count)) ++span;
          router.Add(r, chunk.input, span < sp.size() ? sp[span].block : 0);
        },
        [&](const Record& r, float* v, size_t, int) { AddSplatV3(film, cpb, fs.maxSampleLuminance, r, v, st); });
    nSamples += chunk.samples.size();
    nSplats += chunk.splats.size();
    router.Flush(film);
  } catch (const PolicyError& e) {  // the file and where in it
    throw InputError(chunk.Where(names.at(chunk.input).name, e.kind, e.indexInChunk) + ": " + e.what());
  }
  router.Close();
  router.Flush(film);
  router.MergeFallback(film);
  st.samples = nSamples - firstSample;
  st.splats = nSplats;
  st.sampleInvalid = std::move(tally.samples);
  st.splatInvalid = std::move(tally.splats);
  st.samplesZeroed = tally.zeroed;
  DevelopV3(film, o, res);
  return res;
}

}  // namespace pbrtfilm
