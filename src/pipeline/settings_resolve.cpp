#include "pipeline/settings_resolve.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>

#include "base/errors.h"
#include "scene/pbrt_scene.h"
#include "dump/sample_reader.h"

namespace pbrtfilm {

const char* SettingSourceName(SettingSource s) {
  switch (s) {
    case SettingSource::Dump: return "dump";
    case SettingSource::Scene: return "scene file";
    case SettingSource::Option: return "option";
    default: return "built-in default";
  }
}

namespace {

bool SameFilter(const FilterParams& a, const FilterParams& b) {
  if (a.kind != b.kind || a.radius.x != b.radius.x || a.radius.y != b.radius.y) return false;
  for (const FilterParamSpec& p : SpecOf(a.kind).params)
    if (a.*p.field != b.*p.field) return false;
  return true;
}

std::string CropText(const std::array<float, 4>& c) {
  return FloatText(c[0]) + " " + FloatText(c[1]) + " " + FloatText(c[2]) + " " + FloatText(c[3]);
}

struct Resolver {
  const SettingsInputs& in;
  ReconstructOptions& o;

  bool Given(const std::string& opt) const {
    for (const std::string& g : in.given)
      if (g == opt) return true;
    return false;
  }
  void Record(const std::string& setting, SettingSource s, const std::string& detail) {
    o.report.origins.push_back({setting, s, detail});
  }
  // One setting: the option, else the scene and the dump (which must agree
  // unless --prefer-settings says), else the default already in `value`.
  template <typename T>
  void Pick(const std::string& setting, const std::string& option, const std::optional<T>& scene,
            const std::optional<T>& dump, T& value, const std::function<bool(const T&, const T&)>& same,
            const std::function<std::string(const T&)>& show) {
    if (Given(option)) return Record(setting, SettingSource::Option, option);
    if (scene && dump && !same(*scene, *dump)) {
      if (in.prefer.empty())
        throw InputError(in.sceneFile + ": " + setting + " " + show(*scene) + " differs from the dump's " + show(*dump) +
                         " (" + in.dumpName + "'s settings record): give " + option +
                         ", or --prefer-settings scene|dump to say which one wins");
    }
    const bool useScene = scene && (!dump || in.prefer != "dump");
    if (useScene) {
      value = *scene;
      return Record(setting, SettingSource::Scene, in.sceneFile);
    }
    if (dump) {
      value = *dump;
      return Record(setting, SettingSource::Dump, in.dumpName);
    }
    Record(setting, SettingSource::Default, "");
  }
};

std::string Num(float v) { return std::isinf(v) ? std::string("inf") : FloatText(v); }

}  // namespace

namespace {

// The filter's options: --filter, the radii, each parameter (filters.h) and --sigma.
const std::vector<std::string>& FilterOptions() {
  static const std::vector<std::string> opts = [] {
    std::vector<std::string> v = {"--filter", "--radius", "--xradius", "--yradius"};
    for (const std::string& p : FilterParamOptions()) v.push_back(p);
    return v;
  }();
  return opts;
}

}  // namespace

const std::vector<std::string>& SettingOptions() {
  static const std::vector<std::string> opts = [] {
    std::vector<std::string> v = FilterOptions();
    v.insert(v.end(), {"--crop", "--max-sample-luminance", "--scale", "--splat-scale"});
    return v;
  }();
  return opts;
}

bool IsFilterOption(const std::string& opt) {
  return std::find(FilterOptions().begin(), FilterOptions().end(), opt) != FilterOptions().end();
}

std::optional<FilterParams> ResolveSettings(const SettingsInputs& in, ReconstructOptions& o) {
  Resolver r{in, o};
  o.report.origins.clear();
  o.report.dumpSettings = in.dump;
  const PbrtScene* sc = in.scene;
  const RecordedSettings* d = in.dump.get();
  auto eqF = [](const float& a, const float& b) { return a == b; };
  auto showF = [](const float& v) { return Num(v); };
  // The filter: what the command's filter options build on.
  std::optional<FilterParams> sceneFilter, dumpFilter, base;
  if (sc) sceneFilter = sc->filter;
  if (d && d->filter) dumpFilter = d->filter;
  FilterParams f = o.film.filter;
  r.Pick<FilterParams>("filter", "--filter", sceneFilter, dumpFilter, f, SameFilter,
                       [](const FilterParams& x) { return DescribeFilter(x); });
  if (o.report.origins.back().source == SettingSource::Scene || o.report.origins.back().source == SettingSource::Dump) {
    base = f;
    o.film.filter = f;
  }
  // Crop window: the record's (equal to its header's, checked on reading),
  // or the scene's; a version-1 dump (no record) takes the scene's over its
  // header's, as it always did, and otherwise has its header's.
  std::optional<std::array<float, 4>> sceneCrop = sc ? sc->cropWindow : std::nullopt, dumpCrop;
  if (d && d->cropWindow) dumpCrop = d->cropWindow;
  std::array<float, 4> crop{0.f, 1.f, 0.f, 1.f};
  r.Pick<std::array<float, 4>>("crop_window", "--crop", sceneCrop, dumpCrop, crop,
                               [](const auto& a, const auto& b) { return a == b; }, CropText);
  SettingOrigin& cropOrigin = o.report.origins.back();
  if (cropOrigin.source == SettingSource::Scene) o.film.crop = crop;
  if (cropOrigin.source == SettingSource::Default) cropOrigin = {"crop_window", SettingSource::Dump, in.dumpName + " (header)"};
  std::optional<float> sceneMsl = sc ? sc->maxSampleLuminance : std::nullopt;
  std::optional<float> dumpMsl = d ? d->maxSampleLuminance : std::nullopt;
  if (sc && !sceneMsl && d) sceneMsl = std::numeric_limits<float>::infinity();  // pbrt's default is a setting too
  r.Pick<float>("max_sample_luminance", "--max-sample-luminance", sceneMsl, dumpMsl, o.film.maxSampleLuminance, eqF,
                showF);
  std::optional<float> sceneScale = sc ? sc->scale : std::nullopt, dumpScale = d ? d->scale : std::nullopt;
  if (sc && !sceneScale && d) sceneScale = 1.f;
  r.Pick<float>("scale", "--scale", sceneScale, dumpScale, o.develop.scale, eqF, showF);
  std::optional<float> sceneSplat = sc ? sc->splatScale : std::nullopt, dumpSplat = d ? d->splatScale : std::nullopt;
  r.Pick<float>("splat_scale", "--splat-scale", sceneSplat, dumpSplat, o.develop.splatScale, eqF, showF);
  if (sc && !sceneSplat && !dumpSplat && !r.Given("--splat-scale"))
    throw UsageError(in.sceneFile + ": the splat scale is not in the scene: " + sc->splatScaleWhy);
  // N, the samples per pixel (the splats' share under --spp): the record's, else the scene's sampler's.
  if (!o.film.dumpSpp) {
    if (d && d->samplesPerPixel && *d->samplesPerPixel > 0)
      o.film.dumpSpp = uint64_t(*d->samplesPerPixel);
    else if (sc && sc->samplesPerPixel > 0)
      o.film.dumpSpp = uint64_t(sc->samplesPerPixel);
  }
  // The scene's lines for the summary and the metadata.
  if (sc) {
    o.report.sceneFile = in.sceneFile;
    o.report.sceneResolution = Point2i{sc->xresolution, sc->yresolution};
    auto& out = o.report.sceneSettings;
    out.clear();
    out.push_back("pbrt-v" + std::to_string(sc->pbrtVersion) + " syntax");
    out.push_back("resolution " + std::to_string(sc->xresolution) + " x " + std::to_string(sc->yresolution) +
                  (sc->haveResolution ? "" : " (pbrt's default)"));
    std::string fl = "filter " + DescribeFilter(base ? *base : o.film.filter);
    if (!sc->haveFilter) fl += " (no PixelFilter: pbrt's default box)";
    out.push_back(fl);
    if (sceneCrop) out.push_back(r.Given("--crop") ? "crop window: --crop overrides the scene's" : "crop window " + CropText(*sceneCrop));
    if (sc->maxSampleLuminance)
      out.push_back(r.Given("--max-sample-luminance") ? "max sample luminance: --max-sample-luminance overrides the scene's"
                                                        : "max sample luminance " + Num(*sc->maxSampleLuminance));
    if (sc->scale) out.push_back(r.Given("--scale") ? "scale: --scale overrides the scene's" : "scale " + Num(*sc->scale));
    if (r.Given("--splat-scale"))
      out.push_back("splat scale " + Num(o.develop.splatScale) + " from --splat-scale");
    else if (sceneSplat)
      out.push_back("splat scale " + Num(*sceneSplat) + " = " + sc->splatScaleWhy);
  }
  return base;
}

void ApplyPbrtScene(const PbrtScene& scene, const std::string& file, const std::vector<std::string>& given,
                    ReconstructOptions& o) {
  SettingsInputs in;
  in.scene = &scene;
  in.sceneFile = file;
  in.given = given;
  const bool filterOption = std::any_of(given.begin(), given.end(), IsFilterOption);
  const FilterParams before = o.film.filter;
  ResolveSettings(in, o);
  if (filterOption) o.film.filter = before;
}

void SetFilterOrigin(ReconstructOptions& o, const std::vector<std::string>& given) {
  std::string opts;
  for (const std::string& g : given)
    if (IsFilterOption(g)) opts += (opts.empty() ? "" : ", ") + g;
  for (SettingOrigin& g : o.report.origins)
    if (g.setting == "filter" && !opts.empty() && g.source != SettingSource::Option) {
      // options on top of the scene's or the dump's filter (or the default box)
      g.detail = opts + " on the " + (g.source == SettingSource::Default ? std::string("default") : g.detail) + " filter";
      g.source = SettingSource::Option;
    } else if (g.setting == "filter" && !opts.empty()) {
      g.detail = opts;
    }
  // The scene's filter line: the filter the run uses, and the options that made it so.
  for (std::string& line : o.report.sceneSettings)
    if (line.rfind("filter ", 0) == 0) {
      const std::string noFilter = " (no PixelFilter: pbrt's default box)";
      const bool none = line.find(noFilter) != std::string::npos;
      line = "filter " + DescribeFilter(o.film.filter) + (none ? noFilter : "");
      if (!opts.empty()) line += " (" + opts + " from the command line)";
    }
}

namespace {

// A stream opened once, before the run, and handed to it (stdin, a FIFO).
struct OpenedStream {
  std::unique_ptr<SampleSource> src;
};

}  // namespace

Header ProbeInputs(ReadOptions& read) {
  if (read.source) return read.source(ReaderOptions{})->GetHeader();  // the API's records
  bool reopenable = true;
  for (const std::string& p : read.inputs) {
    struct stat st {};
    if (p == "-" || ::stat(p.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) reopenable = false;
  }
  ReaderOptions ro;
  ro.allowTruncated = read.allowTruncated;
  if (reopenable) {
    // read again by the run: one-record chunks, so that a JSON parser stops
    // right after the header instead of parsing chunks nobody takes
    ReaderOptions once = ro;
    once.chunkRecords = 1;
    return OpenDumps(read.inputs, once)->GetHeader();
  }
  auto held = std::make_shared<OpenedStream>();
  held->src = OpenDumps(read.inputs, ro);
  const Header h = held->src->GetHeader();
  read.source = [held](const ReaderOptions& r) -> std::unique_ptr<SampleSource> {
    if (!held->src) throw InputError("the input stream was read once already (stdin and FIFOs cannot be read twice)");
    held->src->SetChunking(r);
    return std::move(held->src);
  };
  return h;
}

std::vector<std::string> Findings(const Evidence& e, const ReconstructOptions& o, const Header& h,
                                  const Bounds2i& cpb, const Bounds2i& sb) {
  std::vector<std::string> out;
  const auto& origins = o.report;
  auto pct = [](uint64_t n, uint64_t of) {
    std::ostringstream s;
    s.precision(3);
    s << 100.0 * double(n) / double(std::max<uint64_t>(1, of)) << "%";
    return s.str();
  };
  if (e.splats && origins.Origin("splat_scale") == SettingSource::Default)
    out.push_back(std::to_string(e.splats) + " splat" + (e.splats == 1 ? "" : "s") +
                  " added with the built-in splat scale 1, but renderers that splat scale them (pbrt-v3's bdpt by 1 / "
                  "samples per pixel, mlt by b / mutations per pixel): state it with --splat-scale S, --pbrt-scene "
                  "SCENE, or a dump that records it (pbrtfilm annotate)");
  if (e.outOfReach && origins.Origin("filter") == SettingSource::Default && e.haveExtent) {
    const double reach = std::max({double(cpb.pMin.x) - e.lo.x, double(cpb.pMin.y) - e.lo.y,
                                   double(e.hi.x) - cpb.pMax.x, double(e.hi.y) - cpb.pMax.y});
    const double px = std::ceil(reach);  // (a double: a wild sample reaches past any int)
    std::ostringstream s;
    s << e.outOfReach << " camera samples (" << pct(e.outOfReach, e.samples)
      << ") are out of reach of the assumed filter (" << DescribeFilter(o.film.filter)
      << ", the built-in default; its sample bounds x [" << sb.pMin.x << ", " << sb.pMax.x << ") y [" << sb.pMin.y
      << ", " << sb.pMax.y << ")): they reach " << FloatText(float(reach)) << " pixel" << (reach == 1 ? "" : "s")
      << " beyond the " << (cpb.Width() == h.fullResolution.x && cpb.Height() == h.fullResolution.y ? "image" : "crop")
      << ", as far as pbrt samples for a filter of radius between " << FloatText(float(px - 0.5)) << " and "
      << FloatText(float(px + 0.5)) << "; state the filter with --filter and --radius, or --pbrt-scene SCENE";
    out.push_back(s.str());
  }
  const bool fullCrop = h.cropWindow == std::array<float, 4>{0.f, 1.f, 0.f, 1.f} && !o.film.crop &&
                        origins.Origin("filter") == SettingSource::Default;
  if (fullCrop && e.haveExtent && e.samples >= 16) {
    const float m = 1.f + std::max(o.film.filter.radius.x, o.film.filter.radius.y);
    if (e.lo.x > cpb.pMin.x + m || e.lo.y > cpb.pMin.y + m || e.hi.x < cpb.pMax.x - m || e.hi.y < cpb.pMax.y - m) {
      std::ostringstream s;
      s << "the camera samples cover only x [" << FloatText(e.lo.x) << ", " << FloatText(e.hi.x) << "] y ["
        << FloatText(e.lo.y) << ", " << FloatText(e.hi.y) << "] of the " << h.fullResolution.x << " x "
        << h.fullResolution.y << " film, whose crop window is the whole image: a cropped render? state it with "
        << "--crop x0 x1 y0 y1 (pixels no sample reaches develop to 0)";
      out.push_back(s.str());
    }
  }
  return out;
}

}  // namespace pbrtfilm
