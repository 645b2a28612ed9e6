#include "film.h"
#include "footprint.h"

#include <algorithm>
#include <cmath>

#include "color.h"
#include "errors.h"
#include "parallel.h"

namespace pbrtfilm {

Bounds2i CroppedPixelBounds(Point2i res, const std::array<float, 4>& c) {
  // pbrt-v3 film.cpp 55-59: int * float in float, then ceil.
  Bounds2i b;
  b.pMin = {int(std::ceil(float(res.x) * c[0])), int(std::ceil(float(res.y) * c[2]))};
  b.pMax = {int(std::ceil(float(res.x) * c[1])), int(std::ceil(float(res.y) * c[3]))};
  return b;
}

Bounds2i SampleBounds(const Bounds2i& cpb, Point2f r) {
  // pbrt-v3 film.cpp 80-86: Floor(pMin + 0.5 - r), Ceil(pMax - 0.5 + r), in float.
  Bounds2i b;
  b.pMin = {int(std::floor((float(cpb.pMin.x) + 0.5f) - r.x)), int(std::floor((float(cpb.pMin.y) + 0.5f) - r.y))};
  b.pMax = {int(std::ceil((float(cpb.pMax.x) - 0.5f) + r.x)), int(std::ceil((float(cpb.pMax.y) - 0.5f) + r.y))};
  return b;
}

const char* InvalidPolicyName(InvalidPolicy p) {
  switch (p) {
    case InvalidPolicy::Drop: return "drop";
    case InvalidPolicy::Zero: return "zero";
    case InvalidPolicy::Error: return "error";
    case InvalidPolicy::Keep: return "keep";
  }
  return "?";
}

const char* InvalidClassName(int c) {
  static const char* n[] = {"nan", "inf", "negative", "outside"};  // "outside": out of reach
  return c >= 0 && c < kInvalidClasses ? n[c] : "?";
}

void InvalidStats::Merge(const InvalidStats& o) {
  for (int c = 0; c < kInvalidClasses; ++c) {
    count[c] += o.count[c];
    for (uint64_t i : o.first[c])
      if (first[c].size() < kFirst) first[c].push_back(i);
  }
}

int ClassifySample(const Record& r, const Bounds2i& cpb, Point2f radius) {
  const float v[6] = {r.px, r.py, r.L[0], r.L[1], r.L[2], r.weight};
  bool nan = false, inf = false, neg = false;
  for (float x : v) {
    nan |= std::isnan(x);
    inf |= std::isinf(x);
  }
  if (nan) return kInvalidNaN;
  if (inf) return kInvalidInf;
  // Out of reach: pbrt-v3's float footprint (footprint.h) reaches no pixel.
  if (SampleFootprint(r.px, r.py, radius, cpb).Empty()) return kInvalidOutside;
  for (int c = 0; c < 3; ++c) neg |= r.L[c] < 0.f;
  neg |= r.weight < 0.f;
  return neg ? kInvalidNegative : -1;
}

int ClassifySplat(const Record& r, float v[3], ColorSpace color) {
  for (int c = 0; c < 3; ++c) v[c] = r.L[c] * r.weight;
  if (std::isnan(r.px) || std::isnan(r.py) || std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2]))
    return kInvalidNaN;
  if (std::isinf(r.px) || std::isinf(r.py)) return kInvalidInf;
  const float y = Luminance(v, color);
  if (std::isnan(y)) return kInvalidNaN;
  if (std::isinf(y) || std::isinf(v[0]) || std::isinf(v[1]) || std::isinf(v[2])) return kInvalidInf;
  if (y < 0.f) return kInvalidNegative;  // pbrt-v3 film.cpp 149-152
  return -1;
}

const char* LobePolicyName(LobePolicy p) { return p == LobePolicy::Positive ? "positive" : "pbrt"; }

int Film::TileRowsFor(const Bounds2i& cpb) { return std::max(1, std::min(kTileSize, cpb.Height())); }

