#include "pipeline/sample_select.h"

#include <cmath>
#include <string>

#include "base/errors.h"

namespace pbrtfilm {

SampleSelector::SampleSelector(std::unique_ptr<SampleSource> inner, const SelectOptions& o)
    : inner_(std::move(inner)), o_(o) {
  // K >= N: the K-spp image is the dump's own. (A pixel may hold a few more
  // than N camera samples: a pFilm of x + u with u just below 1 rounds to
  // x + 1 in float and lands in the next pixel; they are kept too.)
  if (o_.oneInput && o_.dumpSpp && o_.sppLimit >= o_.dumpSpp) o_.sppLimit = 0, keepAll_ = true;
  counter_.assign(size_t(std::max<int64_t>(0, o_.pixels.Area())), 0);
}

double SampleSelector::SplatScaleFactor() const {
  if (o_.sppLimit == 0 || o_.dumpSpp == 0 || o_.sppLimit >= o_.dumpSpp) return 1.0;
  return double(o_.dumpSpp) / double(o_.sppLimit);
}

namespace {

// Removes the records whose keep[i] is 0 from `v` (order kept); pos[i] is
// record i's new index (pos[n] the new size).
void Compact(RecordVector& v, const std::vector<uint8_t>& keep, std::vector<uint32_t>& pos) {
  const size_t n = v.size();
  pos.resize(n + 1);
  size_t j = 0;
  for (size_t i = 0; i < n; ++i) {
    pos[i] = uint32_t(j);
    if (keep[i]) v[j++] = v[i];
  }
  pos[n] = uint32_t(j);
  v.resize(j);
}

// A span of `kind` split into the runs of records kept (new indices, each
// run's own offset), so that SampleChunk::Where still names each record.
void SplitSpan(const RecordSpan& sp, const std::vector<uint8_t>& keep, const std::vector<uint32_t>& pos,
               std::vector<RecordSpan>& out) {
  size_t i = sp.first;
  const size_t end = std::min(sp.first + sp.count, keep.size());
  while (i < end) {
    if (!keep[i]) {
      ++i;
      continue;
    }
    size_t e = i;
    while (e < end && keep[e]) ++e;
    RecordSpan s = sp;
    s.first = pos[i];
    s.count = e - i;
    s.offset = sp.offset + (sp.json ? uint64_t(i - sp.first) : uint64_t(i - sp.first) * sizeof(Record));
    out.push_back(s);
    i = e;
  }
}

}  // namespace

bool SampleSelector::Next(SampleChunk& chunk) {
  if (!inner_->Next(chunk)) return false;
  // The selection reads every record's pFilm: compressed blocks the reader
  // left for the workers are decoded here first (on this thread).
  DecodeBlocks(chunk);
  const size_t n = chunk.samples.size();
  const uint32_t K = o_.sppLimit;
  const Bounds2i& px = o_.pixels;
  const int w = px.Width();
  if (o_.halves) chunk.half.assign(n, 0);
  keep_.assign(n, 1);
  size_t dropped = 0;
  for (size_t i = 0; i < n; ++i) {
    const Record& r = chunk.samples[i];
    const float fx = std::floor(r.px), fy = std::floor(r.py);
    // (the comparisons are false for NaN)
    if (!(fx >= float(px.pMin.x) && fx < float(px.pMax.x) && fy >= float(px.pMin.y) && fy < float(px.pMax.y))) {
      ++stats_.unindexed;
      continue;
    }
    uint32_t& c = counter_[size_t(int(fy) - px.pMin.y) * size_t(w) + size_t(int(fx) - px.pMin.x)];
    const uint32_t index = c;
    if (c != UINT32_MAX) ++c;
    if (index + 1 > stats_.maxIndex) stats_.maxIndex = index + 1;
    if (K && index >= K) {
      keep_[i] = 0;
      ++dropped;
      continue;
    }
    if (o_.halves) chunk.half[i] = uint8_t(index & 1);
  }
  std::vector<uint32_t> samplePos, splatPos;
  std::vector<uint8_t> splatKeep;
  size_t splatsDropped = 0;
  if (K && !chunk.splats.empty()) {
    const size_t ns = chunk.splats.size();
    if (o_.dumpSpp == 0)
      throw UsageError("--spp: " + inner_->Name() +
                       " has splats, and a K-spp image keeps a K/N share of them, N its samples per pixel, which "
                       "it does not record (give --pbrt-scene SCENE, or annotate the dump)");
    splatKeep.assign(ns, 1);
    if (K < o_.dumpSpp) {
      // splatRemainder_ = (j K) mod N: floor((j + 1) K / N) > floor(j K / N) iff it wraps
      const uint64_t N = o_.dumpSpp;
      for (size_t i = 0; i < ns; ++i) {
        const bool kept = splatRemainder_ + K >= N;
        splatRemainder_ = kept ? splatRemainder_ + K - N : splatRemainder_ + K;
        if (!kept) {
          splatKeep[i] = 0;
          ++splatsDropped;
        }
      }
    }
  }
  if (K) {  // the kept records' stream indices, for messages and counts
    chunk.sampleIndex.resize(n);
    for (size_t i = 0; i < n; ++i) chunk.sampleIndex[i] = seenSamples_ + i;
    chunk.splatIndex.resize(chunk.splats.size());
    for (size_t i = 0; i < chunk.splats.size(); ++i) chunk.splatIndex[i] = seenSplats_ + i;
    seenSamples_ += n;
    seenSplats_ += chunk.splats.size();
  }
  if (dropped) {
    size_t m = 0;
    for (size_t i = 0; i < n; ++i)
      if (keep_[i]) chunk.sampleIndex[m++] = chunk.sampleIndex[i];
    chunk.sampleIndex.resize(m);
    Compact(chunk.samples, keep_, samplePos);
    if (o_.halves) {
      size_t j = 0;
      for (size_t i = 0; i < n; ++i)
        if (keep_[i]) chunk.half[j++] = chunk.half[i];
      chunk.half.resize(j);
    }
  }
  if (splatsDropped) {
    size_t m = 0;
    for (size_t i = 0; i < splatKeep.size(); ++i)
      if (splatKeep[i]) chunk.splatIndex[m++] = chunk.splatIndex[i];
    chunk.splatIndex.resize(m);
    Compact(chunk.splats, splatKeep, splatPos);
  }
  if (dropped || splatsDropped) {
    spans_.clear();
    for (const RecordSpan& sp : chunk.spans) {
      if (sp.kind == 1 && dropped)
        SplitSpan(sp, keep_, samplePos, spans_);
      else if (sp.kind == 2 && splatsDropped)
        SplitSpan(sp, splatKeep, splatPos, spans_);
      else
        spans_.push_back(sp);
    }
    chunk.spans.swap(spans_);
  }
  stats_.samplesLeftOut += dropped;
  stats_.splatsLeftOut += splatsDropped;
  keptSplats_ += chunk.splats.size();
  return true;
}

ErrorEstimate EstimateError(const Image& full, const Image& h0, const Image& h1, const std::vector<float>& w0,
                            const std::vector<float>& w1) {
  ErrorEstimate e;
  const size_t px = size_t(full.dataWindow.Area());
  if (h0.rgb.size() != px * 3 || h1.rgb.size() != px * 3) {
    e.unavailable = "the half buffers do not cover the image";
    return e;
  }
  const bool weighted = w0.size() == px && w1.size() == px;
  double sum = 0, rel = 0;
  for (size_t p = 0; p < px; ++p) {
    double a = 0.5;
    if (weighted && (w0[p] == 0 || w1[p] == 0)) {  // no sample of one half reaches it
      ++e.pixelsHalfEmpty;
      continue;
    }
    if (weighted && w0[p] > 0 && w1[p] > 0) a = double(w0[p]) / (double(w0[p]) + double(w1[p]));
    for (int c = 0; c < 3; ++c) {
      const double v = full.rgb[p * 3 + size_t(c)], x = h0.rgb[p * 3 + size_t(c)], y = h1.rgb[p * 3 + size_t(c)];
      if (!std::isfinite(v) || !std::isfinite(x) || !std::isfinite(y)) {
        ++e.nonfinite;
        continue;
      }
      const double d = a * (1 - a) * (x - y) * (x - y);
      if (!std::isfinite(d)) {
        ++e.nonfinite;
        continue;
      }
      sum += d;
      rel += d / (v * v + 1e-2);
      ++e.values;
    }
  }
  if (e.values == 0) {
    e.unavailable = e.pixelsHalfEmpty ? "no pixel is reached by samples of both halves"
                                      : "no value finite in the image and both halves";
    return e;
  }
  e.have = true;
  e.mse = sum / double(e.values);
  e.rmse = std::sqrt(e.mse);
  e.relMse = rel / double(e.values);
  return e;
}

}  // namespace pbrtfilm
