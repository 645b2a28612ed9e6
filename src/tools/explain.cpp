#include "tools/explain.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sys/stat.h>
#include <queue>
#include <unordered_map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "image/develop.h"
#include "base/errors.h"
#include "film/film.h"
#include "filter/filter_table.h"
#include "filter/footprint.h"
#include "base/memory_budget.h"
#include "dump/compress.h"
#include "dump/validity.h"

namespace pbrtfilm {

std::string Contribution::Where() const {
  if (json) return file + ": " + (kind == 1 ? "samples[" : "splats[") + std::to_string(offset) + "]";
  return file + ":" + std::to_string(offset);
}

namespace {

void ToRGB(const double in[3], ColorSpace c, double out[3]) {
  if (c == ColorSpace::XYZ) {
    XYZToRGBExact(in, out);
  } else {
    for (int k = 0; k < 3; ++k) out[k] = in[k];
  }
}

// Per pixel being explained: the sums and two top-K heaps (smallest key on
// top), samples by |Y(L w f)| and splats by |splat scale Y(v)|: the samples'
// parts of the value are those keys divided by the final weight sum, the same
// factor for all, so each heap's order is final, and the two are merged at the end.
struct Target {
  Point2i p;
  double s[3] = {0, 0, 0}, w = 0, splat[3] = {0, 0, 0};
  uint64_t samples = 0, splats = 0;
  struct Entry {
    double key;
    Contribution c;
  };
  std::vector<Entry> heapS, heapP;
};

bool HeapLess(const Target::Entry& a, const Target::Entry& b) {
  if (a.key != b.key) return a.key > b.key;  // min-heap: larger key sinks
  return a.c.index < b.c.index;              // ties: keep the earlier record
}

}  // namespace

std::vector<PixelExplanation> Explain(const ExplainOptions& o) {
  std::vector<PixelExplanation> out;
  ExplainEach(o, [&](PixelExplanation&& e) { out.push_back(std::move(e)); });
  return out;
}

namespace {

// The pixels asked for, each inside the crop.
std::vector<Target> MakeTargets(const ExplainOptions& o, const Bounds2i& cpb) {
  std::vector<Target> targets;
  for (const Point2i& p : o.pixels) {
    if (!cpb.InsideExclusive(p))
      throw UsageError("--pixel " + std::to_string(p.x) + " " + std::to_string(p.y) + " is outside the crop's pixels x [" +
                       std::to_string(cpb.pMin.x) + ", " + std::to_string(cpb.pMax.x) + ") y [" +
                       std::to_string(cpb.pMin.y) + ", " + std::to_string(cpb.pMax.y) + ")");
    Target t;
    t.p = p;
    targets.push_back(t);
  }
  return targets;
}

// What the pass holds: per pixel two heaps of at most --top records each,
// and no more records than the inputs hold, each reaching at most its
// footprint's pixels (a record is at least 24 bytes, binary or JSON).
// The records: counted from the block headers of binary dumps (compressed
// blocks included); a JSON file holds at most a record per 24 bytes; a
// compressed stream or a pipe has no bound but --top's.
void CheckExplainMemory(const ExplainOptions& o, const std::vector<InputInfo>& inputs, size_t pixels, size_t chunkRecords) {
  const ReconstructOptions& f = o.rec;
  uint64_t longest = 0, records = 0;
  bool bounded = true;
  for (const InputInfo& in : inputs) longest = std::max<uint64_t>(longest, in.name.size());
  const DumpCounts counted = f.read.source ? DumpCounts{} : ScanCounts(f.read.inputs);
  if (counted.known) {
    records = counted.samples + counted.splats;
  } else {
    for (const std::string& path : f.read.inputs) {
      struct stat st {};
      unsigned char magic[6] = {0, 0, 0, 0, 0, 0};
      FILE* fp = path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) ? std::fopen(path.c_str(), "rb") : nullptr;
      const size_t got = fp ? std::fread(magic, 1, sizeof magic, fp) : 0;
      if (fp) std::fclose(fp);
      const StreamFormat* sf = StreamFormatOf(magic, got);
      const bool stream = sf && sf->decoded;
      if (got >= 4 && !stream)
        records += uint64_t(st.st_size) / sizeof(Record);
      else if (fp == nullptr || stream)
        bounded = false;
    }
  }
  const uint64_t entry = sizeof(Target::Entry) + (longest > 15 ? longest + 1 : 0);
  const uint64_t area = uint64_t(2 * std::ceil(f.film.filter.radius.x) + 2) * uint64_t(2 * std::ceil(f.film.filter.radius.y) + 2);
  uint64_t held = uint64_t(pixels) * 2 * uint64_t(o.top);
  if (bounded) held = std::min(held, records * area);
  MemoryEstimate me;
  me.baseline = CurrentRssBytes();
  me.Add("top records (" + std::to_string(pixels) + " pixels x --top " + std::to_string(o.top) + ")", held * entry);
  me.Add("pixels", uint64_t(pixels) * (sizeof(Target) + 64));
  me.Add("chunk", uint64_t(chunkRecords) * sizeof(Record) * 2);
  CheckMemory(me, "explain", "ask for fewer pixels (--pixel, --top-pixels) or a smaller --top");
}

// The one pass over the records: each target pixel's sums, as the film
// makes them, and its top records by the size of their part of the value.
class ExplainPass {
 public:
  ExplainPass(const ExplainOptions& o, ColorSpace color, const Bounds2i& cpb, std::vector<InputInfo> inputs,
              std::vector<Target> targets)
      : o_(o), f_(o.rec), color_(color), cpb_(cpb), inputs_(std::move(inputs)), targets_(std::move(targets)),
        table_(FilterTable::Make(f_.film.filter, f_.film.tableSize)),
        splatScale_(double(f_.develop.splatScale)), scale_(double(f_.develop.scale)) {
    for (size_t k = 0; k < targets_.size(); ++k) byPixel_[PixelKey(targets_[k].p.x, targets_[k].p.y)].push_back(k);
  }

