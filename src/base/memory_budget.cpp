#include "base/memory_budget.h"

#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "base/errors.h"

namespace pbrtfilm {

namespace {

// A number from a one-line file ("max" or a missing file: no limit).
uint64_t ReadLimitFile(const std::string& path) {
  std::ifstream f(path);
  std::string s;
  if (!(f >> s) || s == "max") return UINT64_MAX;
  try {
    return std::stoull(s);
  } catch (...) {
    return UINT64_MAX;
  }
}

// The smallest limit in `file` along the cgroup path and its ancestors, under
// `root` (a container may see its own cgroup as the root: try that too).
uint64_t CgroupLimit(const std::string& root, std::string path, const std::string& file) {
  uint64_t best = ReadLimitFile(root + "/" + file);
  while (!path.empty() && path != "/") {
    best = std::min(best, ReadLimitFile(root + path + "/" + file));
    const auto slash = path.find_last_of('/');
    path = slash == std::string::npos ? "" : path.substr(0, slash);
  }
  return best;
}

uint64_t StatusField(const char* key) {  // kB fields of /proc/self/status, in bytes
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(f, line))
    if (line.compare(0, k.size(), k) == 0) return std::stoull(line.substr(k.size())) * 1024;
  return 0;
}

uint64_t MemAvailable() {
  std::ifstream f("/proc/meminfo");
  std::string key;
  uint64_t v = 0;
  std::string unit;
  while (f >> key >> v >> unit)
    if (key == "MemAvailable:") return v * 1024;
  return UINT64_MAX;
}

}  // namespace

uint64_t CurrentRssBytes() { return StatusField("VmRSS"); }

std::string FormatBytes(uint64_t b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = double(b);
  int u = 0;
  while (v >= 1024 && u < 6) {
    v /= 1024;
    ++u;
  }
  char s[32];
  std::snprintf(s, sizeof s, u == 0 ? "%.0f %s" : "%.3g %s", v, units[u]);
  return s;
}

MemoryLimit ProcessMemoryLimit() {
  MemoryLimit m;
  const uint64_t rss = CurrentRssBytes();
  auto consider = [&](uint64_t peak, const std::string& what, bool addressSpace = false) {
    if (peak < m.bytes) {
      m.bytes = peak;
      m.what = what;
      m.addressSpace = addressSpace;
    }
  };
  std::ifstream cg("/proc/self/cgroup");
  std::string line;
  while (std::getline(cg, line)) {
    // "0::/path" (v2) or "4:memory:/path" (v1)
    const auto a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    uint64_t lim = UINT64_MAX;
    if (controllers.empty()) lim = CgroupLimit("/sys/fs/cgroup", path, "memory.max");
    bool v1 = false;
    std::stringstream ss(controllers);
    for (std::string c; std::getline(ss, c, ',');) v1 |= c == "memory";
    if (v1) lim = CgroupLimit("/sys/fs/cgroup/memory", path, "memory.limit_in_bytes");
    if (lim < (uint64_t(1) << 60)) consider(lim, "the cgroup memory limit (" + FormatBytes(lim) + ")");
  }
  struct rlimit rl {};
  if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    const uint64_t mapped = StatusField("VmSize"), lim = uint64_t(rl.rlim_cur);
    consider(rss + (lim > mapped ? lim - mapped : 0), "RLIMIT_AS (ulimit -v " + std::to_string(lim >> 10) + ")", true);
  }
  const uint64_t avail = MemAvailable();
  if (avail != UINT64_MAX) consider(rss + avail, "the available RAM (" + FormatBytes(avail) + ")");
  return m;
}

uint64_t MemoryEstimate::Total() const {
  uint64_t t = baseline;
  for (auto& p : parts) t += p.second;
  return t;
}

uint64_t MemoryEstimate::Part(const std::string& prefix) const {
  uint64_t t = 0;
  for (auto& p : parts)
    if (p.first.rfind(prefix, 0) == 0) t += p.second;
  return t;
}

std::string MemoryEstimate::Describe() const {
  std::string s;
  for (auto& p : parts)
    if (p.second) s += (s.empty() ? "" : " + ") + p.first + " " + FormatBytes(p.second);
  return s;
}

void CheckMemory(const MemoryEstimate& e, const std::string& what, const std::string& hint) {
  const MemoryLimit lim = ProcessMemoryLimit();
  if (e.Total() <= lim.bytes) return;
  throw InputError(what + " needs " + FormatBytes(e.Total()) + " (" + e.Describe() + "), but this process may use " +
                   FormatBytes(lim.bytes) + ", " + lim.what + (hint.empty() ? "" : "; " + hint));
}

}  // namespace pbrtfilm
