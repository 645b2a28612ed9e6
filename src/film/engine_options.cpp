#include "film/engine_options.h"

#include <cstdlib>
#include <string>

#include "base/errors.h"

namespace pbrtfilm {

const char* KernelIsaName(KernelIsa k) { return k == KernelIsa::AVX2 ? "avx2" : "portable"; }

bool KernelIsaAvailable(KernelIsa k) {
  if (k == KernelIsa::Portable) return true;
#if defined(PBRTFILM_HAVE_AVX2_KERNEL)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

KernelIsa BestKernelIsa() { return KernelIsaAvailable(KernelIsa::AVX2) ? KernelIsa::AVX2 : KernelIsa::Portable; }

KernelIsa RequireKernelIsa(KernelIsa k) {
  if (!KernelIsaAvailable(k)) throw UsageError(std::string("kernel ") + KernelIsaName(k) + " is not available here");
  return k;
}

const char* ListingName(Listing l) {
  switch (l) {
    case Listing::Auto: return "auto";
    case Listing::Index: return "index";
    case Listing::Copy: return "copy";
  }
  return "?";
}

namespace {

// The variable's value, or "" when unset.
std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

[[noreturn]] void BadValue(const char* name, const std::string& value, const char* expected) {
  throw UsageError(std::string(name) + "=" + value + " in the environment: expected " + expected);
}

}  // namespace

EngineOptions EngineOptions::FromEnvironment() {
  EngineOptions e;
  const std::string kernel = Env("PBRTFILM_KERNEL");
  if (kernel == "portable") {
    e.kernel = KernelIsa::Portable;
  } else if (kernel == "avx2") {
    if (!KernelIsaAvailable(KernelIsa::AVX2))
      throw UsageError("PBRTFILM_KERNEL=avx2 in the environment: kernel avx2 is not available here");
    e.kernel = KernelIsa::AVX2;
  } else if (!kernel.empty() && kernel != "auto") {
    BadValue("PBRTFILM_KERNEL", kernel, "auto, portable or avx2");
  }
  const std::string listing = Env("PBRTFILM_LISTING");
  if (listing == "index") {
    e.listing = Listing::Index;
  } else if (listing == "copy") {
    e.listing = Listing::Copy;
  } else if (!listing.empty() && listing != "auto") {
    BadValue("PBRTFILM_LISTING", listing, "auto, index or copy");
  }
  const std::string fast = Env("PBRTFILM_FAST_PATHS");
  if (fast == "0") {
    e.fastPaths = false;
  } else if (!fast.empty() && fast != "1") {
    BadValue("PBRTFILM_FAST_PATHS", fast, "0 or 1");
  }
  return e;
}

}  // namespace pbrtfilm
