// pbrt_film_replay: an independent float32 replay of pbrt-v3's film over a
// recorded dump, written from FILM_SEMANTICS.md (sections 2-9), to check that
// a recording holds exactly what pbrt's film received: replayed in file
// order (one block = one FilmTile, merged in block order; splats in file
// order) it must give pbrt's own PFM bit for bit, except for the order of
// splats added by several threads at once (pbrt's AtomicFloat adds them in
// whatever order the threads reach them).
//
//   pbrt_film_replay DUMP.bin OUT.pfm FILTER [name=value...]
//     FILTER: box | gaussian | mitchell | triangle
//     names: xwidth ywidth alpha B C scale maxsampleluminance splatscale
//
// Build: g++ -std=c++17 -O2 pbrt_film_replay.cpp (no -ffast-math, no FMA:
// every operation rounds to float as in pbrt-v3's default build).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace {

struct Rec {
  float x, y, r, g, b, w;
};

void ToXYZ(const float c[3], float xyz[3]) {
  xyz[0] = 0.412453f * c[0] + 0.357580f * c[1] + 0.180423f * c[2];
  xyz[1] = 0.212671f * c[0] + 0.715160f * c[1] + 0.072169f * c[2];
  xyz[2] = 0.019334f * c[0] + 0.119193f * c[1] + 0.950227f * c[2];
}
void ToRGB(const float xyz[3], float c[3]) {
  c[0] = 3.240479f * xyz[0] - 1.537150f * xyz[1] - 0.498535f * xyz[2];
  c[1] = -0.969256f * xyz[0] + 1.875991f * xyz[1] + 0.041556f * xyz[2];
  c[2] = 0.055648f * xyz[0] - 0.204043f * xyz[1] + 1.057311f * xyz[2];
}
float Luminance(const float c[3]) { return 0.212671f * c[0] + 0.715160f * c[1] + 0.072169f * c[2]; }