  void Read(SampleSource& src) {
    SampleChunk ch;
    const RecordRules rules{cpb_, f_.film.filter.radius, color_, {f_.film.invalid, f_.film.negative}, false};
    RecordTally tally;
    while (src.Next(ch)) try {
      ch.firstSample = nSamples_;
      ch.firstSplat = nSplats_;
      VisitRecords(ch, rules, tally, [&](const Record& r, size_t i, int) { Sample(ch, r, i); },
                   [&](const Record& r, float* v, size_t i, int) { Splat(ch, r, v, i); });
      nSamples_ += ch.samples.size();
      nSplats_ += ch.splats.size();
    } catch (const PolicyError& e) {  // the file and where in it
      throw InputError(ch.Where(inputs_.at(ch.input).name, e.kind, e.indexInChunk) + ": " + e.what());
    }
  }

  // Each pixel's explanation, in the order asked for; its records are
  // handed over (the pass keeps none of them).
  void Finish(const std::function<void(PixelExplanation&&)>& each) {
    for (Target& t : targets_) each(Explanation(t));
  }

 private:
  static int64_t PixelKey(int x, int y) { return (int64_t(y) << 32) | int64_t(uint32_t(x)); }

  bool Wanted(const std::vector<Target::Entry>& heap, double key) const {
    return heap.size() < size_t(o_.top) || key > heap.front().key;
  }
  void Push(std::vector<Target::Entry>& heap, double key, Contribution&& c) const {
    if (heap.size() < size_t(o_.top)) {
      heap.push_back({key, std::move(c)});
      std::push_heap(heap.begin(), heap.end(), HeapLess);
    } else if (key > heap.front().key) {
      std::pop_heap(heap.begin(), heap.end(), HeapLess);
      heap.back() = {key, std::move(c)};
      std::push_heap(heap.begin(), heap.end(), HeapLess);
    }
  }
  void Locate(const SampleChunk& ch, uint32_t kind, size_t i, Contribution& c) const {
    c.file = inputs_[ch.input].name;
    for (const RecordSpan& sp : ch.spans)
      if (sp.kind == kind && i >= sp.first && i < sp.first + sp.count) {
        c.json = sp.json;
        c.offset = sp.json ? sp.offset + (i - sp.first) : sp.offset + (i - sp.first) * sizeof(Record);
      }
  }

  // The targets inside a record's footprint, in target order.
  void FindHits(const PixelSpan& fp) {
    hits_.clear();
    if (uint64_t(targets_.size()) <= uint64_t(fp.x1 - fp.x0) * uint64_t(fp.y1 - fp.y0)) {
      for (size_t k = 0; k < targets_.size(); ++k) {
        const Point2i q = targets_[k].p;
        if (q.x >= fp.x0 && q.x < fp.x1 && q.y >= fp.y0 && q.y < fp.y1) hits_.push_back(k);
      }
      return;
    }
    for (int y = fp.y0; y < fp.y1; ++y)
      for (int x = fp.x0; x < fp.x1; ++x) {
        auto it = byPixel_.find(PixelKey(x, y));
        if (it != byPixel_.end()) hits_.insert(hits_.end(), it->second.begin(), it->second.end());
      }
    std::sort(hits_.begin(), hits_.end());
  }

