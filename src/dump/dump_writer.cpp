#include "dump/dump_writer.h"

#include <algorithm>
#include <cstring>

#include "dump/dump_settings.h"
#include "base/errors.h"

namespace pbrtfilm {

namespace {

void EncodeSplit(const SplitInfo& s, unsigned char* x) {
  std::memcpy(x, "PFSPLIT1", 8);
  std::memcpy(x + 8, &s.index, 4);
  std::memcpy(x + 12, &s.count, 4);
  std::memcpy(x + 16, &s.sourceHash, 8);
  std::memcpy(x + 24, &s.sourceRecords, 8);
  std::memset(x + 32, 0, 8);
}

}  // namespace

BinaryDumpWriter::BinaryDumpWriter(const std::string& path, const Header& h, const OutputOptions& opts)
    : out_(path, opts), header_(h) {}

void BinaryDumpWriter::SetSettings(std::shared_ptr<const RecordedSettings> s) {
  if (headerWritten_) throw InputError(out_.Target() + ": the settings record must come before the first block");
  header_.settings = std::move(s);
}

// The header and the settings record, before the first block (or at Close).
void BinaryDumpWriter::WriteHeader() {
  if (headerWritten_) return;
  headerWritten_ = true;
  const Header& h = header_;
  const std::string& path = out_.Target();
  unsigned char b[88] = {};
  std::memcpy(b, "PBRTSMP\0", 8);
  // Version 2 only when there is an extension block to write: a dump without
  // one stays readable by every reader of version 1.
  const uint32_t version = h.settings || level_ ? 2 : 1, headerBytes = h.split.present ? 88 : 48, color = uint32_t(h.color),
                 reserved = 0;
  std::memcpy(b + 8, &version, 4);
  std::memcpy(b + 12, &headerBytes, 4);
  std::memcpy(b + 16, &h.fullResolution.x, 4);
  std::memcpy(b + 20, &h.fullResolution.y, 4);
  std::memcpy(b + 24, h.cropWindow.data(), 16);
  std::memcpy(b + 40, &color, 4);
  std::memcpy(b + 44, &reserved, 4);
  if (h.split.present) EncodeSplit(h.split, b + 48);
  out_.Write(b, headerBytes);
  if (h.settings) {  // the settings record, byte for byte as it was read or made
    const std::string& text = h.settings->text;
    if (text.size() > kMaxSettingsBytes)
      throw InputError(path + ": settings record of " + std::to_string(text.size()) + " bytes, more than " +
                       std::to_string(kMaxSettingsBytes));
    const uint32_t head[2] = {kSettingsBlock, uint32_t(text.size())};
    out_.Write(head, sizeof head);
    out_.Write(text.data(), text.size());
  }
}

void BinaryDumpWriter::SetSplit(const SplitInfo& s) {
  if (!headerWritten_) {
    header_.split = s;
    return;
  }
  unsigned char x[40];
  EncodeSplit(s, x);
  out_.WriteAt(x, sizeof x, 48);
}

void BinaryDumpWriter::SetCompression(int level) {
  if (headerWritten_) throw InputError(out_.Target() + ": compression must be chosen before the first block");
  level_ = std::max(1, level);
}

void BinaryDumpWriter::WriteBlock(uint32_t kind, const Record* recs, size_t n) {
  if (n > 0) WriteHeader();
  if (level_) return Pack(kind, recs, n);
  while (n > 0) {
    const uint32_t count = uint32_t(std::min<size_t>(n, 1u << 20));
    const uint32_t head[2] = {kind, count};
    out_.Write(head, sizeof head);
    out_.Write(recs, sizeof(Record) * count);
    recs += count;
    n -= count;
  }
}

void BinaryDumpWriter::BeginBlock(uint32_t kind, uint32_t count) {
  WriteHeader();
  if (level_) {
    if (beginLeft_ > 0) throw InputError(out_.Target() + ": a block begun before the last one was complete");
    beginKind_ = kind;
    beginLeft_ = count;
    return;
  }
  const uint32_t head[2] = {kind, count};
  out_.Write(head, sizeof head);
}

void BinaryDumpWriter::WriteRecords(const Record* recs, size_t n) {
  if (!n) return;
  if (level_) {
    if (n > beginLeft_) throw InputError(out_.Target() + ": more records than the block announced");
    beginLeft_ -= n;
    pendingKind_ = beginKind_;
    while (n > 0) {
      const size_t k = std::min<size_t>(n, kMaxPackedRecords - pending_.size());
      pending_.insert(pending_.end(), recs, recs + k);
      recs += k;
      n -= k;
      if (pending_.size() == kMaxPackedRecords || beginLeft_ == 0) FlushPacked();
    }
    return;
  }
  out_.Write(recs, sizeof(Record) * n);
}

// One compressed block per block, as the plain writer writes them: a block
// is a renderer's unit (pbrt-v3's recorder: one merged FilmTile), which
// --precision pbrt-v3 replays as such; blocks are cut at kMaxPackedRecords.
void BinaryDumpWriter::Pack(uint32_t kind, const Record* recs, size_t n) {
  while (n > 0) {
    const size_t k = std::min<size_t>(n, kMaxPackedRecords);
    WritePacked(PackRecords(kind, recs, k, level_));
    recs += k;
    n -= k;
  }
}

void BinaryDumpWriter::WritePacked(const std::vector<unsigned char>& payload) {
  WriteHeader();
  const uint32_t head[2] = {kPackedBlock, uint32_t(payload.size())};
  out_.Write(head, sizeof head);
  out_.Write(payload.data(), payload.size());
}

// The records of a block begun with BeginBlock, once they are all there (or
// kMaxPackedRecords of them).
void BinaryDumpWriter::FlushPacked() {
  if (pending_.empty()) return;
  Pack(pendingKind_, pending_.data(), pending_.size());
  pending_.clear();
}

void BinaryDumpWriter::Close() {
  WriteHeader();
  if (beginLeft_ > 0)
    throw InputError(out_.Target() + ": the last block lacks " + std::to_string(beginLeft_) +
                     " of the records it announced (nothing written)");
  FlushPacked();
  out_.Commit();
}

}  // namespace pbrtfilm
