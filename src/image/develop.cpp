#include "image/develop.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "base/color.h"
#include "base/errors.h"
#include "base/parallel.h"
#include "film/tile_layout.h"

namespace pbrtfilm {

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
        v = s[kPlaneWeight];
      } else if (name == "count") {
        v = film.PlaneValue({x, y}, sp + kStatCount);
      } else {
        // Var(mu) ~ sum w^2 (Y - mu)^2 / (sum w)^2, mu = sum w Y / sum w (delta method
        // for a ratio estimator with independent samples; = s^2 / n for equal weights)
        const double W = s[kPlaneWeight];
        if (W != 0) {
          const double Ysum = Luminance(s[kPlaneR], s[kPlaneG], s[kPlaneB], color);
          const double mu = Ysum / W;
          const double w2 = film.PlaneValue({x, y}, sp + kStatW2), w2y = film.PlaneValue({x, y}, sp + kStatW2Y),
                       w2yy = film.PlaneValue({x, y}, sp + kStatW2YY);
          v = std::max(0.0, (w2yy - 2 * mu * w2y + mu * mu * w2) / (W * W));
        }
      }
      out[o++] = float(v);
    }
  return out;
}

// The colour step. Input colour space -> output RGB. An RGB dump's weighted
// mean is its pixel, with no colour round trip (pbrt-v3 goes through XYZ with
// two 6-digit matrices that are not inverses: white drifts by up to 9.5e-7, a
// primary leaks into the others; --precision pbrt-v3 keeps that); an XYZ dump
// is converted once, in double.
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
  const bool positive = film.LobePlanes() == kLobePlanesPositive;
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
        if (!splatRow) {  // what finish gives a zero pixel, in one fill (a sparse film's untouched rows)
          std::fill(out, out + size_t(n) * 3, float(0.0 * double(opts.scale)));
          out += size_t(n) * 3;
          continue;
        }
        for (int i = 0; i < n; ++i, out += 3) {
          double rgb[3] = {0, 0, 0};
          finish(rgb, out);
        }
        continue;
      }
      const double* t = film.TilePixels(tile) + (ly & (kTileSize - 1)) * kTileRowStride;
      for (int i = 0; i < n; ++i, out += 3) {
        const double s[3] = {t[i + kPlaneR * ps], t[i + kPlaneG * ps], t[i + kPlaneB * ps]};
        const double wsum = t[i + kPlaneWeight * ps];
        double rgb[3];
        ToOutputRGB(s, color, rgb);
        bool repaired = false;
        if (lobes) {
          // sum |w| = 2 sum max(w, 0) - sum w
          const double wpos = t[i + kPlanePositiveWeight * ps], wabs = 2 * wpos - wsum;
          const bool fragile = wabs > 0 && (wsum <= 0 || std::abs(wsum) < threshold * wabs);
          if (fragile) {
            ++st.fragilePixels;
            if (positive) {
              repaired = true;
              if (wpos > 0) {
                const double p[3] = {t[i + kPlanePositiveR * ps], t[i + kPlanePositiveG * ps],
                                     t[i + kPlanePositiveB * ps]};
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