  void Sample(const SampleChunk& ch, const Record& r, size_t i) {
    const PixelSpan fp = SampleFootprint(r.px, r.py, f_.film.filter.radius, cpb_);
    if (fp.Empty()) return;
    FindHits(fp);
    for (size_t hk : hits_) {
      Target& t = targets_[hk];
      const float dx = DiscretePosition(r.px), dy = DiscretePosition(r.py);
      const double w = f_.film.tableSize > 0 ? double(table_.Weight(0, t.p.x, dx) * table_.Weight(1, t.p.y, dy))
                                             : Evaluate1DExact(f_.film.filter, 0, double(t.p.x) + 0.5 - double(r.px)) *
                                                   Evaluate1DExact(f_.film.filter, 1, double(t.p.y) + 0.5 - double(r.py));
      float L[3] = {r.L[0], r.L[1], r.L[2]};
      const float y = Luminance(L, color_);
      if (y > f_.film.maxSampleLuminance) {
        const float s = f_.film.maxSampleLuminance / y;
        for (float& c : L) c *= s;
      }
      double v[3];
      for (int k = 0; k < 3; ++k) {
        v[k] = double(L[k]) * double(r.weight) * w;
        t.s[k] += v[k];
      }
      t.w += w;
      ++t.samples;
      Contribution c;
      c.kind = 1;
      c.index = nSamples_ + i;
      c.rec = ch.samples[i];
      c.filterWeight = w;
      for (int k = 0; k < 3; ++k) c.value[k] = v[k];  // divided by the weight sum at the end
      const double key = std::abs(Luminance(v[0], v[1], v[2], color_));
      if (Wanted(t.heapS, key)) {
        Locate(ch, 1, i, c);
        Push(t.heapS, key, std::move(c));
      }
    }
  }

  void Splat(const SampleChunk& ch, const Record& r, float* v, size_t i) {
    const Point2i p{FloorToInt(r.px), FloorToInt(r.py)};
    auto it = byPixel_.find(PixelKey(p.x, p.y));
    if (it == byPixel_.end()) return;
    for (size_t hk : it->second) {
      Target& t = targets_[hk];
      const float y = Luminance(v, color_);
      if (y > f_.film.maxSampleLuminance) {
        const float s = f_.film.maxSampleLuminance / y;
        for (int k = 0; k < 3; ++k) v[k] *= s;
      }
      for (int k = 0; k < 3; ++k) t.splat[k] += double(v[k]);
      ++t.splats;
      Contribution c;
      c.kind = 2;
      c.index = nSplats_ + i;
      c.rec = r;
      c.filterWeight = 1;
      for (int k = 0; k < 3; ++k) c.value[k] = double(v[k]);
      const double key = std::abs(splatScale_ * Luminance(double(v[0]), double(v[1]), double(v[2]), color_));
      if (Wanted(t.heapP, key)) {
        Locate(ch, 2, i, c);
        Push(t.heapP, key, std::move(c));
      }
    }
  }

  // Develop as reconstruct does: max(0, S / W) (when W != 0), + splat scale * splats, * scale.
  void Develop(const double s[3], double w, const double sp[3], double out[3]) const {
    double rgb[3], srgb[3];
    ToRGB(s, color_, rgb);
    ToRGB(sp, color_, srgb);
    for (int k = 0; k < 3; ++k) {
      double v = rgb[k];
      if (w != 0) v = std::isnan(v / w) ? v / w : std::max(0.0, v / w);
      out[k] = (v + splatScale_ * srgb[k]) * scale_;
    }
  }

  // The two heaps in the units of the value (samples: / |W|), largest first, the top K.
  std::vector<Target::Entry> TopEntries(Target& t) const {
    const double norm = t.w != 0 ? std::abs(t.w) : 1.0;
    std::vector<Target::Entry> all;
    for (Target::Entry& en : t.heapS) all.push_back({en.key / norm, std::move(en.c)});
    for (Target::Entry& en : t.heapP) all.push_back({en.key, std::move(en.c)});
    std::sort(all.begin(), all.end(), [](const Target::Entry& a, const Target::Entry& b) {
      if (a.key != b.key) return a.key > b.key;
      return a.c.kind != b.c.kind ? a.c.kind < b.c.kind : a.c.index < b.c.index;
    });
    if (all.size() > size_t(o_.top)) all.resize(size_t(o_.top));
    std::vector<Target::Entry>().swap(t.heapS);  // this pixel's records are in `all` now
    std::vector<Target::Entry>().swap(t.heapP);
    return all;
  }

