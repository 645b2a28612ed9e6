#include "dump/dump_settings.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "scene/pbrt_scene.h"

namespace pbrtfilm {

namespace {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

// The fields of version 2's record, in the documented order.
const char* const kFields[] = {"renderer", "full_resolution", "crop_window", "filter", "splat_scale",
                               "splat_scale_from", "scale", "max_sample_luminance", "samples_per_pixel",
                               "sampler", "integrator", "scene_file"};

// A recorded string as reports show it: one line, control characters escaped.
std::string Shown(const std::string& v) {
  std::string out;
  for (unsigned char ch : v) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "\\x%02X", ch);
    out += ch < 0x20 || ch == 0x7f ? std::string(hex) : std::string(1, char(ch));
  }
  return out;
}

std::string TypeName(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  return "an object";
}

struct Checker {
  std::string where;
  [[noreturn]] void Fail(const std::string& path, const std::string& msg) const {
    throw InputError(where + ": " + path + ": " + msg);
  }
  std::string String(const json& v, const std::string& path) const {
    if (!v.is_string()) Fail(path, "expected a string, found " + TypeName(v));
    const std::string s = v.get<std::string>();
    if (s.size() > 4096) Fail(path, "string longer than 4096 bytes");
    return s;
  }
  float Float(const json& v, const std::string& path) const {
    if (!v.is_number()) Fail(path, "expected a number, found " + TypeName(v));
    const double d = v.get<double>();
    if (!std::isfinite(float(d))) Fail(path, "number " + FloatText(float(d)) + " is not a finite float");
    return float(d);
  }
  long long Integer(const json& v, const std::string& path) const {
    if (!v.is_number_integer()) Fail(path, "expected an integer, found " + (v.is_number() ? std::string("a fraction") : TypeName(v)));
    if (v.is_number_unsigned() && v.get<unsigned long long>() > (1ull << 62)) Fail(path, "integer out of range");
    return v.get<long long>();
  }
};

FilterParams ParseFilter(const json& f, const Checker& c, RecordedSettings& s) {
  if (!f.is_object()) c.Fail("filter", "expected an object, found " + TypeName(f));
  if (!f.contains("name")) c.Fail("filter", "missing key \"name\"");
  s.filterName = c.String(f["name"], "filter.name");
  const bool v4 = s.PbrtV4Names();
  FilterKind kind;
  try {
    kind = ParseFilterKind(s.filterName);  // the name or alias ("lanczos")
  } catch (const UsageError&) {
    c.Fail("filter.name", "unknown filter \"" + Shown(s.filterName) + "\" (" + FilterNameList(false) + ")");
  }
  FilterParams fp = PbrtDefaultFilterParams(kind, v4);
  const char* const* radii = v4 ? kPbrtV4RadiusNames : kPbrtV3RadiusNames;
  const std::string xr = radii[0], yr = radii[1];
  for (const auto& [key, value] : f.items()) {
    const std::string path = "filter." + key;
    if (key == "name") continue;
    if (key == xr) {
      fp.radius.x = c.Float(value, path);
    } else if (key == yr) {
      fp.radius.y = c.Float(value, path);
    } else if (const FilterParamSpec* p = FindPbrtParam(kind, key, v4)) {
      if (v4 && p->fromPbrtV4) {  // pbrt-v4's sigma: the double recorded, converted once
        const double v = value.is_number() ? value.get<double>() : 0;
        c.Float(value, path);
        if (!(v > 0)) c.Fail(path, "must be positive");
        fp.*p->field = p->fromPbrtV4(v);
      } else {
        fp.*p->field = c.Float(value, path);
      }
    } else {
      s.unknown.push_back(path);
    }
  }
  try {
    ValidateFilterParams(fp);
  } catch (const UsageError& e) {
    c.Fail("filter", e.what());
  }
  return fp;
}

// A float as JSON: the double of its shortest decimal, so that the text reads
// "0.1" and parses back to the same float.
ojson Number(float v) { return std::strtod(FloatText(v).c_str(), nullptr); }

}  // namespace

