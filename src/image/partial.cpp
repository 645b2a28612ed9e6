#include "image/partial.h"

#include "dump/dump_settings.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <sstream>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <tuple>

#include "base/errors.h"
#include "image/exr_output.h"
#include "filter/filter_table.h"
#include "base/memory_budget.h"
#include "film/tile_layout.h"

namespace pbrtfilm {

static const char* kSchema = "pbrtfilm-partial/1";

// Names of the accumulator planes of a film, in plane order (tile_layout.h).
static std::vector<std::string> PlaneNames(const Film& f) {
  std::vector<std::string> n(size_t(f.Planes()));
  n[kPlaneR] = "sum.R";
  n[kPlaneG] = "sum.G";
  n[kPlaneB] = "sum.B";
  n[kPlaneWeight] = "sum.W";
  if (f.LobePlanes() >= kLobePlanesWeight) n[kPlanePositiveWeight] = "pos.W";
  if (f.LobePlanes() == kLobePlanesPositive) {
    n[kPlanePositiveR] = "pos.R";
    n[kPlanePositiveG] = "pos.G";
    n[kPlanePositiveB] = "pos.B";
  }
  if (f.HasStats()) {
    const size_t sp = size_t(f.StatsPlane());
    n[sp + kStatCount] = "stat.N";
    n[sp + kStatW2] = "stat.W2";
    n[sp + kStatW2Y] = "stat.W2Y";
    n[sp + kStatW2YY] = "stat.W2YY";
  }
  return n;
}

void WritePartial(OutputFile& out, const Film& film, const Metadata& md, const WriteOptions& opts) {
  const Bounds2i b = film.GetCroppedPixelBounds();
  const Point2i res = film.FullResolution();
  std::vector<std::string> planes = PlaneNames(film);
  const bool splats = film.HasSplats();
  const int np = int(planes.size()) + (splats ? 3 : 0);
  const size_t w = size_t(b.Width()), h = size_t(b.Height()), npix = w * h;
  // hi and lo interleaved per pixel: 2 * np floats
  std::vector<float> buf(npix * size_t(2 * np));
  for (int y = b.pMin.y; y < b.pMax.y; ++y)
    for (int x = b.pMin.x; x < b.pMax.x; ++x) {
      float* o = &buf[(size_t(y - b.pMin.y) * w + size_t(x - b.pMin.x)) * size_t(2 * np)];
      auto put = [&](int k, double v) {
        const float hi = float(v);
        o[2 * k] = hi;
        o[2 * k + 1] = float(v - double(hi));
      };
      for (int k = 0; k < int(planes.size()); ++k) put(k, film.PlaneValue({x, y}, k));
      if (splats) {
        const double* s = film.SplatSums({x, y});
        for (int c = 0; c < 3; ++c) put(int(planes.size()) + c, s[c]);
      }
    }
  if (splats)
    for (const char* c : {"splat.R", "splat.G", "splat.B"}) planes.push_back(c);

  const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(res.x - 1, res.y - 1));
  const Imath::Box2i data(Imath::V2i(b.pMin.x, b.pMin.y), Imath::V2i(b.pMax.x - 1, b.pMax.y - 1));
  Imf::Header header(display, data, 1.f, Imath::V2f(0, 0), 1.f, Imf::INCREASING_Y, Imf::ZIP_COMPRESSION);
  for (auto& n : planes) {
    header.channels().insert(n + ".hi", Imf::Channel(Imf::FLOAT));
    header.channels().insert(n + ".lo", Imf::Channel(Imf::FLOAT));
  }
  header.insert("pbrtfilm:partial", Imf::StringAttribute(kSchema));
  std::ostringstream pixels;
  pixels << b.pMin.x << " " << b.pMax.x << " " << b.pMin.y << " " << b.pMax.y;
  header.insert("pbrtfilm:cropped_pixel_bounds", Imf::StringAttribute(pixels.str()));
  for (auto& kv : md.strings) header.insert("pbrtfilm:" + kv.first, Imf::StringAttribute(kv.second));
  for (auto& kv : md.floats) header.insert("pbrtfilm:" + kv.first, Imf::FloatAttribute(kv.second));
  const size_t xs = sizeof(float) * size_t(2 * np), ys = xs * w;
  char* base = reinterpret_cast<char*>(buf.data()) - ptrdiff_t(b.pMin.x) * ptrdiff_t(xs) -
               ptrdiff_t(b.pMin.y) * ptrdiff_t(ys);
  Imf::FrameBuffer fb;
  for (int k = 0; k < np; ++k) {
    fb.insert(planes[size_t(k)] + ".hi", Imf::Slice(Imf::FLOAT, base + size_t(2 * k) * sizeof(float), xs, ys));
    fb.insert(planes[size_t(k)] + ".lo", Imf::Slice(Imf::FLOAT, base + size_t(2 * k + 1) * sizeof(float), xs, ys));
  }
  WriteExr(out, header, fb, std::max(1, opts.threads));
}

