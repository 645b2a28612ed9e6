#include "samples.h"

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

}  // namespace pbrtfilm
