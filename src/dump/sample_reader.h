// Streaming readers for sample dumps: binary v1 and JSON, from files or stdin
// ("-"). A reader hands out chunks of at most `chunkRecords` records, so
// memory stays bounded whatever the size of the dump. The encoding is detected
// from the content ('{' -> JSON, "PBRTSMP\0" -> binary), not the file name;
// gzip and zstd input (whole-stream compression) is decoded on the way in.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <atomic>

#include "dump/samples.h"

namespace pbrtfilm {

struct ReaderOptions {
  size_t chunkRecords = 1 << 18;
  // When set, the binary reader takes its chunk size from here at every
  // chunk (the consumer may grow it while reading goes on).
  const std::atomic<size_t>* liveChunkRecords = nullptr;
  bool allowTruncated = false;  // keep the complete records of a cut-off dump
  // Compressed record blocks that fit in the chunk are read but not decoded:
  // the chunk lists them (SampleChunk::pending) and the consumer decodes them
  // (DecodeBlock), on its workers. Off: Next hands out decoded records.
  bool deferDecode = false;
};

// Decodes pending block i of the chunk into its records (any thread; blocks
// of one chunk in parallel). Throws InputError naming the file and block.
void DecodeBlock(SampleChunk& chunk, size_t i);
// Every pending block of the chunk, on this thread; then none is pending.
void DecodeBlocks(SampleChunk& chunk);

// Counts a reader keeps about what it read (for reports and metadata).
struct ReadStats {
  uint64_t bytes = 0;
  uint64_t blocks = 0;
  uint64_t truncatedRecordsLost = 0;  // only with allowTruncated
  std::vector<std::string> warnings;
};

// One input of a stream, as the partial film's provenance records it.
struct InputInfo {
  std::string name;
  uint64_t bytes = 0;  // 0 when unknown (a pipe)
  SplitInfo split;     // when the input is a shard of `pbrtfilm split`
};

class SampleSource {
 public:
  virtual ~SampleSource() = default;
  virtual const Header& GetHeader() const = 0;
  // Fills `chunk` (cleared first) with the next records; false at the end.
  // Throws InputError naming the file and offset / JSON path on bad data.
  virtual bool Next(SampleChunk& chunk) = 0;
  virtual const ReadStats& Stats() const = 0;
  virtual std::string Name() const = 0;
  // Total bytes of input, when known (regular files); 0 otherwise.
  virtual uint64_t TotalBytes() const { return 0; }
  virtual uint64_t BytesRead() const { return Stats().bytes; }
  // The inputs, in stream order (SampleChunk::input indexes them).
  virtual std::vector<InputInfo> Inputs() const { return {InputInfo{Name(), TotalBytes(), GetHeader().split}}; }
  // A source opened before its consumer (a stream whose header was read
  // first) takes the consumer's chunk sizes for the chunks still to come.
  virtual void SetChunking(const ReaderOptions&) {}
};

// Opens one dump (path or "-" for stdin) and reads and validates its header.
std::unique_ptr<SampleSource> OpenDump(const std::string& path, const ReaderOptions& opts);

class ByteInput;
class StreamDecoder;
enum class StreamCodec;
// The same from an opened input (a file, stdin or memory, see ByteInput).
std::unique_ptr<SampleSource> OpenDump(std::unique_ptr<ByteInput> in, const ReaderOptions& opts);

// Several dumps read as one stream; their headers must agree.
std::unique_ptr<SampleSource> OpenDumps(const std::vector<std::string>& paths, const ReaderOptions& opts);

// Checks a header's fields; `where` prefixes the error ("file:16" or "file: resolution").
void ValidateHeader(const Header& h, const std::string& file, bool json);
// The settings record against the header it came with: its full_resolution
// and crop_window, where given, must be the header's. `where` prefixes errors.
void CheckSettingsAgainstHeader(const Header& h, const std::string& where);

// Implementation detail shared by the two readers.
class ByteInput;
std::unique_ptr<SampleSource> OpenBinaryDump(std::unique_ptr<ByteInput> in, const ReaderOptions& opts);
std::unique_ptr<SampleSource> OpenJsonDump(std::unique_ptr<ByteInput> in, const ReaderOptions& opts);

// A file or stdin, read with large buffered reads; knows its name and offset.
// The buffer is filled with one read() at a time, so a pipe hands over what
// has arrived instead of waiting for a full buffer: a reader can judge the
// first bytes of a pipe whose writer has not finished (or never will).
class ByteInput {
 public:
  static std::unique_ptr<ByteInput> Open(const std::string& path);
  // Reads from memory that outlives the input (fuzzers, tests).
  static std::unique_ptr<ByteInput> FromMemory(const std::string& name, const void* data, size_t size);
  ~ByteInput();
  // From here on hands out the decompressed stream: the input (nothing
  // consumed yet) is gzip or zstd. Offset() counts decompressed bytes, Size()
  // is 0 (unknown); a corrupt or truncated stream throws from the reads.
  void StartDecoding(StreamCodec c);
  bool Decoding() const { return bool(dec_); }
  uint64_t CompressedSize() const { return compressedSize_; }
  ByteInput(const ByteInput&) = delete;
  ByteInput& operator=(const ByteInput&) = delete;
  // Reads up to n bytes; returns the count (short only at end of input).
  // Waits until n bytes are there (large reads go straight into dst).
  size_t Read(void* dst, size_t n);
  // Looks at the next bytes without consuming them (n <= kPeekMax); waits
  // only until n bytes are there.
  size_t Peek(void* dst, size_t n);
  // The byte i places ahead (i < kPeekMax) without consuming anything, or -1
  // at end of input; reads only when that byte has not arrived yet.
  int PeekByte(size_t i);
  // Consumes and hands out what is buffered (reading once if nothing is):
  // valid until the next call on this input; 0 at end of input.
  size_t NextBytes(const unsigned char** data);
  static constexpr size_t kPeekMax = 4096;
  uint64_t Offset() const { return offset_; }
  uint64_t Size() const { return size_; }  // 0 if unknown (pipe)
  const std::string& Name() const { return name_; }

 private:
  ByteInput() = default;
  int fd_ = -1;
  bool ownsFd_ = false;
  std::string name_;
  uint64_t offset_ = 0, size_ = 0, compressedSize_ = 0;
  std::vector<unsigned char> buf_;
  std::unique_ptr<StreamDecoder> dec_;
  const unsigned char* mem_ = nullptr;
  size_t memSize_ = 0, memPos_ = 0;
  size_t pos_ = 0, len_ = 0;
  // One read() (whole: until n bytes or end of input), decoded when decoding.
  size_t RawRead(void* dst, size_t n, bool whole);
  size_t SourceRead(void* dst, size_t n, bool whole);  // the file, pipe or memory itself
  bool Fill();  // one read() into the buffer; false at end of input
};

}  // namespace pbrtfilm