size_t Film::PlaneStrideFor(const Bounds2i& cpb) {
  // kTilePlane for films of 64 rows or more; a shorter film has one row of
  // tiles with only its own rows (a 2^20 x 1 film: 76 doubles a plane, not 4360)
  return size_t(TileRowsFor(cpb)) * size_t(kTileRowStride) + 8;
}

uint64_t Film::RequiredBytes(const Bounds2i& cpb, int planes) {
  uint64_t tx = (uint64_t(cpb.Width()) + kTileSize - 1) / kTileSize;
  uint64_t ty = (uint64_t(cpb.Height()) + kTileSize - 1) / kTileSize;
  return tx * ty * uint64_t(planes) * uint64_t(PlaneStrideFor(cpb)) * sizeof(double);
}

Film::Film(const FilmSettings& s) : settings_(s), table_(FilterTable::Make(s.filter, s.tableSize)) {
  croppedPixelBounds_ = s.cropPixels.Empty() ? CroppedPixelBounds(s.header.fullResolution, s.crop) : s.cropPixels;
  if (croppedPixelBounds_.Empty()) throw UsageError("the crop window covers no pixel");
  sampleBounds_ = SampleBounds(croppedPixelBounds_, s.filter.radius);
  tilesX_ = (croppedPixelBounds_.Width() + kTileSize - 1) / kTileSize;
  tilesY_ = (croppedPixelBounds_.Height() + kTileSize - 1) / kTileSize;
  bool negative = false;
  if (s.tableSize > 0) {
    for (float v : table_.tx) negative |= v < 0;
    for (float v : table_.ty) negative |= v < 0;
  } else {
    negative = SpecOf(s.filter.kind).negativeLobes;
  }
  lobePlanes_ = !negative ? 0 : s.lobes == LobePolicy::Positive ? 4 : 1;
  planes_ = 4 + lobePlanes_ + (s.stats ? 4 : 0);
  planeStride_ = PlaneStrideFor(croppedPixelBounds_);
  acc_ = HugeBuffer<double>(RequiredBytes(croppedPixelBounds_, planes_) / sizeof(double));
  touched_.reset(new std::atomic<uint8_t>[size_t(TileCount())]);
  for (int t = 0; t < TileCount(); ++t) touched_[size_t(t)].store(0, std::memory_order_relaxed);
}

Bounds2i Film::TileBounds(int tile) const {
  const int tx = tile % tilesX_, ty = tile / tilesX_;
  Bounds2i b;
  b.pMin = {croppedPixelBounds_.pMin.x + tx * kTileSize, croppedPixelBounds_.pMin.y + ty * kTileSize};
  b.pMax = {std::min(b.pMin.x + kTileSize, croppedPixelBounds_.pMax.x),
            std::min(b.pMin.y + kTileSize, croppedPixelBounds_.pMax.y)};
  return b;
}

size_t Film::PixelOffset(Point2i p) const {
  const int lx = p.x - croppedPixelBounds_.pMin.x, ly = p.y - croppedPixelBounds_.pMin.y;
  const int tile = (ly / kTileSize) * tilesX_ + lx / kTileSize;
  return size_t(tile) * TileDoubles() + size_t((ly % kTileSize) * kTileRowStride + lx % kTileSize);
}

std::array<double, 4> Film::PixelSums(Point2i p) const {
  const double* t = acc_.data() + PixelOffset(p);
  return {t[0], t[planeStride_], t[2 * planeStride_], t[3 * planeStride_]};
}

double Film::PlaneValue(Point2i p, int k) const { return acc_[PixelOffset(p) + size_t(k) * planeStride_]; }

void Film::AddToPlane(Point2i p, int k, double v) {
  const int lx = p.x - croppedPixelBounds_.pMin.x, ly = p.y - croppedPixelBounds_.pMin.y;
  touched_[size_t((ly / kTileSize) * tilesX_ + lx / kTileSize)].store(1, std::memory_order_relaxed);
  acc_[PixelOffset(p) + size_t(k) * planeStride_] += v;
}

