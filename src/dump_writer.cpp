#include "dump_writer.h"

#include <algorithm>
#include <cstring>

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

BinaryDumpWriter::BinaryDumpWriter(const std::string& path, const Header& h, const OutputOptions& opts) : out_(path, opts) {
  unsigned char b[88] = {};
  std::memcpy(b, "PBRTSMP\0", 8);
  const uint32_t version = 1, headerBytes = h.split.present ? 88 : 48, color = uint32_t(h.color), reserved = 0;
  std::memcpy(b + 8, &version, 4);
  std::memcpy(b + 12, &headerBytes, 4);
  std::memcpy(b + 16, &h.fullResolution.x, 4);
  std::memcpy(b + 20, &h.fullResolution.y, 4);
  std::memcpy(b + 24, h.cropWindow.data(), 16);
  std::memcpy(b + 40, &color, 4);
  std::memcpy(b + 44, &reserved, 4);
  if (h.split.present) EncodeSplit(h.split, b + 48);
  out_.Write(b, headerBytes);
}

void BinaryDumpWriter::SetSplit(const SplitInfo& s) {
  unsigned char x[40];
  EncodeSplit(s, x);
  out_.WriteAt(x, sizeof x, 48);
}

void BinaryDumpWriter::WriteBlock(uint32_t kind, const Record* recs, size_t n) {
  while (n > 0) {
    const uint32_t count = uint32_t(std::min<size_t>(n, 1u << 20));
    const uint32_t head[2] = {kind, count};
    out_.Write(head, sizeof head);
    out_.Write(recs, sizeof(Record) * count);
    recs += count;
    n -= count;
  }
}

void BinaryDumpWriter::Close() { out_.Commit(); }

}  // namespace pbrtfilm
