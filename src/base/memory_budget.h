// How much memory a run may use, and the check that refuses a run before it
// allocates what it cannot have. The limit is the tightest of
//   - the cgroup memory limit (v2 memory.max, v1 memory.limit_in_bytes, the
//     smallest along the cgroup's ancestors): what a Slurm job or a container gets;
//   - RLIMIT_AS (ulimit -v), less the address space already mapped;
//   - the RAM the kernel reports as available (MemAvailable);
// all as a peak resident size of this process (what it holds now plus what it
// may add).
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pbrtfilm {

struct MemoryLimit {
  uint64_t bytes = UINT64_MAX;  // the peak this process may reach
  std::string what;             // which limit it is ("the cgroup memory limit (4 GiB)")
  bool addressSpace = false;    // RLIMIT_AS: mapped memory counts, touched or not
};
MemoryLimit ProcessMemoryLimit();

// An estimate of a run's peak, by part ("film", "image", ...), plus what the
// process holds when it is made (libraries, buffers).
struct MemoryEstimate {
  uint64_t baseline = 0;
  std::vector<std::pair<std::string, uint64_t>> parts;
  void Add(const std::string& what, uint64_t bytes) { parts.push_back({what, bytes}); }
  uint64_t Total() const;
  uint64_t Part(const std::string& prefix) const;  // the parts whose names begin with it
  std::string Describe() const;  // "film 71 MiB + image 24 MiB + ..."
};

// Throws InputError("WHAT needs X (parts), but this process may use Y (which
// limit); HINT") if the estimate exceeds the limit.
void CheckMemory(const MemoryEstimate& e, const std::string& what, const std::string& hint);

uint64_t CurrentRssBytes();
std::string FormatBytes(uint64_t b);  // "71.3 MiB"

}  // namespace pbrtfilm