struct Filter {
  std::string name;
  float rx = 0.5f, ry = 0.5f, alpha = 2.f, B = 1.f / 3.f, C = 1.f / 3.f;
  float Mitchell1D(float x) const {
    x = std::abs(2 * x);
    if (x > 1)
      return ((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x + (8 * B + 24 * C)) *
             (1.f / 6.f);
    return ((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x + (6 - 2 * B)) * (1.f / 6.f);
  }
  float Gauss(float d, float e) const { return std::max(0.f, float(std::exp(-alpha * d * d) - e)); }
  float Eval(float px, float py) const {
    if (name == "box") return 1.f;
    if (name == "triangle") return std::max(0.f, rx - std::abs(px)) * std::max(0.f, ry - std::abs(py));
    if (name == "gaussian") {
      const float ex = std::exp(-alpha * rx * rx), ey = std::exp(-alpha * ry * ry);
      return Gauss(px, ex) * Gauss(py, ey);
    }
    if (name == "mitchell") return Mitchell1D(px * (1 / rx)) * Mitchell1D(py * (1 / ry));
    std::fprintf(stderr, "pbrt_film_replay: unknown filter %s\n", name.c_str());
    std::exit(2);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: pbrt_film_replay DUMP.bin OUT.pfm FILTER [name=value...]\n");
    return 2;
  }
  Filter f;
  f.name = argv[3];
  if (f.name != "box") f.rx = f.ry = 2.f;
  float scale = 1, maxLum = std::numeric_limits<float>::infinity(), splatScale = 1;
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    const size_t eq = a.find('=');
    const std::string k = a.substr(0, eq);
    const float v = std::strtof(a.c_str() + eq + 1, nullptr);
    if (k == "xwidth") f.rx = v;
    else if (k == "ywidth") f.ry = v;
    else if (k == "alpha") f.alpha = v;
    else if (k == "B") f.B = v;
    else if (k == "C") f.C = v;
    else if (k == "scale") scale = v;
    else if (k == "maxsampleluminance") maxLum = v;
    else if (k == "splatscale") splatScale = v;
    else {
      std::fprintf(stderr, "pbrt_film_replay: unknown %s\n", k.c_str());
      return 2;
    }
  }
  std::ifstream in(argv[1], std::ios::binary);
  std::vector<char> d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (d.size() < 48 || std::memcmp(d.data(), "PBRTSMP", 8) != 0) {
    std::fprintf(stderr, "pbrt_film_replay: %s: not a binary dump\n", argv[1]);
    return 1;
  }
  int32_t res[2];
  float crop[4];
  uint32_t hb;
  std::memcpy(&hb, &d[12], 4);
  std::memcpy(res, &d[16], 8);
  std::memcpy(crop, &d[24], 16);
  // Section 3: croppedPixelBounds, and the 16 x 16 filter table at bin centres.
  const int x0 = int(std::ceil(res[0] * crop[0])), x1 = int(std::ceil(res[0] * crop[1]));
  const int y0 = int(std::ceil(res[1] * crop[2])), y1 = int(std::ceil(res[1] * crop[3]));
  const int W = x1 - x0, H = y1 - y0;
  float table[16 * 16];
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) table[y * 16 + x] = f.Eval((x + 0.5f) * f.rx / 16, (y + 0.5f) * f.ry / 16);
  const float invRx = 1 / f.rx, invRy = 1 / f.ry;
  struct Px {
    float xyz[3] = {0, 0, 0}, w = 0, splat[3] = {0, 0, 0};
  };
  std::vector<Px> film(size_t(W) * H);
  size_t pos = hb;
  while (pos + 8 <= d.size()) {
    uint32_t kind, n;
    std::memcpy(&kind, &d[pos], 4);
    std::memcpy(&n, &d[pos + 4], 4);
    pos += 8;
    std::vector<Rec> recs(n);
    std::memcpy(recs.data(), &d[pos], size_t(n) * 24);
    pos += size_t(n) * 24;
    if (kind == 1) {
      // Sections 6-7: one FilmTile: float sums per pixel, then RGB -> XYZ into the film.
      struct TP {
        float c[3] = {0, 0, 0}, w = 0;
      };
      std::map<std::pair<int, int>, TP> tile;
      for (const Rec& s : recs) {
        float L[3] = {s.r, s.g, s.b};
        if (Luminance(L) > maxLum) {
          const float k = maxLum / Luminance(L);
          for (float& c : L) c *= k;
        }
        const float dx = s.x - 0.5f, dy = s.y - 0.5f;
        const int px0 = std::max(int(std::ceil(dx - f.rx)), x0), px1 = std::min(int(std::floor(dx + f.rx)) + 1, x1);
        const int py0 = std::max(int(std::ceil(dy - f.ry)), y0), py1 = std::min(int(std::floor(dy + f.ry)) + 1, y1);
        for (int y = py0; y < py1; ++y) {
          const int iy = std::min(int(std::floor(std::abs((y - dy) * invRy * 16))), 15);
          for (int x = px0; x < px1; ++x) {
            const int ix = std::min(int(std::floor(std::abs((x - dx) * invRx * 16))), 15);
            const float fw = table[iy * 16 + ix];
            TP& t = tile[{y, x}];
            for (int c = 0; c < 3; ++c) t.c[c] += L[c] * s.w * fw;
            t.w += fw;
          }
        }
      }
      for (const auto& kv : tile) {
        float xyz[3];
        ToXYZ(kv.second.c, xyz);
        Px& p = film[size_t(kv.first.first - y0) * W + (kv.first.second - x0)];
        for (int c = 0; c < 3; ++c) p.xyz[c] += xyz[c];
        p.w += kv.second.w;
      }
    } else {
      // Section 8: Film::AddSplat.
      for (const Rec& s : recs) {
        float v[3] = {s.r, s.g, s.b};
        const float y = Luminance(v);
        if (std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2]) || y < 0 || std::isinf(y)) continue;
        const int px = int(std::floor(s.x)), py = int(std::floor(s.y));
        if (px < x0 || px >= x1 || py < y0 || py >= y1) continue;
        if (y > maxLum) {
          const float k = maxLum / y;
          for (float& c : v) c *= k;
        }
        float xyz[3];
        ToXYZ(v, xyz);
        Px& p = film[size_t(py - y0) * W + (px - x0)];
        for (int c = 0; c < 3; ++c) p.splat[c] += xyz[c];
      }
    }
  }
  // Section 9: WriteImage, and the PFM (rows bottom to top).
  std::vector<float> rgb(size_t(W) * H * 3);
  for (size_t i = 0; i < film.size(); ++i) {
    float* o = &rgb[3 * i];
    ToRGB(film[i].xyz, o);
    if (film[i].w != 0) {
      const float inv = 1.f / film[i].w;
      for (int c = 0; c < 3; ++c) o[c] = std::max(0.f, o[c] * inv);
    }
    float s[3];
    ToRGB(film[i].splat, s);
    for (int c = 0; c < 3; ++c) o[c] = (o[c] + splatScale * s[c]) * scale;
  }
  FILE* out = std::fopen(argv[2], "wb");
  if (!out) return 1;
  std::fprintf(out, "PF\n%d %d\n-1.000000\n", W, H);
  for (int y = H - 1; y >= 0; --y) std::fwrite(&rgb[size_t(y) * W * 3], 4, size_t(W) * 3, out);
  return std::fclose(out) == 0 ? 0 : 1;
}