void WritePartial(const std::string& path, const Film& film, const Metadata& md, const WriteOptions& opts) {
  OutputFile out(path, opts.output);
  WritePartial(out, film, md, opts);
  out.Commit();
}

namespace {

struct Part {
  std::string path;
  std::map<std::string, std::string> strings;
  std::map<std::string, float> floats;
  Point2i res;
  Bounds2i window;
  std::vector<std::string> channels;  // plane names (without .hi/.lo)
};

// Key lookup in a part's float attributes, for FilterFromMetadata.
std::function<const float*(const std::string&)> FloatFinder(const std::map<std::string, float>& floats) {
  return [&floats](const std::string& k) -> const float* {
    auto it = floats.find(k);
    return it == floats.end() ? nullptr : &it->second;
  };
}

// The metadata of a partial film is input like any other: every field is
// checked as strictly as the same option on the command line, and the data
// window against the display window and the crop it claims.
[[noreturn]] void BadField(const Part& p, const std::string& field, const std::string& why) {
  throw InputError(p.path + ": pbrtfilm:" + field + ": " + why);
}

uint64_t StrictCount(const Part& p, const std::string& key) {
  auto it = p.strings.find(key);
  if (it == p.strings.end()) BadField(p, key, "missing");
  const std::string& v = it->second;
  if (v.empty() || v.size() > 19 || v.find_first_not_of("0123456789") != std::string::npos)
    BadField(p, key, "\"" + QuotedText(v) + "\" is not a count (expected a non-negative integer)");
  return std::stoull(v);
}

void OneOf(const Part& p, const std::string& key, const std::vector<std::string>& allowed, bool required) {
  auto it = p.strings.find(key);
  if (it == p.strings.end()) {
    if (required) BadField(p, key, "missing");
    return;
  }
  std::string list;
  for (const std::string& a : allowed) {
    if (it->second == a) return;
    list += (list.empty() ? "" : ", ") + a;
  }
  BadField(p, key, "\"" + QuotedText(it->second) + "\" is not one of " + list);
}

void ValidatePart(const Part& p) {
  constexpr int kMaxResolution = 1 << 20;
  if (p.res.x < 1 || p.res.y < 1 || p.res.x > kMaxResolution || p.res.y > kMaxResolution)
    throw InputError(p.path + ": display window " + std::to_string(p.res.x) + " x " + std::to_string(p.res.y) +
                     " is not a film resolution (1 .. 2^20 per axis)");
  const Bounds2i& w = p.window;
  if (w.pMin.x < 0 || w.pMin.y < 0 || w.pMax.x > p.res.x || w.pMax.y > p.res.y || w.Empty())
    throw InputError(p.path + ": data window x [" + std::to_string(w.pMin.x) + ", " + std::to_string(w.pMax.x) +
                     ") y [" + std::to_string(w.pMin.y) + ", " + std::to_string(w.pMax.y) +
                     ") is not inside the display window " + std::to_string(p.res.x) + " x " + std::to_string(p.res.y));
  auto cpb = p.strings.find("cropped_pixel_bounds");
  if (cpb == p.strings.end()) BadField(p, "cropped_pixel_bounds", "missing");
  std::ostringstream expect;
  expect << w.pMin.x << " " << w.pMax.x << " " << w.pMin.y << " " << w.pMax.y;
  if (cpb->second != expect.str())
    BadField(p, "cropped_pixel_bounds",
             "\"" + QuotedText(cpb->second) + "\" does not match the data window (" + expect.str() + ")");
  std::vector<std::string> filters;
  for (const FilterSpec& f : AllFilters()) filters.push_back(f.name);
  OneOf(p, "filter", filters, true);
  OneOf(p, "color", {"rgb", "xyz"}, true);
  OneOf(p, "invalid_policy", {"drop", "zero", "error"}, false);
  OneOf(p, "negative_policy", {"keep", "drop", "zero", "error"}, false);
  OneOf(p, "negative_lobes_policy", {"pbrt", "positive"}, false);
  OneOf(p, "precision", {"double"}, false);
  auto table = p.strings.find("filter_table");
  if (table == p.strings.end()) BadField(p, "filter_table", "missing");
  if (table->second != "exact") {
    const std::string& t = table->second;
    if (t.empty() || t.size() > 5 || t.find_first_not_of("0123456789") != std::string::npos || std::stoi(t) < 1 ||
        std::stoi(t) > 65536)
      BadField(p, "filter_table", "\"" + QuotedText(t) + "\" is not a table size (1..65536 or exact)");
  }
  StrictCount(p, "samples");
  StrictCount(p, "splats");
  for (const char* k : {"filter_xradius", "filter_yradius"}) {
    auto it = p.floats.find(k);
    if (it == p.floats.end()) BadField(p, k, "missing");
    if (!(it->second > 0) || !(it->second <= 1024)) BadField(p, k, FloatText(it->second) + " is not a radius in (0, 1024]");
  }
  std::vector<std::string> finite = AllFilterMetadataKeys();
  finite.erase(finite.begin(), finite.begin() + 2);  // the radii, checked above
  finite.insert(finite.end(), {"splat_scale", "scale"});
  for (const std::string& k : finite) {
    auto it = p.floats.find(k);
    if (it != p.floats.end() && !std::isfinite(it->second)) BadField(p, k, std::to_string(it->second) + " is not finite");
  }
  auto lum = p.floats.find("max_sample_luminance");
  if (lum != p.floats.end() && !(lum->second > 0)) BadField(p, "max_sample_luminance", "must be > 0");
  const FilterParams f = FilterFromMetadata(p.strings.at("filter"), FloatFinder(p.floats));
  try {
    ValidateFilterTable(f, table->second == "exact" ? 0 : std::stoi(table->second));
  } catch (const UsageError& e) {
    throw InputError(p.path + ": filter settings: " + e.what());
  }
}

Part ReadHeader(const std::string& path) {
  Part p;
  p.path = path;
  try {
    Imf::InputFile in(path.c_str());
    const Imf::Header& h = in.header();
    const auto* mark = h.findTypedAttribute<Imf::StringAttribute>("pbrtfilm:partial");
    if (!mark) throw InputError(path + ": not a pbrtfilm partial film (no pbrtfilm:partial attribute)");
    if (mark->value() != kSchema)
      throw InputError(path + ": partial film schema \"" + QuotedText(mark->value()) + "\", expected " + kSchema);
    for (auto it = h.begin(); it != h.end(); ++it) {
      const std::string name = it.name();
      if (name.rfind("pbrtfilm:", 0) != 0) continue;
      if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) p.strings[name.substr(9)] = s->value();
      if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&it.attribute())) p.floats[name.substr(9)] = f->value();
    }
    const Imath::Box2i d = h.displayWindow(), dw = h.dataWindow();
    p.res = {d.max.x - d.min.x + 1, d.max.y - d.min.y + 1};
    p.window = {{dw.min.x, dw.min.y}, {dw.max.x + 1, dw.max.y + 1}};
    for (auto c = h.channels().begin(); c != h.channels().end(); ++c) {
      std::string n = c.name();
      if (n.size() > 3 && n.compare(n.size() - 3, 3, ".hi") == 0) p.channels.push_back(n.substr(0, n.size() - 3));
    }
    if (d.min.x != 0 || d.min.y != 0) throw InputError(path + ": display window does not start at (0, 0)");
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path + ": cannot read as a partial film: " + e.what());
  }
  ValidatePart(p);
  return p;
}