void Film::AddToSplat(Point2i p, int c, double v) {
  if (splat_.empty()) splat_ = HugeBuffer<double>(size_t(croppedPixelBounds_.Area()) * 3);
  const size_t i = size_t(p.y - croppedPixelBounds_.pMin.y) * size_t(croppedPixelBounds_.Width()) +
                   size_t(p.x - croppedPixelBounds_.pMin.x);
  splat_[i * 3 + size_t(c)] += v;
}

std::vector<float> AovChannel(const Film& film, const std::string& name) {
  const Bounds2i& b = film.GetCroppedPixelBounds();
  if (name != "weight" && !film.HasStats()) throw UsageError("--aov " + name + " needs the statistics planes");
  const ColorSpace color = film.Settings().header.color;
  const int sp = film.StatsPlane();
  std::vector<float> out(size_t(b.Area()));
  size_t o = 0;
  for (int y = b.pMin.y; y < b.pMax.y; ++y)
    for (int x = b.pMin.x; x < b.pMax.x; ++x) {
      const std::array<double, 4> s = film.PixelSums({x, y});
      double v = 0;
      if (name == "weight") {
        v = s[3];
      } else if (name == "count") {
        v = film.PlaneValue({x, y}, sp);
      } else {
        // Var(mu) ~ sum w^2 (Y - mu)^2 / (sum w)^2, mu = sum w Y / sum w (delta method
        // for a ratio estimator with independent samples; = s^2 / n for equal weights)
        const double W = s[3];
        if (W != 0) {
          const double Ysum = Luminance(s[0], s[1], s[2], color);
          const double mu = Ysum / W;
          const double w2 = film.PlaneValue({x, y}, sp + 1), w2y = film.PlaneValue({x, y}, sp + 2),
                       w2yy = film.PlaneValue({x, y}, sp + 3);
          v = std::max(0.0, (w2yy - 2 * mu * w2y + mu * mu * w2) / (W * W));
        }
      }
      out[o++] = float(v);
    }
  return out;
}

void Film::AddSplat(Point2i p, const float v[3]) {
  for (int c = 0; c < 3; ++c) AddToSplat(p, c, double(v[c]));
}

const double* Film::SplatSums(Point2i p) const {
  if (splat_.empty()) return nullptr;
  const size_t i = size_t(p.y - croppedPixelBounds_.pMin.y) * size_t(croppedPixelBounds_.Width()) +
                   size_t(p.x - croppedPixelBounds_.pMin.x);
  return splat_.data() + i * 3;
}

// Input colour space -> output RGB. An RGB dump's weighted mean is its
// pixel, with no colour round trip (pbrt-v3 goes through XYZ with two 6-digit
// matrices that are not inverses: white drifts by up to 9.5e-7, a primary
// leaks into the others; --precision pbrt-v3 keeps that); an XYZ dump is
// converted once, in double.
static void ToOutputRGB(const double in[3], ColorSpace color, double out[3]) {
  if (color == ColorSpace::RGB) {
    out[0] = in[0];
    out[1] = in[1];
    out[2] = in[2];
  } else {
    XYZToRGBExact(in, out);
  }
}

// pbrt-v3's max(0, v), except that a NaN (from sums that overflowed) stays
// NaN, to be counted and handled by --nonfinite instead of becoming 0 unseen.
static inline double ClampBelow(double v) { return std::isnan(v) ? v : std::max(0.0, v); }

