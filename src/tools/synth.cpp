#include "tools/synth.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "base/memory_budget.h"
#include "dump/dump_writer.h"
#include "base/errors.h"
#include "base/gauss_legendre.h"
#include "base/parallel.h"

namespace pbrtfilm {

SceneKind ParseScene(const std::string& n) {
  if (n == "constant") return SceneKind::Constant;
  if (n == "zoneplate") return SceneKind::ZonePlate;
  if (n == "edge") return SceneKind::SlantedEdge;
  if (n == "hdrdisc") return SceneKind::HdrDisc;
  throw UsageError("unknown scene \"" + n + "\", expected constant, zoneplate, edge or hdrdisc");
}

const char* SceneName(SceneKind k) {
  switch (k) {
    case SceneKind::Constant: return "constant";
    case SceneKind::ZonePlate: return "zoneplate";
    case SceneKind::SlantedEdge: return "edge";
    case SceneKind::HdrDisc: return "hdrdisc";
  }
  return "?";
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kConstant = 0.5;
constexpr double kEdgeAngle = 0.1;  // radians from vertical
constexpr double kEdgeLow = 0.1, kEdgeHigh = 1.0;
constexpr double kDiscValue = 1000.0, kDiscRadius = 2.5;

struct Geometry {
  double cx, cy, k;  // zone plate centre and chirp: local frequency k * r cycles/pixel
  double ex, ey;     // a point on the edge
  double dx, dy;     // disc centre
  double W;
};

Geometry Geo(const SceneParams& s) {
  Geometry g;
  g.W = s.resolution.x;
  g.cx = s.resolution.x * 0.5;
  g.cy = s.resolution.y * 0.5;
  // 0.75 cycles/pixel (1.5 x Nyquist) at the corner
  g.k = 0.75 / std::sqrt(g.cx * g.cx + g.cy * g.cy);
  g.ex = s.resolution.x * 0.5 + 0.3;
  g.ey = s.resolution.y * 0.5;
  g.dx = s.resolution.x * 0.7 + 0.25;
  g.dy = s.resolution.y * 0.35 + 0.4;
  return g;
}

double Gradient(const Geometry& g, double x) { return 0.1 + 0.9 * x / g.W; }

// x of the edge at height y: left of it (x < EdgeX(y)) is the bright side
double EdgeX(const Geometry& g, double y) { return g.ex - (y - g.ey) * std::tan(kEdgeAngle); }

using GL = GaussLegendre;

// Integral of fn over [a, b] cut at the sorted breakpoints inside it.
template <typename Fn>
double Piecewise(const GL& gl, double a, double b, std::vector<double> cuts, Fn&& fn) {
  if (!(b > a)) return 0;
  cuts.push_back(a);
  cuts.push_back(b);
  std::sort(cuts.begin(), cuts.end());
  double sum = 0;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double lo = std::max(a, cuts[i]), hi = std::min(b, cuts[i + 1]);
    if (!(hi > lo)) continue;
    const double m = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    for (size_t k = 0; k < gl.x.size(); ++k) sum += gl.w[k] * h * fn(m + h * gl.x[k]);
  }
  return sum;
}

// Kinks of the 1D filter on [-r, r].
std::vector<double> Kinks(double r) {
  std::vector<double> k = {-r, -0.5 * r, 0, 0.5 * r, r};
  for (double v = -std::floor(r); v <= r; v += 1) k.push_back(v);
  return k;
}

struct Filter1D {
  FilterParams f;
  int axis;
  double r;
  double operator()(double u) const { return double(Evaluate1D(f, axis, float(u))); }
};

// Reference value of one pixel centre (c = pixel + 0.5).
double PixelReference(const SceneParams& s, const Geometry& g, const FilterParams& f, const GL& gl, double cx,
                      double cy) {
  const Filter1D fx{f, 0, f.radius.x}, fy{f, 1, f.radius.y};
  const double rx = fx.r, ry = fy.r;
  const std::vector<double> kx = Kinks(rx), ky = Kinks(ry);
  auto Fx = [&](double a, double b) {  // integral of fx over [a, b] ∩ [-rx, rx]
    return Piecewise(gl, std::max(a, -rx), std::min(b, rx), kx, fx);
  };
  const double ix = Fx(-rx, rx), iy = Piecewise(gl, -ry, ry, ky, fy);
  const double norm = ix * iy;
  switch (s.kind) {
    case SceneKind::Constant:
      return kConstant;
    case SceneKind::ZonePlate: {
      const double num = Piecewise(gl, -ry, ry, ky, [&](double v) {
        const double y = cy + v;
        return fy(v) * Piecewise(gl, -rx, rx, kx, [&](double u) {
                 const double x = cx + u, r2 = (x - g.cx) * (x - g.cx) + (y - g.cy) * (y - g.cy);
                 return fx(u) * (0.5 + 0.5 * std::cos(kPi * g.k * r2));
               });
      });
      return num / norm;
    }
    case SceneKind::SlantedEdge: {
      // cut v = y - cy where the edge crosses a kink b of fx:
      // EdgeX(y) - cx = b  <=>  y = ey + (ex - cx - b) / tan(angle)
      const double t = std::tan(kEdgeAngle);
      std::vector<double> vc = ky;
      for (double b : kx) vc.push_back(g.ey + (g.ex - cx - b) / t - cy);
      const double num = Piecewise(gl, -ry, ry, vc, [&](double v) {
        const double xe = EdgeX(g, cy + v) - cx;
        return fy(v) * (kEdgeLow * ix + (kEdgeHigh - kEdgeLow) * Fx(-rx, xe));
      });
      return num / norm;
    }
    case SceneKind::HdrDisc: {
      // gradient: smooth and linear in x
      const double grad = Piecewise(gl, -rx, rx, kx, [&](double u) { return fx(u) * Gradient(g, cx + u); }) * iy;
      // disc: y = dy + R sin(phi), chord [dx - R cos(phi), dx + R cos(phi)]
      const double R = kDiscRadius;
      std::vector<double> pc;
      for (double b : ky) {
        const double sphi = (cy + b - g.dy) / R;
        if (std::abs(sphi) <= 1) pc.push_back(std::asin(sphi));
      }
      for (double b : kx)
        for (double sgn : {-1.0, 1.0}) {
          const double cphi = sgn * (cx + b - g.dx) / R;
          if (cphi >= 0 && cphi <= 1) {
            pc.push_back(std::acos(cphi));
            pc.push_back(-std::acos(cphi));
          }
        }
      const double disc = Piecewise(gl, -kPi / 2, kPi / 2, pc, [&](double phi) {
        const double v = g.dy + R * std::sin(phi) - cy;
        if (std::abs(v) > ry) return 0.0;
        const double h = R * std::cos(phi);
        return fy(v) * Fx(g.dx - h - cx, g.dx + h - cx) * R * std::cos(phi);
      });
      // inside the disc the value is kDiscValue instead of the gradient: add (value - gradient) there
      const double discGrad = Piecewise(gl, -kPi / 2, kPi / 2, pc, [&](double phi) {
        const double v = g.dy + R * std::sin(phi) - cy;
        if (std::abs(v) > ry) return 0.0;
        const double h = R * std::cos(phi);
        const double a = std::max(g.dx - h - cx, -rx), b = std::min(g.dx + h - cx, rx);
        const double gi = Piecewise(gl, a, b, kx, [&](double u) { return fx(u) * Gradient(g, cx + u); });
        return fy(v) * gi * R * std::cos(phi);
      });
      return (grad + kDiscValue * disc - discGrad) / norm;
    }
  }
  return 0;
}

}  // namespace