// Settings that must agree for a sum of parts to mean anything.
const char* kMustAgreeStrings[] = {"filter", "filter_table", "color", "invalid_policy", "negative_policy",
                                   "negative_lobes_policy"};
// The filter's keys (filters.h) and these.
std::vector<std::string> MustAgreeFloats() {
  std::vector<std::string> k = AllFilterMetadataKeys();
  k.insert(k.end(), {"max_sample_luminance", "splat_scale", "scale", "lobe_threshold"});
  return k;
}

// One pixel's sums as a real run leaves them (planes: PlaneNames order): a
// sample count that is a non-negative integer, sums of squares and positive
// weights that are not negative, no sum without a sample, and, for a filter
// without negative lobes, a weight sum that is not negative and is 0 only
// with colour sums of 0 (every filter weight was 0, so was every f * L * w).
void CheckPixelSums(const Part& p, const Film& film, Point2i px, const std::vector<double>& v) {
  auto bad = [&](const std::string& why) {
    throw InputError(p.path + ": pixel (" + std::to_string(px.x) + ", " + std::to_string(px.y) + "): " + why +
                     ", which no pbrtfilm run writes");
  };
  auto num = [](double d) {
    std::ostringstream s;
    s.precision(17);
    s << d;
    return s.str();
  };
  const bool colour = v[kPlaneR] != 0 || v[kPlaneG] != 0 || v[kPlaneB] != 0;
  if (film.HasStats()) {
    const size_t sp = size_t(film.StatsPlane());
    const double n = v[sp + kStatCount];
    if (!(n >= 0) || n != std::floor(n)) bad("sample count " + num(n));
    if (!(v[sp + kStatW2] >= 0)) bad("sum of squared weights " + num(v[sp + kStatW2]));
    if (n == 0 && (colour || v[kPlaneWeight] != 0)) bad("no sample, but sums that are not 0");
  }
  if (film.LobePlanes() >= kLobePlanesWeight && !(v[kPlanePositiveWeight] >= 0))
    bad("positive-weight sum " + num(v[kPlanePositiveWeight]));
  if (!film.HasNegativeLobes()) {
    const std::string filter = FilterName(film.Settings().filter.kind);
    if (v[kPlaneWeight] < 0) bad("weight sum " + num(v[kPlaneWeight]) + " with the " + filter + " filter (no negative lobes)");
    if (v[kPlaneWeight] == 0 && colour)
      bad("weight sum 0 with colour sums (" + num(v[kPlaneR]) + ", " + num(v[kPlaneG]) + ", " + num(v[kPlaneB]) +
          ") with the " + filter + " filter (no negative lobes)");
  }
}