  PixelExplanation Explanation(Target& t) const {
    PixelExplanation e;
    e.pixel = t.p;
    e.samples = t.samples;
    e.splats = t.splats;
    e.weightSum = t.w;
    Develop(t.s, t.w, t.splat, e.value);
    double s[3] = {t.s[0], t.s[1], t.s[2]}, w = t.w, sp[3] = {t.splat[0], t.splat[1], t.splat[2]};
    const double valueY = Luminance(e.value[0], e.value[1], e.value[2], ColorSpace::RGB);
    uint64_t removedSamples = 0, removedSplats = 0;
    for (Target::Entry& en : TopEntries(t)) {
      Contribution& c = en.c;
      double raw[3] = {c.value[0], c.value[1], c.value[2]}, rgb[3];
      ToRGB(raw, color_, rgb);
      if (c.kind == 1) {
        for (int k = 0; k < 3; ++k) s[k] -= raw[k];
        w -= c.filterWeight;
        ++removedSamples;
        for (int k = 0; k < 3; ++k) c.value[k] = t.w != 0 ? rgb[k] / t.w * scale_ : 0.0;
      } else {
        for (int k = 0; k < 3; ++k) sp[k] -= raw[k];
        ++removedSplats;
        for (int k = 0; k < 3; ++k) c.value[k] = splatScale_ * rgb[k] * scale_;
      }
      c.share = valueY != 0 ? Luminance(c.value[0], c.value[1], c.value[2], ColorSpace::RGB) / valueY : 0.0;
      e.top.push_back(std::move(c));
    }
    // nothing left is exactly nothing (not the rounding residue of the subtraction)
    if (removedSamples == t.samples) s[0] = s[1] = s[2] = w = 0;
    if (removedSplats == t.splats) sp[0] = sp[1] = sp[2] = 0;
    Develop(s, w, sp, e.without);
    return e;
  }

  const ExplainOptions& o_;
  const ReconstructOptions& f_;
  const ColorSpace color_;
  const Bounds2i cpb_;
  const std::vector<InputInfo> inputs_;
  std::vector<Target> targets_;
  const FilterTable table_;
  const double splatScale_, scale_;
  std::unordered_map<int64_t, std::vector<size_t>> byPixel_;  // pixel -> the targets on it
  std::vector<size_t> hits_;
  uint64_t nSamples_ = 0, nSplats_ = 0;
};

}  // namespace

void ExplainEach(const ExplainOptions& o, const std::function<void(PixelExplanation&&)>& each) {
  const ReconstructOptions& f = o.rec;
  f.Validate();
  if (o.pixels.empty()) throw UsageError("explain: no pixel given (--pixel X Y or --top-pixels N)");
  if (o.top < 1) throw UsageError("--top must be at least 1");
  ReaderOptions ro;
  ro.allowTruncated = f.read.allowTruncated;
  ro.chunkRecords = 1 << 16;
  auto src = f.read.source ? f.read.source(ro) : OpenDumps(f.read.inputs, ro);
  const Header& h = src->GetHeader();
  if (f.report.sceneResolution && (f.report.sceneResolution->x != h.fullResolution.x || f.report.sceneResolution->y != h.fullResolution.y))
    throw InputError(f.report.sceneFile + ": the scene's Film resolution differs from the dump's (" + src->Name() + ")");
  const std::array<float, 4> crop = f.film.crop ? *f.film.crop : h.cropWindow;
  if (f.film.crop) CheckCrop(h, *f.film.crop);
  const Bounds2i cpb = CroppedPixelBounds(h.fullResolution, crop);
  std::vector<Target> targets = MakeTargets(o, cpb);
  const std::vector<InputInfo> inputs = src->Inputs();
  CheckExplainMemory(o, inputs, targets.size(), ro.chunkRecords);
  ExplainPass pass(o, h.color, cpb, inputs, std::move(targets));
  pass.Read(*src);
  pass.Finish(each);
}