double SceneValue(const SceneParams& s, double x, double y) {
  const Geometry g = Geo(s);
  switch (s.kind) {
    case SceneKind::Constant: return kConstant;
    case SceneKind::ZonePlate: {
      const double r2 = (x - g.cx) * (x - g.cx) + (y - g.cy) * (y - g.cy);
      return 0.5 + 0.5 * std::cos(kPi * g.k * r2);
    }
    case SceneKind::SlantedEdge: return x < EdgeX(g, y) ? kEdgeHigh : kEdgeLow;
    case SceneKind::HdrDisc: {
      const double d2 = (x - g.dx) * (x - g.dx) + (y - g.dy) * (y - g.dy);
      return d2 < kDiscRadius * kDiscRadius ? kDiscValue : Gradient(g, x);
    }
  }
  return 0;
}

uint64_t WriteSyntheticDump(const std::string& path, const SynthOptions& o, const OutputOptions& outOpts) {
  const SceneParams& s = o.scene;
  if (s.resolution.x < 1 || s.resolution.y < 1 || s.resolution.x > 16384 || s.resolution.y > 16384)
    throw UsageError("synth: resolution must be 1..16384 per axis");
  if (o.spp < 1 || o.spp > 1 << 20) throw UsageError("synth: --spp must be 1..1048576");
  Header h;
  h.fullResolution = s.resolution;
  h.settings = o.settings;
  BinaryDumpWriter w(path, h, outOpts);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int sx = int(std::floor(std::sqrt(double(o.spp)))), sy = o.spp / std::max(1, sx);
  while (sx * sy != o.spp) {
    --sx;
    sy = o.spp / sx;
  }
  const int x0 = -o.pad, y0 = -o.pad, x1 = s.resolution.x + o.pad, y1 = s.resolution.y + o.pad;
  auto pixel = [&](int x, int y, std::vector<Record>& out) {
    for (int k = 0; k < o.spp; ++k) {
      double ox, oy;
      if (o.stratified) {
        ox = ((k % sx) + u(rng)) / sx;
        oy = ((k / sx) + u(rng)) / sy;
      } else {
        ox = u(rng);
        oy = u(rng);
      }
      Record r;
      r.px = float(x + ox);
      r.py = float(y + oy);
      const float v = float(SceneValue(s, double(r.px), double(r.py)));
      r.L[0] = r.L[1] = r.L[2] = v;
      r.weight = 1.f;
      out.push_back(r);
    }
  };
  std::vector<Record> blk;
  uint64_t n = 0;
  if (o.order == SampleOrder::Random) {
    std::vector<Record> all;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) pixel(x, y, all);
    std::shuffle(all.begin(), all.end(), rng);
    w.WriteBlock(1, all.data(), all.size());
    n = all.size();
  } else if (o.order == SampleOrder::Scanline) {
    for (int y = y0; y < y1; ++y) {
      blk.clear();
      for (int x = x0; x < x1; ++x) pixel(x, y, blk);
      w.WriteBlock(1, blk.data(), blk.size());
      n += blk.size();
    }
  } else {
    for (int ty = y0; ty < y1; ty += 16)
      for (int tx = x0; tx < x1; tx += 16) {
        blk.clear();
        for (int y = ty; y < std::min(ty + 16, y1); ++y)
          for (int x = tx; x < std::min(tx + 16, x1); ++x) pixel(x, y, blk);
        w.WriteBlock(1, blk.data(), blk.size());
        n += blk.size();
      }
  }
  w.Close();
  return n;
}