// --------------------------------------------------------------- provenance

std::string Hex(uint64_t h) { return HashHex(h); }

uint64_t ParseHex(const Part& p, const std::string& s) {
  if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos)
    BadField(p, "provenance", "\"" + QuotedText(s) + "\" is not a 16-digit hash");
  return std::stoull(s, nullptr, 16);
}

std::vector<SourceComponent> ParseProvenance(const Part& p) {
  std::vector<SourceComponent> v;
  auto it = p.strings.find("provenance");
  if (it == p.strings.end()) return v;
  try {
    const nlohmann::json j = nlohmann::json::parse(it->second);
    if (j.value("schema", "") != "pbrtfilm-provenance/1") BadField(p, "provenance", "unknown schema");
    // A count as a real run writes it: a non-negative integer (JSON's -5 or
    // 2.5 would otherwise convert silently).
    auto count = [&](const nlohmann::json& x, const char* what, uint64_t max) {
      if (!x.is_number_unsigned() || x.get<uint64_t>() > max)
        BadField(p, "provenance", std::string(what) + " " + QuotedText(x.dump()) + " is not a count");
      return x.get<uint64_t>();
    };
    if (!j.at("components").is_array()) BadField(p, "provenance", "components is not a list");
    for (const auto& c : j.at("components")) {
      SourceComponent sc;
      sc.name = c.at("name").get<std::string>();
      sc.bytes = count(c.at("bytes"), "bytes", UINT64_MAX);
      sc.records = count(c.at("records"), "records", UINT64_MAX);
      sc.hash = ParseHex(p, c.at("hash").get<std::string>());
      const auto& w = c.at("window");
      int win[4];
      for (int k = 0; k < 4; ++k) win[k] = int(count(w.at(size_t(k)), "window", 1u << 20));
      sc.window = {{win[0], win[2]}, {win[1], win[3]}};
      // the pixels of the run that read it: inside this film's data window
      const Bounds2i& pw = p.window;
      if (sc.window.Empty() || sc.window.pMin.x < pw.pMin.x || sc.window.pMin.y < pw.pMin.y ||
          sc.window.pMax.x > pw.pMax.x || sc.window.pMax.y > pw.pMax.y)
        BadField(p, "provenance",
                 "the window x [" + std::to_string(win[0]) + ", " + std::to_string(win[1]) + ") y [" +
                     std::to_string(win[2]) + ", " + std::to_string(win[3]) + ") of " + QuotedText(sc.name) +
                     " is not inside the film's data window x [" + std::to_string(pw.pMin.x) + ", " +
                     std::to_string(pw.pMax.x) + ") y [" + std::to_string(pw.pMin.y) + ", " + std::to_string(pw.pMax.y) +
                     ")");
      if (c.contains("split")) {
        const auto& sp = c["split"];
        sc.split.present = true;
        sc.split.index = uint32_t(count(sp.at("index"), "index", UINT32_MAX));
        sc.split.count = uint32_t(count(sp.at("count"), "count", UINT32_MAX));
        sc.split.sourceHash = ParseHex(p, sp.at("source").get<std::string>());
        sc.split.sourceRecords = count(sp.at("source_records"), "source_records", UINT64_MAX);
        if (sc.split.count == 0 || sc.split.index >= sc.split.count)
          BadField(p, "provenance", "shard " + std::to_string(sc.split.index) + " of " + std::to_string(sc.split.count));
        if (sc.records > sc.split.sourceRecords)
          BadField(p, "provenance", "a shard of " + std::to_string(sc.split.sourceRecords) + " records holds " +
                                        std::to_string(sc.records));
      }
      v.push_back(sc);
    }
  } catch (const nlohmann::json::exception& e) {
    BadField(p, "provenance", "malformed: " + QuotedText(e.what(), 200));
  }
  return v;
}

