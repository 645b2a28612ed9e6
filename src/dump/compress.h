// Compressed dumps (docs/SAMPLE_FORMAT.md "Compressed dumps"):
// - whole-stream gzip and zstd, recognised by their magic and decoded as the
//   bytes arrive (StreamDecoder, used by ByteInput), memory bounded by the
//   decoders' windows;
// - the compressed record block (kind 3, a version-2 extension block): the
//   records of one kind as a count x 24 byte matrix, transposed (24 byte
//   planes: byte b of every record, then byte b + 1, ...) and zstd-compressed,
//   so that equal exponent and sign bytes lie next to each other.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dump/samples.h"

namespace pbrtfilm {

// ------------------------------------------------------- stream compression

enum class StreamCodec { Gzip, Zstd };
const char* StreamCodecName(StreamCodec c);

// The compressed streams a dump may arrive in, told by their first bytes:
// gzip and zstd are decoded as they arrive; xz and bzip2 are named, with the
// tool that decodes them.
struct StreamFormat {
  const char* name;      // "gzip"
  const char* magic;
  size_t magicBytes;
  bool decoded;          // pbrtfilm decodes it (codec); else `tool` does
  StreamCodec codec;
  const char* tool;      // "xzcat"
};
// The stream format whose magic the input starts with, or nullptr. byte(i)
// gives the input's byte i (-1 past its end), asked for only as far as the
// bytes match, so that a pipe need not send more than it has.
const StreamFormat* StreamFormatOf(const std::function<int(size_t)>& byte);
// The same for the first n bytes of a buffer.
const StreamFormat* StreamFormatOf(const unsigned char* bytes, size_t n);

// Decodes one compressed stream (gzip members or zstd frames, one after the
// other) pulled through `pull` (one read: returns what arrived, 0 at the end).
// Decode throws InputError naming `name`, the offset in the decompressed
// stream and the compressed one, on corrupt or truncated input.
class StreamDecoder {
 public:
  using Pull = std::function<size_t(void* dst, size_t n)>;
  static std::unique_ptr<StreamDecoder> Make(StreamCodec c, std::string name, Pull pull);
  virtual ~StreamDecoder() = default;
  // Up to n decompressed bytes (at least one unless at the end of the
  // stream); 0 at its end, after every frame was found complete.
  virtual size_t Decode(unsigned char* dst, size_t n) = 0;
  // Bytes already read from the input before decoding starts (the reader
  // looked at them to recognise the magic): they are decoded first.
  virtual void Prime(const unsigned char* p, size_t n) = 0;
  uint64_t CompressedOffset() const { return consumed_; }
  uint64_t Produced() const { return produced_; }

 protected:
  uint64_t consumed_ = 0, produced_ = 0;
};

// ------------------------------------------------ compressed record block

// Kind 3's payload: a 16-byte sub-header, then one zstd frame.
//   u32 layout   1: the records' bytes transposed into 24 planes (this version)
//   u32 kind     1 camera samples, 2 splats (the records' own block kind)
//   u32 count    records, 1 .. kMaxPackedRecords
//   u32 reserved 0
//   zstd frame   of exactly count * 24 bytes (content size in the frame
//                header, content checksum on)
constexpr uint32_t kPackedBlock = 3;
constexpr uint32_t kPackedLayoutPlanes = 1;
constexpr uint32_t kPackedHeaderBytes = 16;
constexpr uint32_t kMaxPackedRecords = 1u << 20;
constexpr int kDefaultPackLevel = 3;

// Byte planes: planes[j * n + i] = byte j of record i (j < 24), and back.
void RecordsToPlanes(const Record* recs, size_t n, unsigned char* planes);
void PlanesToRecords(const unsigned char* planes, size_t n, Record* recs);

// The whole payload (sub-header and frame) of a block of `n` records.
std::vector<unsigned char> PackRecords(uint32_t kind, const Record* recs, size_t n, int level = kDefaultPackLevel);

// Checks a payload's sub-header; returns the message of what is wrong, or "".
struct PackedHeader {
  uint32_t layout = 0, kind = 0, count = 0, reserved = 0;
};
PackedHeader ReadPackedHeader(const unsigned char* p);
std::string PackedHeaderProblem(const PackedHeader& h, uint64_t payloadBytes);
// The most payload bytes a block of `count` records may have.
uint64_t MaxPackedPayload(uint32_t count);

// Decodes the frame of a payload whose sub-header passed the checks into
// `out` (count records); `scratch` is reused between calls. Returns "" or
// what is wrong ("zstd: ...").
std::string UnpackRecords(const unsigned char* frame, size_t frameBytes, uint32_t count, Record* out,
                          std::vector<unsigned char>& scratch);

}  // namespace pbrtfilm
