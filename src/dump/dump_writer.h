// Writes sample dumps in the binary format (docs/SAMPLE_FORMAT.md: version 1,
// or 2 with a settings record or compressed record blocks), as a
// stream of blocks through a checked OutputFile: the file appears under its
// name only when Close succeeds, and every write error is reported.
#pragma once
#include <string>

#include "base/output_file.h"
#include "dump/compress.h"
#include "dump/samples.h"

namespace pbrtfilm {

class BinaryDumpWriter {
 public:
  // Opens the temporary file now (so an unwritable place fails before the work).
  BinaryDumpWriter(const std::string& path, const Header& h, const OutputOptions& opts = {});
  BinaryDumpWriter(const BinaryDumpWriter&) = delete;
  BinaryDumpWriter& operator=(const BinaryDumpWriter&) = delete;
  // One block of `kind` (1 samples, 2 splats); empty blocks are skipped.
  void WriteBlock(uint32_t kind, const Record* recs, size_t n);
  // A block written in pieces, as it was in another dump: its header (kind,
  // count), then exactly `count` records over one or more WriteRecords.
  void BeginBlock(uint32_t kind, uint32_t count);
  void WriteRecords(const Record* recs, size_t n);
  // Replaces the header's settings record: allowed until the first block is
  // written (the header and the record are written then, or at Close).
  void SetSettings(std::shared_ptr<const RecordedSettings> s);
  // Fills in the shard extension (a header opened with h.split.present has
  // room for it; the figures are known only once the whole input is read).
  void SetSplit(const SplitInfo& s);
  // Writes every block as a compressed record block (kind 3, version 2) at
  // zstd `level`: the same records in the same blocks (cut at
  // kMaxPackedRecords, as plain blocks are at 2^20). Allowed until the first
  // block is written.
  void SetCompression(int level);
  // A kind-3 block whose payload was made with PackRecords (on another thread).
  void WritePacked(const std::vector<unsigned char>& payload);
  void Close();  // flush, close, rename into place; throws InputError on failure
  const std::string& Path() const { return out_.Target(); }

 private:
  void WriteHeader();
  void Pack(uint32_t kind, const Record* recs, size_t n);  // writes kind-3 blocks
  void FlushPacked();
  OutputFile out_;
  Header header_;
  bool headerWritten_ = false;
  int level_ = 0;  // 0: plain blocks
  uint32_t pendingKind_ = 0, beginKind_ = 0;
  uint64_t beginLeft_ = 0;  // records still due to the block BeginBlock announced
  RecordVector pending_;
};

}  // namespace pbrtfilm