std::vector<Point2i> BrightestPixels(const ReconstructOptions& o, int n) {
  for (const std::string& in : o.read.inputs)
    if (in == "-") throw UsageError("--top-pixels reads the dump twice (a reconstruction, then the explanation): not from stdin");
  if (n < 1) throw UsageError("--top-pixels must be at least 1");
  ReconstructOptions r = o;
  r.report.quiet = true;
  r.write.output.clear();
  r.report.statsJson.clear();
  const ReconstructResult res = Reconstruct(r);
  const Image& img = res.image;
  std::vector<std::pair<double, size_t>> lum;
  for (size_t i = 0; i < img.rgb.size() / 3; ++i) {
    const double y = Luminance(double(img.rgb[i * 3]), double(img.rgb[i * 3 + 1]), double(img.rgb[i * 3 + 2]), ColorSpace::RGB);
    lum.push_back({std::isnan(y) ? -1.0 : y, i});
  }
  const size_t k = std::min(size_t(n), lum.size());
  std::partial_sort(lum.begin(), lum.begin() + long(k), lum.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<Point2i> px;
  for (size_t i = 0; i < k; ++i)
    px.push_back({img.dataWindow.pMin.x + int(lum[i].second % size_t(img.Width())),
                  img.dataWindow.pMin.y + int(lum[i].second / size_t(img.Width()))});
  return px;
}

std::string ExplainText(const std::vector<PixelExplanation>& all) {
  std::string s;
  for (const PixelExplanation& e : all) s += ExplainText(e);
  return s;
}

std::string ExplainText(const PixelExplanation& e) {
  std::ostringstream s;
  s.precision(7);
  {
    s << "pixel (" << e.pixel.x << ", " << e.pixel.y << "): value " << e.value[0] << " " << e.value[1] << " "
      << e.value[2] << " from " << e.samples << " camera sample" << (e.samples == 1 ? "" : "s") << " (weight sum "
      << e.weightSum << ") and " << e.splats << " splat" << (e.splats == 1 ? "" : "s") << "\n";
    s << "top " << e.top.size() << " of them by their part of the pixel's luminance:\n";
    int rank = 0;
    for (const Contribution& c : e.top) {
      char line[512];
      std::snprintf(line, sizeof line,
                    "  %2d. %s %llu at %s  pFilm (%.7g, %.7g)  L (%.7g, %.7g, %.7g)  weight %.7g  filter weight %.7g  "
                    "part (%.7g, %.7g, %.7g)  share %.4g%%\n",
                    ++rank, c.kind == 1 ? "camera sample" : "splat", (unsigned long long)c.index, c.Where().c_str(),
                    c.rec.px, c.rec.py, c.rec.L[0], c.rec.L[1], c.rec.L[2], c.rec.weight, c.filterWeight, c.value[0],
                    c.value[1], c.value[2], 100 * c.share);
      s << line;
    }
    s << "value without these " << e.top.size() << ": " << e.without[0] << " " << e.without[1] << " " << e.without[2]
      << "\n";
  }
  return s.str();
}

static nlohmann::json Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

static nlohmann::json PixelJson(const PixelExplanation& e) {
  using nlohmann::json;
  {
    json top = json::array();
    for (const Contribution& c : e.top)
      top.push_back({{"kind", c.kind == 1 ? "sample" : "splat"},
                     {"index", c.index},
                     {"file", c.file},
                     {"offset", c.json ? json(std::string(c.kind == 1 ? "samples[" : "splats[") + std::to_string(c.offset) + "]")
                                       : json(c.offset)},
                     {"pFilm", {Num(c.rec.px), Num(c.rec.py)}},
                     {"L", {Num(c.rec.L[0]), Num(c.rec.L[1]), Num(c.rec.L[2])}},
                     {"weight", Num(c.rec.weight)},
                     {"filter_weight", Num(c.filterWeight)},
                     {"value", {Num(c.value[0]), Num(c.value[1]), Num(c.value[2])}},
                     {"share", Num(c.share)}});
    return json{{"pixel", {e.pixel.x, e.pixel.y}},
                   {"value", {Num(e.value[0]), Num(e.value[1]), Num(e.value[2])}},
                   {"value_without_top", {Num(e.without[0]), Num(e.without[1]), Num(e.without[2])}},
                   {"samples", e.samples},
                   {"splats", e.splats},
                   {"weight_sum", Num(e.weightSum)},
                   {"top", top}};
  }
}

std::string ExplainJson(const std::vector<PixelExplanation>& all) {
  nlohmann::json arr = nlohmann::json::array();
  for (const PixelExplanation& e : all) arr.push_back(PixelJson(e));
  return (arr.size() == 1 ? arr[0] : arr).dump(2) + "\n";
}

std::string ExplainJsonPixel(const PixelExplanation& e, bool inArray) {
  const std::string d = PixelJson(e).dump(2);
  if (!inArray) return d + "\n";
  std::string o = "  ";  // as nlohmann indents an element of an array
  for (char c : d) {
    o += c;
    if (c == '\n') o += "  ";
  }
  return o;
}

}  // namespace pbrtfilm