RecordedSettings ParseSettings(const std::string& text, const std::string& where) {
  const Checker c{where};
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    std::string w = e.what();
    const auto p = w.find("] ");
    // nlohmann quotes the bytes it last read: shown escaped, so the message is one line of valid UTF-8
    std::string shown;
    for (unsigned char ch : (p == std::string::npos ? w : w.substr(p + 2)).substr(0, 240)) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", ch);
      shown += ch < 0x20 || ch >= 0x7f ? std::string(hex) : std::string(1, char(ch));
    }
    throw InputError(where + ": malformed JSON: " + shown);
  }
  if (!j.is_object()) throw InputError(where + ": expected a JSON object, found " + TypeName(j));
  RecordedSettings s;
  s.text = text;
  // The renderer first: it decides the names of the filter's parameters.
  if (j.contains("renderer")) {
    const json& r = j["renderer"];
    if (!r.is_object()) c.Fail("renderer", "expected an object {\"name\", \"version\"}, found " + TypeName(r));
    for (const auto& [key, value] : r.items()) {
      if (key == "name")
        s.renderer = c.String(value, "renderer.name");
      else if (key == "version")
        s.rendererVersion = c.String(value, "renderer.version");
      else
        s.unknown.push_back("renderer." + key);
    }
  }
  for (const auto& [key, v] : j.items()) {
    if (key == "renderer") continue;
    if (key == "full_resolution") {
      if (!v.is_array() || v.size() != 2) c.Fail(key, "expected an array of 2 integers");
      const long long w = c.Integer(v[0], key + "[0]"), h = c.Integer(v[1], key + "[1]");
      if (w < 1 || h < 1 || w > (1 << 20) || h > (1 << 20))
        c.Fail(key, std::to_string(w) + " x " + std::to_string(h) + " is not a resolution (1 .. 2^20 per axis)");
      s.fullResolution = Point2i{int(w), int(h)};
    } else if (key == "crop_window") {
      if (!v.is_array() || v.size() != 4) c.Fail(key, "expected an array of 4 numbers");
      std::array<float, 4> cw{};
      for (int i = 0; i < 4; ++i) cw[i] = c.Float(v[i], key + "[" + std::to_string(i) + "]");
      s.cropWindow = cw;
    } else if (key == "filter") {
      s.filter = ParseFilter(v, c, s);
    } else if (key == "splat_scale") {
      s.splatScale = c.Float(v, key);
    } else if (key == "splat_scale_from") {
      s.splatScaleFrom = c.String(v, key);
    } else if (key == "scale") {
      s.scale = c.Float(v, key);
    } else if (key == "max_sample_luminance") {
      s.maxSampleLuminance = v.is_null() ? std::numeric_limits<float>::infinity() : c.Float(v, key);
      if (!(*s.maxSampleLuminance > 0)) c.Fail(key, "must be positive (null: no clamp)");
    } else if (key == "samples_per_pixel") {
      s.samplesPerPixel = c.Integer(v, key);
      if (*s.samplesPerPixel < 1) c.Fail(key, "must be at least 1");
    } else if (key == "sampler") {
      s.sampler = c.String(v, key);
    } else if (key == "integrator") {
      s.integrator = c.String(v, key);
    } else if (key == "scene_file") {
      s.sceneFile = c.String(v, key);
    } else {
      s.unknown.push_back(key);
    }
  }
  return s;
}

RecordedSettings MakeSettings(const SettingsValues& v) {
  ojson j = ojson::object();
  if (!v.renderer.empty() || !v.rendererVersion.empty()) {
    j["renderer"] = ojson::object();
    j["renderer"]["name"] = v.renderer;
    if (!v.rendererVersion.empty()) j["renderer"]["version"] = v.rendererVersion;
  }
  if (v.fullResolution) j["full_resolution"] = {v.fullResolution->x, v.fullResolution->y};
  if (v.cropWindow) {
    j["crop_window"] = ojson::array();
    for (float x : *v.cropWindow) j["crop_window"].push_back(Number(x));
  }
  if (!v.filterName.empty()) {
    ojson f = ojson::object();
    f["name"] = v.filterName;
    for (const auto& [name, value] : v.filterParameters) f[name] = value;
    j["filter"] = f;
  }
  if (v.splatScale) j["splat_scale"] = Number(*v.splatScale);
  if (!v.splatScaleFrom.empty()) j["splat_scale_from"] = v.splatScaleFrom;
  if (v.scale) j["scale"] = Number(*v.scale);
  if (v.maxSampleLuminance)
    j["max_sample_luminance"] = std::isinf(*v.maxSampleLuminance) ? ojson(nullptr) : Number(*v.maxSampleLuminance);
  if (v.samplesPerPixel) j["samples_per_pixel"] = *v.samplesPerPixel;
  if (!v.sampler.empty()) j["sampler"] = v.sampler;
  if (!v.integrator.empty()) j["integrator"] = v.integrator;
  if (!v.sceneFile.empty()) j["scene_file"] = v.sceneFile;
  return ParseSettings(j.dump(), "settings");
}