void DevelopRows(const Film& film, const DevelopOptions& opts, int yBegin, int yEnd, float* outRows, DevelopStats* stats) {
  const Bounds2i& b = film.GetCroppedPixelBounds();
  const ColorSpace color = film.Settings().header.color;
  const size_t rows = size_t(yEnd - yBegin);
  std::vector<DevelopStats> rowStats(rows);
  const bool lobes = film.HasNegativeLobes();
  const bool positive = film.LobePlanes() == 4;
  const double threshold = film.Settings().lobeThreshold;
  const int tilesX = film.TilesX();
  const size_t ps = film.PlaneStride();
  ParallelFor(opts.threads, rows, [&](size_t r) {
    const int y = yBegin + int(r);
    const int ly = y - b.pMin.y;
    DevelopStats& st = rowStats[r];
    float* out = outRows + r * size_t(b.Width()) * 3;
    const double* splatRow = film.HasSplats() ? film.SplatSums({b.pMin.x, y}) : nullptr;
    // + splat scale * the pixel's splats, * scale, to float
    auto finish = [&](double rgb[3], float* o) {
      if (splatRow) {
        double srgb[3];
        ToOutputRGB(splatRow, color, srgb);
        splatRow += 3;
        for (int c = 0; c < 3; ++c) rgb[c] += double(opts.splatScale) * srgb[c];
      }
      for (int c = 0; c < 3; ++c) o[c] = float(rgb[c] * double(opts.scale));
    };
    // one tile's row segment at a time: the planes are read straight from the tile
    for (int tx = 0; tx < tilesX; ++tx) {
      const int tile = (ly >> kTileShift) * tilesX + tx;
      const int n = std::min(kTileSize, b.Width() - tx * kTileSize);
      if (!film.TileTouched(tile)) {  // no record reached it: weight 0, only splats
        st.zeroWeightPixels += uint64_t(n);
        for (int i = 0; i < n; ++i, out += 3) {
          double rgb[3] = {0, 0, 0};
          finish(rgb, out);
        }
        continue;
      }
      const double* t = film.TilePixels(tile) + (ly & (kTileSize - 1)) * kTileRowStride;
      for (int i = 0; i < n; ++i, out += 3) {
        const double s[3] = {t[i], t[i + ps], t[i + 2 * ps]};
        const double wsum = t[i + 3 * ps];
        double rgb[3];
        ToOutputRGB(s, color, rgb);
        bool repaired = false;
        if (lobes) {
          // sum |w| = 2 sum max(w, 0) - sum w
          const double wpos = t[i + 4 * ps], wabs = 2 * wpos - wsum;
          const bool fragile = wabs > 0 && (wsum <= 0 || std::abs(wsum) < threshold * wabs);
          if (fragile) {
            ++st.fragilePixels;
            if (positive) {
              repaired = true;
              if (wpos > 0) {
                const double p[3] = {t[i + 5 * ps], t[i + 6 * ps], t[i + 7 * ps]};
                ToOutputRGB(p, color, rgb);
                for (double& c : rgb) c = ClampBelow(c / wpos);
                ++st.fragileRepaired;
              } else {
                rgb[0] = rgb[1] = rgb[2] = 0;
                ++st.fragileUnresolved;
              }
            }
          }
        }
        if (repaired) {
        } else if (wsum != 0) {
          for (double& c : rgb) c = ClampBelow(c / wsum);
          if (wsum < 0) ++st.negativeWeightPixels;
        } else {
          ++st.zeroWeightPixels;
        }
        finish(rgb, out);
      }
    }
  });
  if (stats)
    for (auto& st : rowStats) {
      stats->zeroWeightPixels += st.zeroWeightPixels;
      stats->negativeWeightPixels += st.negativeWeightPixels;
      stats->fragilePixels += st.fragilePixels;
      stats->fragileRepaired += st.fragileRepaired;
      stats->fragileUnresolved += st.fragileUnresolved;
    }
}

Image Develop(const Film& film, const DevelopOptions& opts, DevelopStats* stats) {
  const Bounds2i& b = film.GetCroppedPixelBounds();
  Image img;
  img.fullResolution = film.FullResolution();
  img.dataWindow = b;
  img.rgb.resize(size_t(b.Area()) * 3);
  if (stats) *stats = DevelopStats{};
  DevelopRows(film, opts, b.pMin.y, b.pMax.y, img.rgb.data(), stats);
  return img;
}

}  // namespace pbrtfilm