bool Overlap(const Bounds2i& a, const Bounds2i& b) {
  return a.pMin.x < b.pMax.x && b.pMin.x < a.pMax.x && a.pMin.y < b.pMax.y && b.pMin.y < a.pMax.y;
}

std::string Describe(const SourceComponent& c) {
  std::string s = std::to_string(c.records) + " records of " + QuotedText(c.name, 200);
  if (c.split.present) s += " (shard " + std::to_string(c.split.index) + " of " + std::to_string(c.split.count) + ")";
  return s;
}

// The checks of merge over the components of all parts; appends warnings.
void CheckProvenance(const std::vector<Part>& parts, const std::vector<std::vector<SourceComponent>>& comps,
                     const MergeOptions& opts, std::vector<std::string>& warnings) {
  // Every partial pbrtfilm writes says where its records came from, and they add up to its counts.
  for (size_t i = 0; i < parts.size(); ++i) {
    const Part& p = parts[i];
    if (comps[i].empty()) {
      if (!opts.allowDuplicates)
        throw InputError(p.path + ": pbrtfilm:provenance: " +
                         (p.strings.count("provenance") ? "no component" : "missing") +
                         ": every partial film pbrtfilm writes says where its records came from, and without it "
                         "merge cannot tell duplicates (--allow-duplicates merges it anyway)");
      warnings.push_back(p.path + ": no provenance: duplicates cannot be detected (--allow-duplicates)");
      continue;
    }
    uint64_t records = 0;
    for (const SourceComponent& c : comps[i]) records += c.records;
    const uint64_t counted = StrictCount(p, "samples") + StrictCount(p, "splats");
    if (records != counted)
      BadField(p, "provenance", "its components hold " + std::to_string(records) +
                                    " records, but pbrtfilm:samples + pbrtfilm:splats is " + std::to_string(counted));
  }
  if (!opts.allowDuplicates) {
    for (size_t i = 0; i < parts.size(); ++i)
      for (size_t j = i + 1; j < parts.size(); ++j)
        for (const SourceComponent& a : comps[i])
          for (const SourceComponent& b : comps[j]) {
            if (!Overlap(a.window, b.window) || (a.records == 0 && b.records == 0)) continue;
            auto refuse = [&](const std::string& why) {
              throw InputError(parts[j].path + ": cannot be merged with " + parts[i].path + ": " + why +
                               " over overlapping pixels, so merging would count records twice "
                               "(--allow-duplicates merges them anyway)");
            };
            if (a.hash == b.hash && a.records == b.records) refuse("both hold the same " + Describe(a));
            if (b.split.present && b.split.sourceHash == a.hash && b.split.sourceRecords == a.records)
              refuse("it holds a shard of the records the other holds whole (" + Describe(b) + ")");
            if (a.split.present && a.split.sourceHash == b.hash && a.split.sourceRecords == b.records)
              refuse("the other holds a shard of the records it holds whole (" + Describe(a) + ")");
            if (a.split.present && b.split.present && a.split.sourceHash == b.split.sourceHash &&
                (a.split.count != b.split.count || a.split.index == b.split.index))
              refuse("they hold shards of two different splits of one dump (" + Describe(a) + ", " + Describe(b) + ")");
          }
  }
  // Shard sets: every shard of a split, over the same pixels, once.
  struct Set {
    uint32_t count;
    uint64_t sourceRecords, hashSum = 0, records = 0;
    std::vector<bool> have;
    std::string names;
  };
  std::map<std::tuple<uint64_t, int, int, int, int>, Set> sets;
  for (size_t i = 0; i < parts.size(); ++i)
    for (const SourceComponent& c : comps[i]) {
      if (!c.split.present) continue;
      auto key = std::make_tuple(c.split.sourceHash, c.window.pMin.x, c.window.pMin.y, c.window.pMax.x, c.window.pMax.y);
      auto it = sets.find(key);
      if (it == sets.end()) it = sets.emplace(key, Set{c.split.count, c.split.sourceRecords, 0, 0, std::vector<bool>(c.split.count), ""}).first;
      Set& s = it->second;
      if (c.split.count != s.count) continue;  // refused above unless --allow-duplicates
      if (!s.have[c.split.index]) {
        s.have[c.split.index] = true;
        s.hashSum += c.hash;
        s.records += c.records;
      }
    }
  for (auto& kv : sets) {
    const Set& s = kv.second;
    std::string missing;
    int n = 0;
    for (uint32_t k = 0; k < s.count; ++k)
      if (!s.have[k]) {
        if (++n <= 8) missing += (missing.empty() ? "" : ", ") + std::to_string(k);
      }
    if (n) {
      const std::string msg = "incomplete shard set: " + std::to_string(s.count - uint32_t(n)) + " of " +
                              std::to_string(s.count) + " shards of a " + std::to_string(s.sourceRecords) +
                              "-record dump (hash " + Hex(std::get<0>(kv.first)) + "); missing shard" +
                              (n == 1 ? " " : "s ") + missing + (n > 8 ? ", ..." : "");
      if (opts.requireComplete) throw InputError("merge: " + msg + " (--require-complete)");
      warnings.push_back(msg);
    } else if (s.hashSum != std::get<0>(kv.first) || s.records != s.sourceRecords) {
      throw InputError("merge: the " + std::to_string(s.count) + " shards of hash " + Hex(std::get<0>(kv.first)) +
                       " do not add up to the dump they were cut from (" + std::to_string(s.records) + " of " +
                       std::to_string(s.sourceRecords) + " records)");
    }
  }
}

}  // namespace