RecordedSettings SettingsFromScene(const PbrtScene& sc, const std::string& sceneFile) {
  SettingsValues v;
  const bool v4 = sc.pbrtVersion == 4;
  v.renderer = v4 ? "pbrt-v4" : "pbrt-v3";
  v.fullResolution = Point2i{sc.xresolution, sc.yresolution};
  v.cropWindow = sc.cropWindow ? *sc.cropWindow : std::array<float, 4>{0.f, 1.f, 0.f, 1.f};
  const FilterParams& f = sc.filter;
  // pbrt-v4 names its Lanczos-windowed sinc "sinc", as pbrt-v3 does.
  v.filterName = FilterName(f.kind);
  const char* const* radii = v4 ? kPbrtV4RadiusNames : kPbrtV3RadiusNames;
  v.filterParameters.push_back({radii[0], std::strtod(FloatText(f.radius.x).c_str(), nullptr)});
  v.filterParameters.push_back({radii[1], std::strtod(FloatText(f.radius.y).c_str(), nullptr)});
  for (const FilterParamSpec& p : SpecOf(f.kind).params) {
    const float value = f.*p.field;
    if (v4 && p.toPbrtV4)
      v.filterParameters.push_back({p.pbrtV4Name, p.toPbrtV4(double(value))});
    else
      v.filterParameters.push_back({v4 ? p.pbrtV4Name : p.pbrtV3Name, std::strtod(FloatText(value).c_str(), nullptr)});
  }
  v.splatScale = sc.splatScale;
  v.splatScaleFrom = sc.splatScaleWhy;
  v.scale = sc.scale.value_or(1.f);
  if (!v4) v.maxSampleLuminance = sc.maxSampleLuminance.value_or(std::numeric_limits<float>::infinity());
  v.samplesPerPixel = sc.samplesPerPixel;
  v.sampler = sc.sampler;
  v.integrator = sc.integrator;
  const size_t slash = sceneFile.find_last_of('/');
  v.sceneFile = slash == std::string::npos ? sceneFile : sceneFile.substr(slash + 1);
  return MakeSettings(v);
}

std::vector<std::pair<std::string, std::string>> SettingsLines(const RecordedSettings& s) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!s.renderer.empty() || !s.rendererVersion.empty())
    out.push_back({"renderer", Shown(s.renderer) + (s.rendererVersion.empty() ? "" : " " + Shown(s.rendererVersion))});
  if (s.fullResolution)
    out.push_back({"full_resolution", std::to_string(s.fullResolution->x) + " x " + std::to_string(s.fullResolution->y)});
  if (s.cropWindow) {
    const auto& c = *s.cropWindow;
    out.push_back({"crop_window", FloatText(c[0]) + " " + FloatText(c[1]) + " " + FloatText(c[2]) + " " + FloatText(c[3])});
  }
  if (s.filter) out.push_back({"filter", DescribeFilter(*s.filter) + " (\"" + Shown(s.filterName) + "\")"});
  if (s.splatScale) out.push_back({"splat_scale", FloatText(*s.splatScale)});
  if (!s.splatScaleFrom.empty()) out.push_back({"splat_scale_from", Shown(s.splatScaleFrom)});
  if (s.scale) out.push_back({"scale", FloatText(*s.scale)});
  if (s.maxSampleLuminance)
    out.push_back({"max_sample_luminance", std::isinf(*s.maxSampleLuminance) ? "none" : FloatText(*s.maxSampleLuminance)});
  if (s.samplesPerPixel) out.push_back({"samples_per_pixel", std::to_string(*s.samplesPerPixel)});
  if (!s.sampler.empty()) out.push_back({"sampler", Shown(s.sampler)});
  if (!s.integrator.empty()) out.push_back({"integrator", Shown(s.integrator)});
  if (!s.sceneFile.empty()) out.push_back({"scene_file", Shown(s.sceneFile)});
  if (!s.unknown.empty()) {
    std::string u;
    for (const std::string& k : s.unknown) u += (u.empty() ? "" : ", ") + Shown(k);
    out.push_back({"unknown fields (kept)", u});
  }
  return out;
}

std::string FirstDifference(const RecordedSettings& a, const RecordedSettings& b) {
  const auto la = SettingsLines(a), lb = SettingsLines(b);
  auto find = [](const std::vector<std::pair<std::string, std::string>>& l, const std::string& k) -> std::string {
    for (const auto& kv : l)
      if (kv.first == k) return kv.second;
    return "(not recorded)";
  };
  std::vector<std::string> keys(std::begin(kFields), std::end(kFields));
  keys.push_back("unknown fields (kept)");
  for (const std::string& k : keys) {
    const std::string va = find(la, k), vb = find(lb, k);
    if (va != vb) return k + ": " + va + " vs " + vb;
  }
  if (json::parse(a.text) != json::parse(b.text)) return "unknown fields: their values differ";
  return "";
}

}  // namespace pbrtfilm
