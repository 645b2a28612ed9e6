#include "image/image_info.h"
#include "dump/compress.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "base/errors.h"
#include "image/image_writer.h"
#include "base/memory_budget.h"
#include "image/oiio_module.h"

namespace pbrtfilm {

bool LooksLikeDump(const std::string& path) {
  struct stat st {};
  if (path == "-" || stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return true;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return true;
  unsigned char b[64];
  const size_t n = std::fread(b, 1, sizeof b, f);
  std::fclose(f);
  if (n == 0) return true;  // empty: the dump reader's message
  auto starts = [&](const char* magic, size_t len) { return n >= len && std::memcmp(b, magic, len) == 0; };
  if (starts("PBRTSMP", 7)) return true;
  // compressed (gzip, zstd, xz, bzip2): the dump reader names the decompressor
  if (StreamFormatOf(b, n)) return true;
  size_t i = starts("\xef\xbb\xbf", 3) ? 3 : 0;  // a byte order mark
  while (i < n && (b[i] == ' ' || b[i] == '\t' || b[i] == '\n' || b[i] == '\r')) ++i;
  return i < n && b[i] == '{';
}

std::optional<nlohmann::json> ReadImageInfo(const std::string& path) {
  auto fn = reinterpret_cast<PbrtfilmOiioImageInfoFn>(OiioModuleFunction("pbrtfilm_oiio_image_info", "info " + path));
  const MemoryLimit lim = ProcessMemoryLimit();
  const uint64_t rss = CurrentRssBytes();
  std::string json;
  char err[1024] = "";
  const int rc = fn(path.c_str(), lim.bytes > rss ? lim.bytes - rss : 0, &json, err, sizeof err);
  if (rc == 3) return std::nullopt;
  if (rc != 0) throw InputError(err);
  return nlohmann::json::parse(json);
}

namespace {

std::string WindowText(const nlohmann::json& w) {
  const int x = w["x"], y = w["y"], wd = w["width"], h = w["height"];
  char buf[128];
  std::snprintf(buf, sizeof buf, "x [%d, %d) y [%d, %d) (%d x %d)", x, x + wd, y, y + h, wd, h);
  return buf;
}

std::string Number(const nlohmann::json& v) {
  if (v.is_null()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", v.get<double>());
  return buf;
}

}  // namespace

std::string ImageInfoText(const nlohmann::json& j) {
  std::string o;
  auto line = [&](const char* key, const std::string& value) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%-17s", (std::string(key) + ":").c_str());
    o += buf + value + "\n";
  };
  const auto& ch = j["channels"];
  std::string names;
  for (const auto& c : ch) names += (names.empty() ? "" : ", ") + c["name"].get<std::string>();
  line("image", j["file"].get<std::string>());
  line("format", j["format"].get<std::string>() + ", " + std::to_string(j["size"][0].get<int>()) + " x " +
                     std::to_string(j["size"][1].get<int>()) + ", " + std::to_string(ch.size()) + " channels (" +
                     names + ")");
  line("data window", WindowText(j["data_window"]));
  line("display window", WindowText(j["display_window"]));
  if (j["partial_film"].get<bool>())
    line("partial film", "yes: raw accumulators (reconstruct --partial), not an image; 'pbrtfilm develop " +
                             j["file"].get<std::string>() + " -o OUT' develops it");
  line("non-finite", std::to_string(j["nan"].get<long long>()) + " NaN, " + std::to_string(j["inf"].get<long long>()) +
                         " Inf values");
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %-12s %-7s %14s %14s %14s %10s %10s\n", "channel", "type", "min", "max", "mean",
                "NaN", "Inf");
  o += std::string("channels:\n") + buf;
  for (const auto& c : ch) {
    std::snprintf(buf, sizeof buf, "  %-12s %-7s %14s %14s %14s %10lld %10lld\n", c["name"].get<std::string>().c_str(),
                  c["type"].get<std::string>().c_str(), Number(c["min"]).c_str(), Number(c["max"]).c_str(),
                  Number(c["mean"]).c_str(), c["nan"].get<long long>(), c["inf"].get<long long>());
    o += buf;
  }
  o += "metadata:" + std::string(j["metadata"].empty() ? " none\n" : "\n");
  for (const auto& kv : j["metadata"].items()) o += "  " + kv.key() + ": " + kv.value().get<std::string>() + "\n";
  return o;
}

}  // namespace pbrtfilm
