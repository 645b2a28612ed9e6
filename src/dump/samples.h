// What a dump holds (docs/SAMPLE_FORMAT.md, versions 1 and 2).
#pragma once
#include <array>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "base/color.h"
#include "base/geometry.h"

namespace pbrtfilm {

// pbrtfilm's header extension of a shard written by `pbrtfilm split` (bytes
// 48..87 of a binary header with header_bytes >= 88, docs/SAMPLE_FORMAT.md):
// which shard of how many, and the records hash and count of the whole input
// it was cut from. Readers that follow the contract skip it.
struct SplitInfo {
  bool present = false;
  uint32_t index = 0, count = 0;
  uint64_t sourceHash = 0, sourceRecords = 0;
};

struct RecordedSettings;  // dump_settings.h

// Version 2's extension blocks (docs/SAMPLE_FORMAT.md): u32 kind, u32 payload
// bytes, payload. Kinds 3..127 are critical (a reader that does not know one
// must refuse the dump), 128..255 ancillary (hold no records; may be skipped).
constexpr uint32_t kFirstExtensionBlock = 3;
constexpr uint32_t kSettingsBlock = 128;                 // the settings record, a JSON object; the first block
constexpr uint32_t kMaxSettingsBytes = 1u << 20;

struct Header {
  uint32_t version = 1;                                   // 2 when the dump has extension blocks (a settings record)
  Point2i fullResolution;                                 // pbrt xresolution, yresolution
  std::array<float, 4> cropWindow = {0.f, 1.f, 0.f, 1.f};  // x_min, x_max, y_min, y_max (NDC)
  ColorSpace color = ColorSpace::RGB;
  SplitInfo split;                                        // binary shards only
  // The settings record (version 2): what film recorded the dump; null when
  // the dump does not say.
  std::shared_ptr<const RecordedSettings> settings;
};

// One record, exactly the 24-byte binary layout: f32 px, py, L0, L1, L2, weight.
// A camera sample goes through the filter; a splat goes to the pixel Floor(p).
// Plain data (no initialisers), so a reader can grow a chunk without first
// zeroing memory it is about to overwrite.
struct Record {
  float px, py;
  float L[3];
  float weight;
};
static_assert(sizeof(Record) == 24, "Record must match the dump layout");
static_assert(std::is_trivial<Record>::value, "Record must stay trivial");

// Large buffers (>= 2 MiB: chunks, the sorted records, images) come from
// anonymous mmap with transparent huge pages requested: their first touch
// costs one page fault per 2 MiB instead of one per 4 KiB.
void* AllocateLarge(size_t bytes);
void FreeLarge(void* p, size_t bytes) noexcept;

// An allocator that default-initialises (leaves trivial types uninitialised)
// on resize, instead of value-initialising (zeroing) them; large blocks as
// AllocateLarge.
template <typename T>
struct DefaultInitAllocator : std::allocator<T> {
  using value_type = T;
  template <typename U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <typename U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  T* allocate(size_t n) { return static_cast<T*>(AllocateLarge(n * sizeof(T))); }
  void deallocate(T* p, size_t n) noexcept { FreeLarge(p, n * sizeof(T)); }
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using RecordVector = std::vector<Record, DefaultInitAllocator<Record>>;

// A bounded batch of records in dump order. Indices are 0-based positions of
// the first record of each kind in the whole input stream (all inputs together).
// Where a run of a chunk's records came from, for messages: records
// [first, first + count) of the kind's vector start at byte `offset` of the
// input (binary), or are elements offset, offset + 1, ... of the JSON array
// "samples"/"splats" (json).
struct RecordSpan {
  uint32_t kind;  // 1 samples, 2 splats
  bool json;
  size_t first, count;
  uint64_t offset;
  uint64_t block = 0;  // binary: the block the records belong to (1-based in their input); JSON: 0
  uint64_t blockRecords = 0;  // binary: the record count of that whole block (its header's)
};

// A compressed record block (kind 3) whose records a chunk holds but has not
// decoded yet: its frame is frames[frameAt, frameAt + frameBytes), its
// records go to samples or splats (kind) from index `first`. The reader
// leaves them so (ReaderOptions::deferDecode) for the run's workers to
// decode, block by block, beside the other work (sample_reader.h DecodeBlock).
struct PendingBlock {
  uint32_t kind;
  uint32_t count;
  size_t first;
  size_t frameAt, frameBytes;
  std::string file;  // for a decoding error: "FILE:OFFSET: block N: compressed block: ..."
  uint64_t offset, block;
};

struct SampleChunk {
  RecordVector samples;
  RecordVector splats;
  std::vector<RecordSpan> spans;
  std::vector<PendingBlock> pending;  // empty once decoded
  std::vector<unsigned char> frames;
  uint64_t firstSample = 0;
  uint64_t firstSplat = 0;
  uint32_t input = 0;  // which input of a multi-input stream the records come from
  // With half buffers on (sample_select.h): per camera sample, the half it
  // goes to (0 or 1, its index within its pixel modulo 2); empty otherwise.
  std::vector<uint8_t> half;
  // With --spp (sample_select.h), which leaves records out: each kept
  // record's index in the whole stream, the records left out counted; empty
  // otherwise (then it is firstSample + i, firstSplat + i).
  std::vector<uint64_t> sampleIndex, splatIndex;
  uint64_t SampleIndex(size_t i) const { return sampleIndex.empty() ? firstSample + i : sampleIndex[i]; }
  uint64_t SplatIndex(size_t i) const { return splatIndex.empty() ? firstSplat + i : splatIndex[i]; }
  void Clear() {
    samples.clear();
    splats.clear();
    half.clear();
    sampleIndex.clear();
    splatIndex.clear();
    spans.clear();
    pending.clear();
    frames.clear();
  }
  // "FILE:OFFSET" or "FILE: samples[12]" for record i of `kind`, or FILE alone.
  std::string Where(const std::string& file, uint32_t kind, size_t i) const;
  size_t Size() const { return samples.size() + splats.size(); }
};

// An order-independent hash of records: the sum (mod 2^64) of a 64-bit mix of
// each record's 24 bytes and its kind (1 camera sample, 2 splat). The hash of
// a union is the sum of the hashes, whatever the order or the chunking, so the
// shards of a dump add up to the dump (partial-film provenance, docs/MERGING.md).
uint64_t RecordsHash(uint32_t kind, const Record* recs, size_t n);
inline uint64_t ChunkHash(const SampleChunk& c) {
  return RecordsHash(1, c.samples.data(), c.samples.size()) + RecordsHash(2, c.splats.data(), c.splats.size());
}
std::string HashHex(uint64_t h);  // 16 hex digits

// Gives both vectors of an empty chunk room for `records` without copying.
// Large buffers are lazily faulted mmaps, so unused capacity costs address
// space, not memory.
inline void ReserveChunk(SampleChunk& c, size_t records) {
  for (RecordVector* v : {&c.samples, &c.splats}) {
    if (v->capacity() >= records) continue;
    RecordVector().swap(*v);
    v->reserve(records);
  }
}

}  // namespace pbrtfilm