Image ReferenceImage(const SceneParams& s, const FilterParams& filter, int order, int threads) {
  ValidateFilterParams(filter);
  const Geometry g = Geo(s);
  const GL gl(order);
  MemoryEstimate e;  // the guard every command has (memory_budget.h)
  e.baseline = CurrentRssBytes();
  e.Add("reference image", uint64_t(s.resolution.x) * uint64_t(s.resolution.y) * 3 * sizeof(float));
  CheckMemory(e, "synth --reference", "a smaller --resolution");
  Image img;
  img.fullResolution = s.resolution;
  img.dataWindow = {{0, 0}, s.resolution};
  img.rgb.resize(size_t(s.resolution.x) * size_t(s.resolution.y) * 3);
  ParallelFor(threads, size_t(s.resolution.y), [&](size_t y) {
    for (int x = 0; x < s.resolution.x; ++x) {
      const double v = PixelReference(s, g, filter, gl, x + 0.5, double(y) + 0.5);
      float* o = &img.rgb[(y * size_t(s.resolution.x) + size_t(x)) * 3];
      o[0] = o[1] = o[2] = float(v);
    }
  });
  return img;
}

double ReferenceError(const SceneParams& s, const FilterParams& filter, int order, int threads) {
  const Geometry g = Geo(s);
  const GL a(order), b(2 * order);
  std::vector<double> worst(size_t(s.resolution.y), 0);
  ParallelFor(threads, size_t(s.resolution.y), [&](size_t y) {
    for (int x = 0; x < s.resolution.x; ++x) {
      const double va = PixelReference(s, g, filter, a, x + 0.5, double(y) + 0.5);
      const double vb = PixelReference(s, g, filter, b, x + 0.5, double(y) + 0.5);
      worst[y] = std::max(worst[y], std::abs(va - vb));
    }
  });
  return *std::max_element(worst.begin(), worst.end());
}

}  // namespace pbrtfilm
