#include "dump/samples.h"

#include <cstdio>
#include <cstring>
#include <string>

#include <sys/mman.h>

#include <new>

namespace pbrtfilm {

static constexpr size_t kLargeBytes = size_t(2) << 20;

void* AllocateLarge(size_t bytes) {
  if (bytes < kLargeBytes) return ::operator new(bytes);
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  madvise(p, bytes, MADV_HUGEPAGE);
#endif
  return p;
}

void FreeLarge(void* p, size_t bytes) noexcept {
  if (!p) return;
  if (bytes < kLargeBytes) {
    ::operator delete(p);
    return;
  }
  munmap(p, bytes);
}

std::string SampleChunk::Where(const std::string& file, uint32_t kind, size_t i) const {
  for (const RecordSpan& sp : spans)
    if (sp.kind == kind && i >= sp.first && i < sp.first + sp.count) {
      const uint64_t k = i - sp.first;
      if (sp.json) return file + ": " + (kind == 1 ? "samples[" : "splats[") + std::to_string(sp.offset + k) + "]";
      return file + ":" + std::to_string(sp.offset + k * sizeof(Record));
    }
  return file;
}

static inline uint64_t Mix64(uint64_t z) {  // the splitmix64 finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

uint64_t RecordsHash(uint32_t kind, const Record* recs, size_t n) {
  uint64_t sum = 0;
  for (size_t i = 0; i < n; ++i) {
    uint64_t w[3];
    std::memcpy(w, &recs[i], sizeof w);
    uint64_t h = Mix64(w[0] + 0x9e3779b97f4a7c15ull * kind);
    h = Mix64(h ^ w[1]);
    h = Mix64(h ^ w[2]);
    sum += h;
  }
  return sum;
}

std::string HashHex(uint64_t h) {
  char s[17];
  std::snprintf(s, sizeof s, "%016llx", (unsigned long long)h);
  return s;
}

}  // namespace pbrtfilm
