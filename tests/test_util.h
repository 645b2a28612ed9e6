// Helpers for the tests: write dumps in both encodings, temp files, a brute
// force film (the obvious loop over every pixel, no tiles) to check against.
#pragma once
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "film/film.h"
#include "dump/samples.h"

namespace pbrtfilm::test {

inline std::string TempPath(const std::string& name) {
  static const std::string dir = [] {
    char tmpl[] = "/tmp/pbrtfilm-test-XXXXXX";
    const char* d = mkdtemp(tmpl);
    return std::string(d ? d : "/tmp");
  }();
  return dir + "/" + name;
}

struct Block {
  uint32_t kind;
  std::vector<Record> recs;
};

inline std::string BinaryHeader(const Header& h, uint32_t headerBytes = 48) {
  std::string s(48, '\0');
  std::memcpy(&s[0], "PBRTSMP\0", 8);
  std::memcpy(&s[8], &h.version, 4);
  std::memcpy(&s[12], &headerBytes, 4);
  std::memcpy(&s[16], &h.fullResolution.x, 4);
  std::memcpy(&s[20], &h.fullResolution.y, 4);
  std::memcpy(&s[24], h.cropWindow.data(), 16);
  uint32_t c = uint32_t(h.color);
  std::memcpy(&s[40], &c, 4);
  if (headerBytes > 48) s.resize(headerBytes, '\0');
  return s;
}

inline std::string BinaryBlock(uint32_t kind, const std::vector<Record>& recs) {
  std::string s(8 + recs.size() * sizeof(Record), '\0');
  uint32_t n = uint32_t(recs.size());
  std::memcpy(&s[0], &kind, 4);
  std::memcpy(&s[4], &n, 4);
  if (!recs.empty()) std::memcpy(&s[8], recs.data(), recs.size() * sizeof(Record));
  return s;
}

inline void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

// Samples in blocks of `blockSize`, then splats in one block.
inline std::string BinaryDump(const Header& h, const std::vector<Record>& samples,
                              const std::vector<Record>& splats = {}, size_t blockSize = 1000) {
  std::string s = BinaryHeader(h);
  for (size_t i = 0; i < samples.size(); i += blockSize) {
    std::vector<Record> b(samples.begin() + long(i), samples.begin() + long(std::min(samples.size(), i + blockSize)));
    s += BinaryBlock(1, b);
  }
  if (!splats.empty()) s += BinaryBlock(2, splats);
  return s;
}

inline std::string Num(float v) {
  std::ostringstream o;
  o.precision(9);
  o << v;
  return o.str();
}

inline std::string JsonDump(const Header& h, const std::vector<Record>& samples, const std::vector<Record>& splats = {}) {
  std::ostringstream o;
  o << "{\"format\": \"pbrt-samples\", \"version\": 1, \"resolution\": [" << h.fullResolution.x << ", "
    << h.fullResolution.y << "], \"crop_window\": [" << Num(h.cropWindow[0]) << ", " << Num(h.cropWindow[1]) << ", "
    << Num(h.cropWindow[2]) << ", " << Num(h.cropWindow[3]) << "], \"color\": \""
    << (h.color == ColorSpace::XYZ ? "xyz" : "rgb") << "\",\n \"samples\": [";
  for (size_t i = 0; i < samples.size(); ++i) {
    const Record& r = samples[i];
    o << (i ? ",\n" : "") << "{\"pFilm\": [" << Num(r.px) << ", " << Num(r.py) << "], \"L\": [" << Num(r.L[0]) << ", "
      << Num(r.L[1]) << ", " << Num(r.L[2]) << "], \"weight\": " << Num(r.weight) << "}";
  }
  o << "],\n \"splats\": [";
  for (size_t i = 0; i < splats.size(); ++i) {
    const Record& r = splats[i];
    o << (i ? ",\n" : "") << "{\"pFilm\": [" << Num(r.px) << ", " << Num(r.py) << "], \"L\": [" << Num(r.L[0]) << ", "
      << Num(r.L[1]) << ", " << Num(r.L[2]) << "], \"weight\": " << Num(r.weight) << "}";
  }
  o << "]}\n";
  return o.str();
}

// One record with grey L.
inline Record MakeRecord(float x, float y, float L = 1.f, float w = 1.f) {
  Record r;
  r.px = x;
  r.py = y;
  r.L[0] = r.L[1] = r.L[2] = L;
  r.weight = w;
  return r;
}

// Random samples over the sample bounds of a film (pixel + uniform offset, as pbrt).
inline std::vector<Record> RandomSamples(const Bounds2i& sb, size_t n, unsigned seed, float lmax = 4.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::uniform_int_distribution<int> px(sb.pMin.x, sb.pMax.x - 1), py(sb.pMin.y, sb.pMax.y - 1);
  std::vector<Record> v(n);
  for (auto& r : v) {
    r.px = float(px(rng)) + u(rng);
    r.py = float(py(rng)) + u(rng);
    for (float& c : r.L) c = lmax * u(rng);
    r.weight = 0.5f + u(rng);
  }
  return v;
}

// The obvious film: for every sample, every pixel of the crop, pbrt's
// support test and table index math written out directly. Sums in double,
// in sample order: the tiled pipeline must give the same bits.
struct BruteFilm {
  Bounds2i cpb;
  std::vector<double> sums;  // 4 per pixel, row-major
  BruteFilm(const FilmSettings& s, const std::vector<Record>& samples) {
    cpb = CroppedPixelBounds(s.header.fullResolution, s.crop);
    sums.assign(size_t(cpb.Area()) * 4, 0.0);
    FilterTable t = FilterTable::Make(s.filter, s.tableSize);
    const float rx = s.filter.radius.x, ry = s.filter.radius.y;
    for (const Record& r : samples) {
      const float dx = r.px - 0.5f, dy = r.py - 0.5f;
      for (int y = cpb.pMin.y; y < cpb.pMax.y; ++y)
        for (int x = cpb.pMin.x; x < cpb.pMax.x; ++x) {
          // closed support: ceil(d - r) <= x <= floor(d + r)
          if (x < int(std::ceil(dx - rx)) || x > int(std::floor(dx + rx))) continue;
          if (y < int(std::ceil(dy - ry)) || y > int(std::floor(dy + ry))) continue;
          // the table's float product; exact: the double filter at the double offset
          const double w = s.tableSize > 0 ? double(t.Weight(0, x, dx) * t.Weight(1, y, dy))
                                           : Evaluate1DExact(s.filter, 0, double(x) + 0.5 - double(r.px)) *
                                                 Evaluate1DExact(s.filter, 1, double(y) + 0.5 - double(r.py));
          double* p = &sums[(size_t(y - cpb.pMin.y) * size_t(cpb.Width()) + size_t(x - cpb.pMin.x)) * 4];
          for (int c = 0; c < 3; ++c) p[c] += double(r.L[c]) * double(r.weight) * w;
          p[3] += w;
        }
    }
  }
  const double* At(int x, int y) const {
    return &sums[(size_t(y - cpb.pMin.y) * size_t(cpb.Width()) + size_t(x - cpb.pMin.x)) * 4];
  }
};

}  // namespace pbrtfilm::test
