#include "tools/info.h"

#include "dump/dump_settings.h"
#include "pipeline/settings_resolve.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "base/fast_math.h"
#include "film/film.h"
#include "pipeline/json_util.h"
#include "base/memory_budget.h"
#include "dump/validity.h"

namespace pbrtfilm {

DumpInfo ComputeInfo(const std::vector<std::string>& inputs, const ReaderOptions& ro,
                     const std::function<InfoFilter(const Header&)>& filterFor) {
  DumpInfo d;
  d.inputs = inputs;
  auto src = OpenDumps(inputs, ro);
  d.header = src->GetHeader();
  d.filter = filterFor(d.header);
  const Point2f radius = d.filter.filter.radius;
  d.radius = radius;
  d.croppedPixelBounds = CroppedPixelBounds(d.header.fullResolution, d.header.cropWindow);
  d.sampleBounds = SampleBounds(d.croppedPixelBounds, radius);
  const Bounds2i& sb = d.sampleBounds;
  const Bounds2i& cb = d.croppedPixelBounds;
  d.tilesX = (sb.Width() + 15) / 16;
  d.tilesY = (sb.Height() + 15) / 16;
  {
    MemoryEstimate e;
    e.baseline = CurrentRssBytes();
    e.Add("coverage grid", uint64_t(cb.Area()));
    e.Add("tile counts", uint64_t(d.tilesX) * uint64_t(d.tilesY) * sizeof(uint64_t));
    e.Add("chunks", uint64_t(ro.chunkRecords) * sizeof(Record));
    CheckMemory(e, src->Name() + ": info", "its coverage grid holds a byte per pixel of the crop window");
  }
  d.tileCounts.assign(size_t(d.tilesX) * size_t(d.tilesY), 0);
  d.pixels = uint64_t(cb.Area());
  std::vector<uint8_t> covered(size_t(cb.Area()), 0);
  SampleChunk c;
  auto track = [&](const Record& r) {
    if (!std::isfinite(r.px) || !std::isfinite(r.py)) return;
    if (!d.any) {
      d.pMin[0] = d.pMax[0] = r.px;
      d.pMin[1] = d.pMax[1] = r.py;
      for (int k = 0; k < 3; ++k) d.LMin[k] = d.LMax[k] = std::isfinite(r.L[k]) ? r.L[k] : 0.f;
      d.wMin = d.wMax = std::isfinite(r.weight) ? r.weight : 1.f;
      d.any = true;
    }
    d.pMin[0] = std::min(d.pMin[0], r.px);
    d.pMax[0] = std::max(d.pMax[0], r.px);
    d.pMin[1] = std::min(d.pMin[1], r.py);
    d.pMax[1] = std::max(d.pMax[1], r.py);
    for (int k = 0; k < 3; ++k)
      if (std::isfinite(r.L[k])) {
        d.LMin[k] = std::min(d.LMin[k], r.L[k]);
        d.LMax[k] = std::max(d.LMax[k], r.L[k]);
      }
    if (std::isfinite(r.weight)) {
      d.wMin = std::min(d.wMin, r.weight);
      d.wMax = std::max(d.wMax, r.weight);
    }
  };
  const RecordRules rules{cb, radius, d.header.color, {}, true};  // info counts, no policy
  RecordTally tally;
  while (src->Next(c)) {
    c.firstSample = d.samples;
    c.firstSplat = d.splats;
    VisitRecords(c, rules, tally, [&](const Record& r, size_t, int cls) {
      track(r);
      d.allZeroL += r.L[0] == 0 && r.L[1] == 0 && r.L[2] == 0;
      if (cls < 0 || cls == kInvalidNegative) {
        const int x = FloorToInt(r.px), y = FloorToInt(r.py);
        if (cb.InsideExclusive({x, y})) {
          uint8_t& cv = covered[size_t(y - cb.pMin.y) * size_t(cb.Width()) + size_t(x - cb.pMin.x)];
          d.coveredPixels += cv == 0;
          cv = 1;
        }
        const int tx = (x - sb.pMin.x) / 16, ty = (y - sb.pMin.y) / 16;
        if (x >= sb.pMin.x && y >= sb.pMin.y && tx < d.tilesX && ty < d.tilesY)
          ++d.tileCounts[size_t(ty) * size_t(d.tilesX) + size_t(tx)];
      }
    }, [](const Record&, float*, size_t, int) {});
    d.samples += c.samples.size();
    d.splats += c.splats.size();
  }
  d.sampleInvalid = std::move(tally.samples);
  d.splatInvalid = std::move(tally.splats);
  const ReadStats& rs = src->Stats();
  d.bytes = rs.bytes;
  d.blocks = rs.blocks;
  d.truncatedRecordsLost = rs.truncatedRecordsLost;
  d.warnings = rs.warnings;
  // What the records show against the settings info assumed.
  ReconstructOptions o;
  o.film.filter = d.filter.filter;
  const bool splatKnown = d.header.settings && d.header.settings->splatScale;
  o.report.origins.push_back(
      {"filter", d.filter.source == "built-in default" ? SettingSource::Default : SettingSource::Option, ""});
  o.report.origins.push_back({"splat_scale", splatKnown ? SettingSource::Dump : SettingSource::Default, ""});
  Evidence e;
  e.samples = d.samples;
  e.splats = d.splats;
  e.outOfReach = d.sampleInvalid.OutOfReach();
  if (d.any) {
    e.Add(d.pMin[0], d.pMin[1]);
    e.Add(d.pMax[0], d.pMax[1]);
  }
  d.findings = Findings(e, o, d.header, d.croppedPixelBounds, d.sampleBounds);
  return d;
}

static std::string Bounds(const Bounds2i& b) {
  std::ostringstream s;
  s << "x [" << b.pMin.x << ", " << b.pMax.x << ") y [" << b.pMin.y << ", " << b.pMax.y << ")";
  return s.str();
}

std::string InfoText(const DumpInfo& d) {
  std::ostringstream s;
  const Header& h = d.header;
  s << "inputs:           ";
  for (auto& i : d.inputs) {
    const bool quote = i.find_first_of(" \t'\"\\") != std::string::npos;  // names with spaces are quoted
    if (!quote) {
      s << " " << i;
      continue;
    }
    s << " '";
    for (char c : i) s << (c == '\'' ? std::string("'\\''") : std::string(1, c));
    s << "'";
  }
  s << "\nformat:            pbrt sample dump v" << h.version << ", " << d.bytes << " bytes, " << d.blocks
    << " blocks\nresolution:        " << h.fullResolution.x << " x " << h.fullResolution.y << "\ncrop window:       "
    << h.cropWindow[0] << " " << h.cropWindow[1] << " " << h.cropWindow[2] << " " << h.cropWindow[3]
    << " -> croppedPixelBounds " << Bounds(d.croppedPixelBounds) << "\ncolour:            " << ColorSpaceName(h.color)
    << "\nsample bounds:     " << Bounds(d.sampleBounds) << " (filter radius " << d.radius.x << " x " << d.radius.y
    << ")\ncamera samples:    " << d.samples << " (" << d.allZeroL << " with L = 0)";
  if (d.pixels)
    s << ", " << double(d.samples) / double(std::max<int64_t>(1, d.sampleBounds.Area())) << " per sample-bounds pixel";
  s << "\nsplats:            " << d.splats << "\n";
  if (d.any)
    s << "pFilm range:       x [" << d.pMin[0] << ", " << d.pMax[0] << "] y [" << d.pMin[1] << ", " << d.pMax[1]
      << "]\nL range:           [" << d.LMin[0] << ", " << d.LMax[0] << "] [" << d.LMin[1] << ", " << d.LMax[1]
      << "] [" << d.LMin[2] << ", " << d.LMax[2] << "] (finite values)\nweight range:      [" << d.wMin << ", "
      << d.wMax << "]\n";
  for (const auto* st : {&d.sampleInvalid, &d.splatInvalid}) {
    s << (st == &d.sampleInvalid ? "invalid samples:  " : "invalid splats:   ");
    for (int c = 0; c < kInvalidOutside; ++c) s << " " << InvalidClassName(c) << " " << st->count[c];
    s << "\n";
  }
  s << "out of reach:      " << d.sampleInvalid.OutOfReach() << " camera sample"
    << (d.sampleInvalid.OutOfReach() == 1 ? "" : "s") << " whose footprint (radius " << d.radius.x << " x "
    << d.radius.y << ") reaches no pixel of the crop (not invalid; pbrt-v3's float rule, docs/ACCURACY.md)\n";
  uint64_t emptyTiles = 0;
  for (uint64_t t : d.tileCounts) emptyTiles += t == 0;
  s << "coverage:          " << d.coveredPixels << " of " << d.pixels << " cropped pixels hold a sample; "
    << d.tileCounts.size() - emptyTiles << " of " << d.tileCounts.size() << " 16x16 tiles of the sample bounds\n";
  if (d.truncatedRecordsLost) s << "truncated:         " << d.truncatedRecordsLost << " records lost\n";
  s << "filter:            " << DescribeFilter(d.filter.filter) << " (" << d.filter.source << ")\n";
  if (h.settings) {
    s << "settings record:   (what recorded the dump)\n";
    for (const auto& [k, v] : SettingsLines(*h.settings)) s << "  " << k << ": " << v << "\n";
  } else {
    s << "settings record:   none (format v1: the dump does not say what film recorded it; pbrtfilm annotate adds one)\n";
  }
  for (auto& w : d.warnings) s << "warning:           " << w << "\n";
  for (auto& w : d.findings) s << "warning:           " << w << "\n";
  return s.str();
}

std::string InfoJson(const DumpInfo& d) {
  using nlohmann::json;
  json tiles = json::array();
  for (int y = 0; y < d.tilesY; ++y) {
    json row = json::array();
    for (int x = 0; x < d.tilesX; ++x) row.push_back(d.tileCounts[size_t(y) * size_t(d.tilesX) + size_t(x)]);
    tiles.push_back(row);
  }
  json j = {{"schema", "pbrtfilm-info/1"},
            {"inputs", d.inputs},
            {"version", d.header.version},
            {"bytes", d.bytes},
            {"blocks", d.blocks},
            {"resolution", {d.header.fullResolution.x, d.header.fullResolution.y}},
            {"crop_window", d.header.cropWindow},
            {"color", ColorSpaceName(d.header.color)},
            {"cropped_pixel_bounds", BoundsJson(d.croppedPixelBounds)},
            {"sample_bounds", BoundsJson(d.sampleBounds)},
            {"filter_radius", {d.radius.x, d.radius.y}},
            {"samples", d.samples},
            {"splats", d.splats},
            {"samples_all_zero_L", d.allZeroL},
            {"samples_invalid", InvalidJson(d.sampleInvalid)},
            {"samples_out_of_reach", d.sampleInvalid.OutOfReach()},
            {"splats_invalid", InvalidJson(d.splatInvalid)},
            {"truncated_records_lost", d.truncatedRecordsLost},
            {"covered_pixels", d.coveredPixels},
            {"pixels", d.pixels},
            {"tile_origin", {d.sampleBounds.pMin.x, d.sampleBounds.pMin.y}},
            {"tile_sample_counts", tiles},
            {"warnings", d.warnings},
            {"filter", {{"name", FilterName(d.filter.filter.kind)},
                        {"description", DescribeFilter(d.filter.filter)},
                        {"source", d.filter.source}}},
            {"settings", d.header.settings ? json::parse(d.header.settings->text) : json(nullptr)},
            {"settings_unknown_fields", d.header.settings ? d.header.settings->unknown : std::vector<std::string>{}},
            {"findings", d.findings}};
  if (d.any) {
    j["pFilm_range"] = {{"x", {d.pMin[0], d.pMax[0]}}, {"y", {d.pMin[1], d.pMax[1]}}};
    j["L_range"] = {{d.LMin[0], d.LMax[0]}, {d.LMin[1], d.LMax[1]}, {d.LMin[2], d.LMax[2]}};
    j["weight_range"] = {d.wMin, d.wMax};
  } else {  // an empty dump has every key, its ranges null
    j["pFilm_range"] = nullptr;
    j["L_range"] = nullptr;
    j["weight_range"] = nullptr;
  }
  return j.dump(2) + "\n";
}

}  // namespace pbrtfilm