std::string ProvenanceJson(const std::vector<SourceComponent>& comps) {
  nlohmann::json list = nlohmann::json::array();
  for (const SourceComponent& c : comps) {
    nlohmann::json j = {{"name", c.name},
                        {"bytes", c.bytes},
                        {"records", c.records},
                        {"hash", HashHex(c.hash)},
                        {"window", {c.window.pMin.x, c.window.pMax.x, c.window.pMin.y, c.window.pMax.y}}};
    if (c.split.present)
      j["split"] = {{"index", c.split.index}, {"count", c.split.count}, {"source", HashHex(c.split.sourceHash)},
                    {"source_records", c.split.sourceRecords}};
    list.push_back(j);
  }
  return nlohmann::json{{"schema", "pbrtfilm-provenance/1"}, {"components", list}}.dump();
}

namespace {

// Every part against the first: the same resolution, film settings, filter
// and accumulator planes. Returns the union of their windows.
Bounds2i CheckMergeable(const std::vector<Part>& parts) {
  const Part& a = parts[0];
  Bounds2i all = a.window;
  for (size_t i = 1; i < parts.size(); ++i) {
    const Part& b = parts[i];
    auto refuse = [&](const std::string& what) {
      throw InputError(b.path + ": cannot be merged with " + a.path + ": " + what);
    };
    if (b.res.x != a.res.x || b.res.y != a.res.y)
      refuse("resolution " + std::to_string(b.res.x) + " x " + std::to_string(b.res.y) + " vs " +
             std::to_string(a.res.x) + " x " + std::to_string(a.res.y));
    for (const char* k : kMustAgreeStrings) {
      auto x = a.strings.find(k), y = b.strings.find(k);
      const std::string xa = x == a.strings.end() ? "(none)" : x->second, yb = y == b.strings.end() ? "(none)" : y->second;
      if (xa != yb) refuse(std::string(k) + " " + yb + " vs " + xa);
    }
    {  // the dumps' settings records (reconstruct --partial keeps them): the same film
      auto x = a.strings.find("dump_settings"), y = b.strings.find("dump_settings");
      const bool hx = x != a.strings.end(), hy = y != b.strings.end();
      if (hx != hy) refuse(std::string("its dump ") + (hy ? "recorded" : "did not record") + " film settings and " + a.path + "'s " + (hx ? "did" : "did not"));
      if (hx && x->second != y->second) {
        const std::string d = FirstDifference(ParseSettings(y->second, b.path + ": pbrtfilm:dump_settings"),
                                              ParseSettings(x->second, a.path + ": pbrtfilm:dump_settings"));
        if (!d.empty()) refuse("their dumps' film settings differ: " + d);
      }
    }
    for (const std::string& k : MustAgreeFloats()) {
      auto x = a.floats.find(k), y = b.floats.find(k);
      const bool hx = x != a.floats.end(), hy = y != b.floats.end();
      if (hx != hy || (hx && !(x->second == y->second) && !(std::isnan(x->second) && std::isnan(y->second))))
        refuse(std::string(k) + " " + (hy ? std::to_string(y->second) : "(none)") + " vs " +
               (hx ? std::to_string(x->second) : "(none)"));
    }
    std::vector<std::string> ca = a.channels, cb = b.channels;
    auto strip = [](std::vector<std::string>& v) {
      std::vector<std::string> o;
      for (auto& n : v)
        if (n.rfind("splat.", 0) != 0) o.push_back(n);
      std::sort(o.begin(), o.end());
      return o;
    };
    if (strip(ca) != strip(cb)) refuse("different accumulator planes");
    all = Union(all, b.window);
  }

  return all;
}

// The merged film over the union of the windows, and one part's buffer at a time.
void CheckMergeMemory(const std::vector<Part>& parts, const Bounds2i& all) {
  const Part& a = parts[0];
  MemoryEstimate e;
  e.baseline = CurrentRssBytes();
  e.Add("film", Film::RequiredBytes(all, int(a.channels.size())));
  uint64_t largest = 0;
  for (const Part& p : parts)
    largest = std::max<uint64_t>(largest, uint64_t(p.window.Area()) * p.channels.size() * 2 * sizeof(float));
  e.Add("part buffer", largest);
  e.Add("image", uint64_t(all.Area()) * 3 * sizeof(float));
  CheckMemory(e, "merge", "merge fewer or smaller partial films at a time (merge --partial, then merge those)");
}

// The film the parts were made with, over the union of their windows.
FilmSettings MergedFilmSettings(const Part& a, const Bounds2i& all) {
  FilmSettings fs;
  fs.header.fullResolution = a.res;
  fs.header.color = a.strings.count("color") && a.strings.at("color") == "xyz" ? ColorSpace::XYZ : ColorSpace::RGB;
  fs.filter = FilterFromMetadata(a.strings.count("filter") ? a.strings.at("filter") : "box", FloatFinder(a.floats));
  if (a.floats.count("max_sample_luminance")) fs.maxSampleLuminance = a.floats.at("max_sample_luminance");
  const std::string table = a.strings.count("filter_table") ? a.strings.at("filter_table") : "16";
  fs.tableSize = table == "exact" ? 0 : std::atoi(table.c_str());
  if (a.floats.count("lobe_threshold")) fs.lobeThreshold = a.floats.at("lobe_threshold");
  fs.lobes = a.strings.count("negative_lobes_policy") && a.strings.at("negative_lobes_policy") == "positive"
                 ? LobePolicy::Positive
                 : LobePolicy::Pbrt;
  fs.stats = std::find(a.channels.begin(), a.channels.end(), "stat.N") != a.channels.end();
  fs.cropPixels = all;
  fs.crop = {float(all.pMin.x) / float(a.res.x), float(all.pMax.x) / float(a.res.x), float(all.pMin.y) / float(a.res.y),
             float(all.pMax.y) / float(a.res.y)};
  return fs;
}

// One part's sums (each plane as its hi + lo pair) added to the merged film.
void AddPart(const Part& p, Film& film, const std::vector<std::string>& names) {
  const size_t w = size_t(p.window.Width()), h = size_t(p.window.Height());
  const int np = int(p.channels.size());
  std::vector<float> buf(w * h * size_t(2 * np));
  try {
    Imf::InputFile in(p.path.c_str());
    const size_t xs = sizeof(float) * size_t(2 * np), ys = xs * w;
    char* base = reinterpret_cast<char*>(buf.data()) - ptrdiff_t(p.window.pMin.x) * ptrdiff_t(xs) -
                 ptrdiff_t(p.window.pMin.y) * ptrdiff_t(ys);
    Imf::FrameBuffer fb;
    for (int k = 0; k < np; ++k) {
      fb.insert(p.channels[size_t(k)] + ".hi", Imf::Slice(Imf::FLOAT, base + size_t(2 * k) * sizeof(float), xs, ys));
      fb.insert(p.channels[size_t(k)] + ".lo",
                Imf::Slice(Imf::FLOAT, base + size_t(2 * k + 1) * sizeof(float), xs, ys));
    }
    in.setFrameBuffer(fb);
    in.readPixels(p.window.pMin.y, p.window.pMax.y - 1);
  } catch (const std::exception& e) {
    throw InputError(p.path + ": cannot read pixels: " + e.what());
  }
  std::vector<int> planeOf(size_t(np), -1);
  for (int k = 0; k < np; ++k) {
    const std::string& n = p.channels[size_t(k)];
    for (int q = 0; q < int(names.size()); ++q)
      if (names[size_t(q)] == n) planeOf[size_t(k)] = q;
    if (n == "splat.R") planeOf[size_t(k)] = 100;
    if (n == "splat.G") planeOf[size_t(k)] = 101;
    if (n == "splat.B") planeOf[size_t(k)] = 102;
  }
  std::vector<double> vals(static_cast<size_t>(np)), planes(names.size());
  for (int y = p.window.pMin.y; y < p.window.pMax.y; ++y)
    for (int x = p.window.pMin.x; x < p.window.pMax.x; ++x) {
      const float* v = &buf[(size_t(y - p.window.pMin.y) * w + size_t(x - p.window.pMin.x)) * size_t(2 * np)];
      std::fill(planes.begin(), planes.end(), 0.0);
      for (int k = 0; k < np; ++k) {
        const double val = double(v[2 * k]) + double(v[2 * k + 1]);
        if (!std::isfinite(val))
          throw InputError(p.path + ": accumulator " + p.channels[size_t(k)] + " at (" + std::to_string(x) + ", " +
                           std::to_string(y) + ") is " + (std::isnan(val) ? "NaN" : "infinite") +
                           " (a partial film holds finite sums only)");
        vals[size_t(k)] = val;
        if (planeOf[size_t(k)] >= 0 && planeOf[size_t(k)] < 100) planes[size_t(planeOf[size_t(k)])] = val;
      }
      CheckPixelSums(p, film, {x, y}, planes);
      for (int k = 0; k < np; ++k) {
        const int q = planeOf[size_t(k)];
        if (q >= 100)
          film.AddToSplat({x, y}, q - 100, vals[size_t(k)]);
        else if (q >= 0)
          film.AddToPlane({x, y}, q, vals[size_t(k)]);
      }
    }
}

// The merged film's metadata: the first part's, with the merged counts,
// window and every part's provenance.
void MergedMetadata(MergeResult& m, const Part& a, const std::vector<std::vector<SourceComponent>>& comps,
                    const FilmSettings& fs) {
  m.splatScale = a.floats.count("splat_scale") ? a.floats.at("splat_scale") : 1.f;
  m.scale = a.floats.count("scale") ? a.floats.at("scale") : 1.f;
  for (auto& kv : a.strings)
    if (kv.first != "samples" && kv.first != "splats" && kv.first != "crop_window" && kv.first != "cropped_pixel_bounds" &&
        kv.first != "partial" && kv.first != "provenance")
      m.metadata.strings.push_back(kv);
  std::vector<SourceComponent> allComps;
  for (auto& c : comps) allComps.insert(allComps.end(), c.begin(), c.end());
  if (!allComps.empty()) m.metadata.strings.push_back({"provenance", ProvenanceJson(allComps)});
  for (auto& kv : a.floats) m.metadata.floats.push_back(kv);
  m.metadata.strings.push_back({"samples", std::to_string(m.samples)});
  m.metadata.strings.push_back({"splats", std::to_string(m.splats)});
  m.metadata.strings.push_back({"merged_parts", std::to_string(m.parts)});
  std::ostringstream crop;
  crop << fs.crop[0] << " " << fs.crop[1] << " " << fs.crop[2] << " " << fs.crop[3];
  m.metadata.strings.push_back({"crop_window", crop.str()});
}

}  // namespace

