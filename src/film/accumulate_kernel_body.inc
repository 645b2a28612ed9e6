// The accumulate loop, included by accumulate_kernel_portable.cpp as namespace
// `portable` (the compiler's baseline ISA) and by accumulate_kernel_avx2.cpp as `avx2` with
// every function built for AVX2. PF_FN carries the function attributes and
// PF_AVX2 selects the few spots written with intrinsics. Both builds perform
// the same IEEE operations in the same order on every lane (no FMA), so they
// give the same bits.
//
// FilmTile::AddSample (pbrt-v3 film.h 121-161) for a list of records into one
// tile. Records are taken eight at a time: their footprints and 1D filter
// weights are computed across the eight records in vector lanes (one lane per
// record, one vector per footprint pixel), the x weights transposed to one
// vector per record, then each record's footprint rows are added four pixels
// at a time to the r, g, b and weight planes. Batches with a footprint taller
// than 16 or wider than PF_BATCH_LANES pixels (16 on AVX2; 4 on the portable
// build, where GCC lowers the wider batches through memory: slower than one
// record at a time) take the one-record-at-a-time path.

namespace PF_NS {

#define PBRTFILM_SIMD_FN PF_FN inline
#include "film/simd_ops.inc"
#undef PBRTFILM_SIMD_FN

PF_FN inline v4dv Cvt4(v4f a) {
#if PF_AVX2
  return (v4dv)_mm256_cvtps_pd((__m128)a);
#else
  return __builtin_convertvector(a, v4dv);
#endif
}

// a.tab[k] for k < 16: two permutes and a blend on AVX2, eight loads otherwise.
PF_FN inline v8f Lookup16(const Axis& a, v8i k) {
#if PF_AVX2
  const __m256 lo = _mm256_permutevar8x32_ps((__m256)a.lo, (__m256i)k);
  const __m256 hi = _mm256_permutevar8x32_ps((__m256)a.hi, (__m256i)k);
  const __m256i upper = _mm256_cmpgt_epi32((__m256i)k, _mm256_set1_epi32(7));
  return (v8f)_mm256_blendv_ps(lo, hi, _mm256_castsi256_ps(upper));
#else
  v8f v;
  for (int l = 0; l < 8; ++l) v[l] = a.tab[k[l]];
  return v;
#endif
}

// in[i] = lane vectors (one per footprint pixel, lanes = records);
// out[r] = the eight pixels of record r.
PF_FN inline void Transpose8(const v8f* in, float (*out)[16]) {
#define PF_LO(a, b) __builtin_shufflevector(a, b, 0, 8, 1, 9, 4, 12, 5, 13)
#define PF_HI(a, b) __builtin_shufflevector(a, b, 2, 10, 3, 11, 6, 14, 7, 15)
#define PF_S44(a, b) __builtin_shufflevector(a, b, 0, 1, 8, 9, 4, 5, 12, 13)
#define PF_SEE(a, b) __builtin_shufflevector(a, b, 2, 3, 10, 11, 6, 7, 14, 15)
#define PF_P20(a, b) __builtin_shufflevector(a, b, 0, 1, 2, 3, 8, 9, 10, 11)
#define PF_P31(a, b) __builtin_shufflevector(a, b, 4, 5, 6, 7, 12, 13, 14, 15)
  const v8f t0 = PF_LO(in[0], in[1]), t1 = PF_HI(in[0], in[1]);
  const v8f t2 = PF_LO(in[2], in[3]), t3 = PF_HI(in[2], in[3]);
  const v8f t4 = PF_LO(in[4], in[5]), t5 = PF_HI(in[4], in[5]);
  const v8f t6 = PF_LO(in[6], in[7]), t7 = PF_HI(in[6], in[7]);
  const v8f s0 = PF_S44(t0, t2), s1 = PF_SEE(t0, t2);
  const v8f s2 = PF_S44(t1, t3), s3 = PF_SEE(t1, t3);
  const v8f s4 = PF_S44(t4, t6), s5 = PF_SEE(t4, t6);
  const v8f s6 = PF_S44(t5, t7), s7 = PF_SEE(t5, t7);
  *reinterpret_cast<v8f*>(out[0]) = PF_P20(s0, s4);
  *reinterpret_cast<v8f*>(out[1]) = PF_P20(s1, s5);
  *reinterpret_cast<v8f*>(out[2]) = PF_P20(s2, s6);
  *reinterpret_cast<v8f*>(out[3]) = PF_P20(s3, s7);
  *reinterpret_cast<v8f*>(out[4]) = PF_P31(s0, s4);
  *reinterpret_cast<v8f*>(out[5]) = PF_P31(s1, s5);
  *reinterpret_cast<v8f*>(out[6]) = PF_P31(s2, s6);
  *reinterpret_cast<v8f*>(out[7]) = PF_P31(s3, s7);
#undef PF_LO
#undef PF_HI
#undef PF_S44
#undef PF_SEE
#undef PF_P20
#undef PF_P31
}

// The 1D factors at integer pixel coordinates p for discrete positions d
// (pbrt-v3 film.h 137-148, generalised to N bins), lane by lane:
//   w = tab[min(floor(|(float(p) - d) * inv * N|), N - 1)], 0 where !in.
PF_FN inline v8f LaneWeights(const Axis& a, const FilterParams& filter, int axis, v8i p, v8i in, v8f d) {
  v8f v;
  if (a.exact) {
    for (int l = 0; l < 8; ++l) v[l] = in[l] ? a.eval(filter, axis, float(p[l]) - d[l]) : 0.f;
    return v;
  }
  const v8f pf = __builtin_convertvector(p, v8f);
  const v8f f = (v8f)((v8u)((pf - d) * a.inv * a.bins) & 0x7fffffffu);  // |.|
  // f >= 0, so truncation is floor; the unsigned min also sends an overflowed
  // conversion (f >= 2^31, only where !in) to the last bin
  v8u k = (v8u)__builtin_convertvector(f, v8i);
  const v8u last = v8u{} + a.last;
  k = (v8u)Select((v8i)(k < last), (v8i)k, (v8i)last);
  if (a.small) {
    v = Lookup16(a, (v8i)k);
  } else {
    for (int l = 0; l < 8; ++l) v[l] = a.tab[k[l]];
  }
  return Keep(in, v);
}

// Everything one record adds, in the units of the planes.
struct RecordValues {
  double v0, v1, v2;  // L * weight, double (exact products of floats)
  float f0, f1, f2;   // L * weight, float (--precision float)
  double vy;          // luminance of L * weight (statistics)
};

template <int kMode>
PF_FN inline RecordValues Values(const Record& r, bool clamp, float maxLum, ColorSpace color) {
  float L[3] = {r.L[0], r.L[1], r.L[2]};
  if (clamp) {
    const float y = Luminance(L, color);
    if (y > maxLum) {
      const float s = maxLum / y;
      for (float& ch : L) ch *= s;
    }
  }
  RecordValues v;
  const double sw = double(r.weight);
  v.v0 = double(L[0]) * sw;
  v.v1 = double(L[1]) * sw;
  v.v2 = double(L[2]) * sw;
  v.f0 = L[0] * r.weight;
  v.f1 = L[1] * r.weight;
  v.f2 = L[2] * r.weight;
  v.vy = kMode == 1 ? Luminance(v.v0, v.v1, v.v2, color) : 0.0;
  return v;
}

// Adds four pixels of one footprint row: wf the four float table entries.
template <int kLobes, int kMode>
PF_FN inline void AddGroup(double* p, size_t ps, v4f wf, const RecordValues& v, int lanesIn) {
  const v4dv w = Cvt4(wf);
  v4d* pr = reinterpret_cast<v4d*>(p + kPlaneR * ps);
  v4d* pg = reinterpret_cast<v4d*>(p + kPlaneG * ps);
  v4d* pb = reinterpret_cast<v4d*>(p + kPlaneB * ps);
  v4d* pw = reinterpret_cast<v4d*>(p + kPlaneWeight * ps);
  if (kMode == 2) {
    // Every value here is a float, so the double <-> float conversions are
    // exact. A float L * weight can overflow to inf: the lanes past the
    // footprint (a group's padding) add +0 rather than 0 * inf = NaN to
    // pixels the record does not reach.
    typedef int v4i __attribute__((vector_size(16)));
    const v4i in = v4i{0, 1, 2, 3} < lanesIn;
    *pr = Cvt4(__builtin_convertvector(*pr, v4f) + (v4f)((v4i)(v.f0 * wf) & in));
    *pg = Cvt4(__builtin_convertvector(*pg, v4f) + (v4f)((v4i)(v.f1 * wf) & in));
    *pb = Cvt4(__builtin_convertvector(*pb, v4f) + (v4f)((v4i)(v.f2 * wf) & in));
    *pw = Cvt4(__builtin_convertvector(*pw, v4f) + wf);
  } else {
    *pr += v.v0 * w;
    *pg += v.v1 * w;
    *pb += v.v2 * w;
    *pw += w;
  }
  if (kLobes > 0) {
    typedef long long v4l __attribute__((vector_size(32)));
    const v4dv zero = {0, 0, 0, 0};
    const v4dv wp = (v4dv)((v4l)w & (w > zero));  // the positive part of the filter (w > 0 ? w : +0)
    *reinterpret_cast<v4d*>(p + kPlanePositiveWeight * ps) += wp;
    if (kLobes == kLobePlanesPositive) {
      *reinterpret_cast<v4d*>(p + kPlanePositiveR * ps) += v.v0 * wp;
      *reinterpret_cast<v4d*>(p + kPlanePositiveG * ps) += v.v1 * wp;
      *reinterpret_cast<v4d*>(p + kPlanePositiveB * ps) += v.v2 * wp;
    }
  }
  if (kMode == 1) {
    double* st = p + StatsPlane(kLobes) * ps;
    const v4dv w2 = w * w;
    v4dv count;  // 1 for the lanes inside the footprint
    for (int l = 0; l < 4; ++l) count[l] = l < lanesIn ? 1.0 : 0.0;
    *reinterpret_cast<v4d*>(st + kStatCount * ps) += count;
    *reinterpret_cast<v4d*>(st + kStatW2 * ps) += w2;
    *reinterpret_cast<v4d*>(st + kStatW2Y * ps) += w2 * v.vy;
    *reinterpret_cast<v4d*>(st + kStatW2YY * ps) += w2 * (v.vy * v.vy);
  }
}

// One record's footprint, kG groups of four pixels per row: wx its x
// weights (kG * 4 lanes, zero past nx), wy[j * wyStride] its y weights.
template <int kG, int kLobes, int kMode>
PF_FN inline void AddRows(double* row, size_t ps, const float* wx, const float* wy, int wyStride, int nx, int ny,
                          const RecordValues& v) {
  v4f wxg[kG];
  for (int g = 0; g < kG; ++g) wxg[g] = *reinterpret_cast<const v4f*>(wx + 4 * g);
  for (int j = 0; j < ny; ++j, row += kTileRowStride) {
    const float fy = wy[j * wyStride];
    for (int g = 0; g < kG; ++g)
      AddGroup<kLobes, kMode>(row + 4 * g, ps, wxg[g] * fy, v, nx - 4 * g);  // the pbrt table entries, float products
  }
}

// The same for any number of groups (footprints wider than 16 pixels).
template <int kLobes, int kMode>
PF_FN inline void AddRowsAny(double* row, size_t ps, const float* wx, const float* wy, int nx, int ny,
                             const RecordValues& v) {
  const int groups = (nx + 3) >> 2;
  for (int j = 0; j < ny; ++j, row += kTileRowStride) {
    const float fy = wy[j];
    for (int g = 0; g < groups; ++g)
      AddGroup<kLobes, kMode>(row + 4 * g, ps, *reinterpret_cast<const v4f*>(wx + 4 * g) * fy, v, nx - 4 * g);
  }
}

struct Consts {
  Axis ax, ay;
  FilterParams filter;
  Bounds2i tb;
  bool clamp;
  float maxLum;
  ColorSpace color;
  double* pixels;
};

// One record on its own, footprint of any size (clipped to the tile).
template <int kLobes, int kMode>
PF_FN inline void AddOne(const Consts& c, size_t ps, const Record& r) {
  alignas(32) float wx[kMaxLanes], wy[kMaxLanes];
  const float dx = DiscretePosition(r.px), dy = DiscretePosition(r.py);  // for the weights
  const PixelSpan f = ClippedFootprint(r.px, r.py, Point2f{c.ax.radius, c.ay.radius}, c.tb);
  const int x0 = f.x0, x1 = f.x1, y0 = f.y0, y1 = f.y1;
  if (x0 >= x1 || y0 >= y1) return;
  const v8i iota = {0, 1, 2, 3, 4, 5, 6, 7};
  const int nx = x1 - x0, ny = y1 - y0;
  for (int g = 0; g < nx; g += 8)
    *reinterpret_cast<v8f*>(wx + g) =
        LaneWeights(c.ax, c.filter, 0, iota + (x0 + g), (iota + g) < nx, v8f{} + dx);
  for (int g = 0; g < ny; g += 8)
    *reinterpret_cast<v8f*>(wy + g) =
        LaneWeights(c.ay, c.filter, 1, iota + (y0 + g), (iota + g) < ny, v8f{} + dy);
  const RecordValues v = Values<kMode>(r, c.clamp, c.maxLum, c.color);
  double* row = c.pixels + (y0 - c.tb.pMin.y) * kTileRowStride + (x0 - c.tb.pMin.x);
  AddRowsAny<kLobes, kMode>(row, ps, wx, wy, nx, ny, v);
}

// The records of the batch starting at b of n (m of them; the last one
// repeated to fill eight lanes): base[idx[b + l]], or base[b + l] without a
// list. With a list, the records of the batch after next are prefetched:
// a cache hit in an ordered dump, but a list forced onto a scattered dump
// jumps anywhere in the chunk (bench/NOTES.md, "The index-list prefetch").
PF_FN inline void BatchRecords(const Record* base, const uint32_t* idx, size_t b, size_t n, int m,
                               const Record** R) {
  for (int l = 0; l < 8; ++l) {
    const size_t k = b + size_t(l < m ? l : m - 1);
    R[l] = base + (idx ? idx[k] : k);
  }
  if (idx && b + 24 <= n)
    for (int l = 0; l < 8; ++l) __builtin_prefetch(base + idx[b + 16 + size_t(l)]);
}

// A pixel's four sums kept in registers over a run of records on it.
struct PixelRun {
  double* p = nullptr;  // the pixel's r plane; null when no run is open
  size_t ps = 0;        // plane stride
  double a0 = 0, a1 = 0, a2 = 0, a3 = 0;  // r, g, b, weight
};

PF_FN inline void CloseRun(PixelRun& r) {
  if (!r.p) return;
  r.p[kPlaneR * r.ps] = r.a0;
  r.p[kPlaneG * r.ps] = r.a1;
  r.p[kPlaneB * r.ps] = r.a2;
  r.p[kPlaneWeight * r.ps] = r.a3;
  r.p = nullptr;
}

// double(L) * double(weight) of eight records (exact products, as Values
// without the luminance clamp), lane by lane.
PF_FN inline void LaneProducts(const Record* const* R, double* v0, double* v1, double* v2) {
  v8f l0, l1, l2, w;
  for (int l = 0; l < 8; ++l) {
    l0[l] = R[l]->L[0];
    l1[l] = R[l]->L[1];
    l2[l] = R[l]->L[2];
    w[l] = R[l]->weight;
  }
#define PF_LO4(v) __builtin_convertvector(__builtin_shufflevector(v, v, 0, 1, 2, 3), v4dv)
#define PF_HI4(v) __builtin_convertvector(__builtin_shufflevector(v, v, 4, 5, 6, 7), v4dv)
  const v4dv wl = PF_LO4(w), wh = PF_HI4(w);
  *reinterpret_cast<v4dv*>(v0) = PF_LO4(l0) * wl;
  *reinterpret_cast<v4dv*>(v0 + 4) = PF_HI4(l0) * wh;
  *reinterpret_cast<v4dv*>(v1) = PF_LO4(l1) * wl;
  *reinterpret_cast<v4dv*>(v1 + 4) = PF_HI4(l1) * wh;
  *reinterpret_cast<v4dv*>(v2) = PF_LO4(l2) * wl;
  *reinterpret_cast<v4dv*>(v2 + 4) = PF_HI4(l2) * wh;
#undef PF_LO4
#undef PF_HI4
}

// Unit weights (box filter through its table): every footprint pixel adds
// L * weight and 1, the same values the general path computes (w = 1.0).
// A box footprint is one pixel unless the sample sits on a pixel edge; a run
// of records on the same single pixel (the samples of one pixel in an
// ordered dump) is summed in registers, in the same order, and stored once.
// Footprints and L * weight are computed for eight records at a time in
// vector lanes (FootprintAxisV, and the operations of Values lane by lane).
PF_FN inline void AddUnitWeights(const Consts& c, size_t ps, const Record* base, const uint32_t* idx, size_t n) {
  const float rx = c.ax.radius, ry = c.ay.radius;
  const v8i tbx0 = v8i{} + c.tb.pMin.x, tbx1 = v8i{} + c.tb.pMax.x;
  const v8i tby0 = v8i{} + c.tb.pMin.y, tby1 = v8i{} + c.tb.pMax.y;
  alignas(32) int bx0[8], bx1[8], by0[8], by1[8];
  alignas(32) double v0[8], v1[8], v2[8];
  PixelRun run;
  run.ps = ps;
  const Record* R[8];
  for (size_t b = 0; b < n; b += 8) {
    const int m = int(std::min<size_t>(8, n - b));
    BatchRecords(base, idx, b, n, m, R);
    v8f px, py;
    for (int l = 0; l < 8; ++l) {
      px[l] = R[l]->px;
      py[l] = R[l]->py;
    }
    const v8f dx = DiscretePositionV(px), dy = DiscretePositionV(py);
    FootprintAxisV(dx, rx, tbx0, tbx1, *reinterpret_cast<v8i*>(bx0), *reinterpret_cast<v8i*>(bx1));
    FootprintAxisV(dy, ry, tby0, tby1, *reinterpret_cast<v8i*>(by0), *reinterpret_cast<v8i*>(by1));
    if (c.clamp) {
      for (int l = 0; l < m; ++l) {
        const RecordValues v = Values<0>(*R[l], c.clamp, c.maxLum, c.color);
        v0[l] = v.v0, v1[l] = v.v1, v2[l] = v.v2;
      }
    } else {
      LaneProducts(R, v0, v1, v2);
    }
    for (int l = 0; l < m; ++l) {
      const int x0 = bx0[l], x1 = bx1[l], y0 = by0[l], y1 = by1[l];
      if (x0 >= x1 || y0 >= y1) continue;  // outside the tile: adds nothing
      double* row = c.pixels + (y0 - c.tb.pMin.y) * kTileRowStride + (x0 - c.tb.pMin.x);
      if (x1 - x0 == 1 && y1 - y0 == 1) {
        if (row != run.p) {
          CloseRun(run);
          run.p = row;
          run.a0 = row[kPlaneR * ps], run.a1 = row[kPlaneG * ps], run.a2 = row[kPlaneB * ps],
          run.a3 = row[kPlaneWeight * ps];
        }
        run.a0 += v0[l];
        run.a1 += v1[l];
        run.a2 += v2[l];
        run.a3 += 1.0;
        continue;
      }
      CloseRun(run);  // on a pixel edge: every pixel of the footprint, after the open run is stored
      for (int j = y0; j < y1; ++j, row += kTileRowStride)
        for (int i = 0; i < x1 - x0; ++i) {
          double* p = row + i;
          p[kPlaneR * ps] += v0[l];
          p[kPlaneG * ps] += v1[l];
          p[kPlaneB * ps] += v2[l];
          p[kPlaneWeight * ps] += 1.0;
        }
    }
  }
  CloseRun(run);
}

// kPlane: the plane stride as a constant (kTilePlane, every film of 64 rows
// or more), or 0 to take it from the job (shorter films).
PF_FN inline Consts MakeConsts(const TileJob& job) {
  Consts c;
  c.ax = MakeAxis(*job.table, 0);
  c.ay = MakeAxis(*job.table, 1);
  c.filter = job.table->filter;
  c.tb = job.tile;
  c.clamp = job.clampLuminance;
  c.maxLum = job.maxSampleLuminance;
  c.color = job.color;
  c.pixels = job.pixels;
  return c;
}

// The unit-weight path as an entry of its own (DispatchModes chooses it), so
// that the general loop's code does not depend on it (bench/NOTES.md, "The
// unit-weight path as its own entry").
template <size_t kPlane>
PF_ENTRY void AddUnitWeightsEntry(const TileJob& job, const Record* base, const uint32_t* idx, size_t n) {
  const Consts c = MakeConsts(job);
  AddUnitWeights(c, kPlane ? kPlane : job.planeStride, base, idx, n);
}

template <int kLobes, int kMode, size_t kPlane>
PF_FN inline void AddSamplesBody(const TileJob& job, const Record* base, const uint32_t* idx, size_t n) {
  const Consts c = MakeConsts(job);
  const size_t ps = kPlane ? kPlane : job.planeStride;  // doubles from one plane of the tile to the next
  const float rx = c.ax.radius, ry = c.ay.radius;
  const v8i tbx0 = v8i{} + c.tb.pMin.x, tbx1 = v8i{} + c.tb.pMax.x;
  const v8i tby0 = v8i{} + c.tb.pMin.y, tby1 = v8i{} + c.tb.pMax.y;
  alignas(32) v8f wxT[16], wyT[16];  // [pixel of the footprint] x [record]
  alignas(32) float wxr[8][16];      // [record] x [pixel]
  alignas(32) int bx0[8], by0[8], bnx[8], bny[8];
  const Record* R[8];
  for (size_t b = 0; b < n; b += 8) {
    const int m = int(std::min<size_t>(8, n - b));
    BatchRecords(base, idx, b, n, m, R);
    v8f px, py;
    for (int l = 0; l < 8; ++l) px[l] = R[l]->px, py[l] = R[l]->py;
    // the footprints clipped to the tile, and the weights, from the discrete positions (footprint.h)
    const v8f dx = DiscretePositionV(px), dy = DiscretePositionV(py);
    v8i x0, x1, y0, y1;
    FootprintAxisV(dx, rx, tbx0, tbx1, x0, x1);
    FootprintAxisV(dy, ry, tby0, tby1, y0, y1);
    const v8i nx = x1 - x0, ny = y1 - y0;
    *reinterpret_cast<v8i*>(bx0) = x0;
    *reinterpret_cast<v8i*>(by0) = y0;
    *reinterpret_cast<v8i*>(bnx) = nx;
    *reinterpret_cast<v8i*>(bny) = ny;
    int kx = 0, ky = 0;
    for (int l = 0; l < m; ++l) {
      kx = std::max(kx, bnx[l]);
      ky = std::max(ky, bny[l]);
    }
    if (kx > PF_BATCH_LANES || ky > 16) {
      for (int l = 0; l < m; ++l) AddOne<kLobes, kMode>(c, ps, *R[l]);
      continue;
    }
    if (kx <= 0 || ky <= 0) continue;
    for (int i = 0; i < kx; ++i) wxT[i] = LaneWeights(c.ax, c.filter, 0, x0 + i, nx > i, dx);
    const int kx8 = kx > 8 ? 16 : 8;
    for (int i = kx; i < kx8; ++i) wxT[i] = v8f{};
    Transpose8(wxT, wxr);
    if (kx8 > 8) Transpose8(wxT + 8, reinterpret_cast<float(*)[16]>(&wxr[0][8]));
    for (int j = 0; j < ky; ++j) wyT[j] = LaneWeights(c.ay, c.filter, 1, y0 + j, ny > j, dy);
    const float* wy0 = reinterpret_cast<const float*>(wyT);
    for (int l = 0; l < m; ++l) {
      const int rnx = bnx[l], rny = bny[l];
      if (rnx <= 0 || rny <= 0) continue;
      const RecordValues v = Values<kMode>(*R[l], c.clamp, c.maxLum, c.color);
      double* row = c.pixels + (by0[l] - c.tb.pMin.y) * kTileRowStride + (bx0[l] - c.tb.pMin.x);
      switch ((rnx + 3) >> 2) {
        case 1: AddRows<1, kLobes, kMode>(row, ps, wxr[l], wy0 + l, 8, rnx, rny, v); break;
        case 2: AddRows<2, kLobes, kMode>(row, ps, wxr[l], wy0 + l, 8, rnx, rny, v); break;
        case 3: AddRows<3, kLobes, kMode>(row, ps, wxr[l], wy0 + l, 8, rnx, rny, v); break;
        default: AddRows<4, kLobes, kMode>(row, ps, wxr[l], wy0 + l, 8, rnx, rny, v); break;
      }
    }
  }
}

// Exact evaluation, table size and the luminance clamp are run-time
// branches (taken the same way for a whole job); the plane sets are
// template parameters.
template <int kStats, size_t kPlane>
PF_FN inline void DispatchLobes(const TileJob& job, const Record* base, const uint32_t* idx, size_t n) {
  if (job.lobePlanes == 0) return AddSamplesBody<0, kStats, kPlane>(job, base, idx, n);
  if (job.lobePlanes == kLobePlanesWeight) return AddSamplesBody<kLobePlanesWeight, kStats, kPlane>(job, base, idx, n);
  AddSamplesBody<kLobePlanesPositive, kStats, kPlane>(job, base, idx, n);
}

template <size_t kPlane>
PF_ENTRY void DispatchModes(const TileJob& job, const Record* base, const uint32_t* idx, size_t n) {
  if (job.unitWeights && job.fastPaths && job.lobePlanes == 0 && !job.stats && !job.floatAccumulation)
    return AddUnitWeightsEntry<kPlane>(job, base, idx, n);
  if (job.floatAccumulation) return DispatchLobes<2, kPlane>(job, base, idx, n);
  if (job.stats) return DispatchLobes<1, kPlane>(job, base, idx, n);
  DispatchLobes<0, kPlane>(job, base, idx, n);
}

PF_ENTRY void AddSamples(const TileJob& job, const Record* base, const uint32_t* idx, size_t n) {
  // the plane stride folded into the addressing for every tall film
  if (job.planeStride == size_t(kTilePlane)) return DispatchModes<size_t(kTilePlane)>(job, base, idx, n);
  DispatchModes<0>(job, base, idx, n);
}

}  // namespace PF_NS
