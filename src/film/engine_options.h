// How the engine runs, not what it computes: the choices the pipeline makes
// on its own (the kernel's instruction set, the form of the tile lists, the
// fast paths), which benchmarks and tests pin. The pixels are the same for
// every value. The CLI and the public API read them once from the
// environment (FromEnvironment) and carry them with the job:
// ReconstructOptions::engine -> TileScheduler -> TileJob.
#pragma once

namespace pbrtfilm {

// The accumulate kernel's two builds (accumulate_kernel.h): the compiler's
// baseline ISA, and AVX2 (x86-64, when the CPU has it). Same bits either way.
enum class KernelIsa { Portable, AVX2 };
const char* KernelIsaName(KernelIsa k);  // "portable", "avx2"
bool KernelIsaAvailable(KernelIsa k);
KernelIsa BestKernelIsa();  // AVX2 when available, else portable
// `k`, or UsageError "kernel avx2 is not available here".
KernelIsa RequireKernelIsa(KernelIsa k);

// How a chunk's tile lists are built (tile_scheduler.h): chosen per chunk
// from the dump's order (Auto), or forced to record indices or to copies of
// the records.
enum class Listing { Auto, Index, Copy };
const char* ListingName(Listing l);  // "auto", "index", "copy"

struct EngineOptions {
  KernelIsa kernel = BestKernelIsa();
  Listing listing = Listing::Auto;
  bool fastPaths = true;  // the kernel's unit-weight path (box filter); off: the general path, same bits

  // PBRTFILM_KERNEL=auto|portable|avx2, PBRTFILM_LISTING=auto|index|copy,
  // PBRTFILM_FAST_PATHS=0|1 (unset or empty: the defaults above). Throws
  // UsageError naming the variable for any other value, and for avx2 on a
  // CPU without it.
  static EngineOptions FromEnvironment();
};

}  // namespace pbrtfilm