MergeResult MergePartials(const std::vector<std::string>& paths, const MergeOptions& opts) {
  if (paths.empty()) throw UsageError("merge: no partial films given");
  std::vector<Part> parts;
  for (auto& p : paths) parts.push_back(ReadHeader(p));
  std::vector<std::vector<SourceComponent>> comps;
  for (const Part& p : parts) comps.push_back(ParseProvenance(p));
  MergeResult m;
  const Part& a = parts[0];
  const Bounds2i all = CheckMergeable(parts);
  // the settings agree: now whether the records would count twice
  CheckProvenance(parts, comps, opts, m.warnings);
  CheckMergeMemory(parts, all);
  const FilmSettings fs = MergedFilmSettings(a, all);
  m.film = std::make_shared<Film>(fs);
  Film& film = *m.film;
  std::vector<std::string> names = PlaneNames(film);
  if (int(names.size()) != film.Planes() || std::count(names.begin(), names.end(), std::string()) != 0)
    throw InputError(a.path + ": plane layout does not match its settings");
  for (const Part& p : parts) {
    for (auto& n : names)
      if (std::find(p.channels.begin(), p.channels.end(), n) == p.channels.end())
        throw InputError(p.path + ": missing accumulator plane " + n);
  }
  for (const Part& p : parts) {
    AddPart(p, film, names);
    m.samples += StrictCount(p, "samples");
    m.splats += StrictCount(p, "splats");
  }
  m.parts = int(parts.size());
  MergedMetadata(m, a, comps, fs);
  return m;
}

}  // namespace pbrtfilm
