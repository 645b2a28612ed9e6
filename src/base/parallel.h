// The one parallel primitive: N workers pull indices from an atomic counter;
// the first exception (by index, so the report does not depend on timing)
// is carried back to the caller.
#pragma once
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace pbrtfilm {

template <typename Fn>
void ParallelFor(int threads, size_t n, Fn&& fn) {
  if (n == 0) return;
  const size_t workers = std::min(size_t(threads < 1 ? 1 : threads), n);
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  size_t errorIndex = n;
  std::mutex m;
  auto run = [&] {
    for (;;) {
      const size_t i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= n) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lk(m);
        if (i < errorIndex) {
          errorIndex = i;
          error = std::current_exception();
        }
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (size_t w = 1; w < workers; ++w) pool.emplace_back(run);
  run();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace pbrtfilm
