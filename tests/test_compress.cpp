// Compressed dumps (src/dump/compress.h): the byte-plane codec, the compressed
// record block (kind 3) and gzip / zstd streams, read back bit for bit; every
// truncation and corruption is an InputError, never fewer records.
#include <catch2/catch.hpp>

#include <zlib.h>
#include <zstd.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "dump/compress.h"
#include "dump/dump_settings.h"
#include "dump/dump_writer.h"
#include "base/errors.h"
#include "dump/sample_reader.h"
#include "test_util.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

Header Hd() {
  Header h;
  h.fullResolution = {64, 48};
  return h;
}

// Records with every kind of float: NaN with payloads, infinities, -0,
// denormals, and ordinary jittered samples.
std::vector<Record> Awkward(size_t n, uint32_t seed) {
  std::vector<Record> v = RandomSamples({{0, 0}, {64, 48}}, n, seed);
  const uint32_t bits[] = {0x7fc00001u, 0xffc12345u, 0x7f800000u, 0xff800000u, 0x80000000u, 0x00000001u, 0x807fffffu};
  for (size_t i = 0; i < v.size(); i += 7) {
    std::memcpy(&v[i].L[i % 3], &bits[(i / 7) % 7], 4);
    std::memcpy(&v[i].weight, &bits[(i / 7 + 3) % 7], 4);
  }
  return v;
}

bool SameBytes(const std::vector<Record>& a, const std::vector<Record>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Record)) == 0);
}

struct Read {
  std::vector<Record> samples, splats;
  ReadStats stats;
};

// Deferred: compressed blocks come out pending and are decoded here, as a
// run's workers do (ReaderOptions::deferDecode, DecodeBlock), in reverse
// order to show that the blocks of a chunk do not depend on each other.
Read ReadBytes(const std::string& name, const std::string& bytes, size_t chunk = 100, bool allowTruncated = false,
               bool deferred = false) {
  ReaderOptions o;
  o.chunkRecords = chunk;
  o.allowTruncated = allowTruncated;
  o.deferDecode = deferred;
  auto src = OpenDump(ByteInput::FromMemory(name, bytes.data(), bytes.size()), o);
  Read r;
  SampleChunk c;
  while (src->Next(c)) {
    REQUIRE(c.Size() <= chunk);
    if (!deferred) REQUIRE(c.pending.empty());
    for (size_t i = c.pending.size(); i-- > 0;) DecodeBlock(c, i);
    r.samples.insert(r.samples.end(), c.samples.begin(), c.samples.end());
    r.splats.insert(r.splats.end(), c.splats.begin(), c.splats.end());
  }
  r.stats = src->Stats();
  return r;
}

std::string ErrorOfBytes(const std::string& name, const std::string& bytes, bool allowTruncated = false,
                         bool deferred = false) {
  try {
    ReadBytes(name, bytes, 100, allowTruncated, deferred);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string ReadFileBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// As the zstd tool writes it: with the content checksum (zstd --no-check
// leaves it out, and then a corrupt literal cannot be told from data).
std::string Zstd(const std::string& s, int level = 3) {
  std::string out(ZSTD_compressBound(s.size()), '\0');
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 1);
  const size_t r = ZSTD_compress2(c, &out[0], out.size(), s.data(), s.size());
  ZSTD_freeCCtx(c);
  REQUIRE(!ZSTD_isError(r));
  out.resize(r);
  return out;
}

std::string Gzip(const std::string& s) {
  z_stream z{};
  REQUIRE(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::string out(deflateBound(&z, uLong(s.size())) + 64, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(s.data()));
  z.avail_in = uInt(s.size());
  z.next_out = reinterpret_cast<Bytef*>(&out[0]);
  z.avail_out = uInt(out.size());
  REQUIRE(deflate(&z, Z_FINISH) == Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

// A kind-3 dump written by BinaryDumpWriter: samples, then splats.
std::string PackedDump(const std::vector<Record>& samples, const std::vector<Record>& splats, size_t piece = 333) {
  const std::string p = TempPath("packed.bin");
  BinaryDumpWriter w(p, Hd());
  w.SetCompression(kDefaultPackLevel);
  for (size_t i = 0; i < samples.size(); i += piece)
    w.WriteBlock(1, samples.data() + i, std::min(piece, samples.size() - i));
  w.WriteBlock(2, splats.data(), splats.size());
  w.Close();
  return ReadFileBytes(p);
}

// The offsets of the blocks of a binary dump (after its 48-byte header).
std::vector<size_t> BlockOffsets(const std::string& d) {
  std::vector<size_t> at;
  for (size_t off = 48; off + 8 <= d.size();) {
    at.push_back(off);
    uint32_t kind, count;
    std::memcpy(&kind, &d[off], 4);
    std::memcpy(&count, &d[off + 4], 4);
    off += 8 + (kind >= 3 ? size_t(count) : size_t(count) * sizeof(Record));
  }
  return at;
}

}  // namespace

TEST_CASE("byte planes and the compressed block round-trip bit for bit", "[reader][compress]") {
  for (size_t n : {size_t(1), size_t(2), size_t(255), size_t(256), size_t(257), size_t(5000)}) {
    const std::vector<Record> v = Awkward(n, uint32_t(n));
    std::vector<unsigned char> planes(n * sizeof(Record));
    RecordsToPlanes(v.data(), n, planes.data());
    // byte j of record i is at j * n + i
    const auto* b = reinterpret_cast<const unsigned char*>(v.data());
    CHECK(planes[0] == b[0]);
    CHECK(planes[n * 23 + (n - 1)] == b[(n - 1) * 24 + 23]);
    CHECK(planes[n * 5 + n / 2] == b[(n / 2) * 24 + 5]);
    std::vector<Record> back(n);
    PlanesToRecords(planes.data(), n, back.data());
    CHECK(SameBytes(v, back));
    for (uint32_t kind : {1u, 2u}) {
      const std::vector<unsigned char> payload = PackRecords(kind, v.data(), n);
      const PackedHeader ph = ReadPackedHeader(payload.data());
      CHECK(ph.layout == 1);
      CHECK(ph.kind == kind);
      CHECK(ph.count == n);
      CHECK(PackedHeaderProblem(ph, payload.size()) == "");
      std::vector<Record> out(n);
      std::vector<unsigned char> scratch;
      CHECK(UnpackRecords(payload.data() + kPackedHeaderBytes, payload.size() - kPackedHeaderBytes, uint32_t(n),
                          out.data(), scratch) == "");
      CHECK(SameBytes(v, out));
      // a count that is not the frame's is refused
      if (n > 1)
        CHECK_THAT(UnpackRecords(payload.data() + kPackedHeaderBytes, payload.size() - kPackedHeaderBytes,
                                 uint32_t(n - 1), out.data(), scratch),
                   Catch::Contains("expected " + std::to_string((n - 1) * 24)));
    }
  }
  // Byte planes compress jittered samples better than the records as they are.
  const std::vector<Record> v = RandomSamples({{0, 0}, {64, 48}}, 20000, 3);
  std::string raw(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(Record));
  CHECK(PackRecords(1, v.data(), v.size()).size() < Zstd(raw).size());
}

TEST_CASE("a kind-3 dump reads as the records that were written", "[reader][compress]") {
  const std::vector<Record> s = Awkward(2000, 5), sp = Awkward(300, 6);
  const std::string d = PackedDump(s, sp);
  uint32_t version;
  std::memcpy(&version, &d[8], 4);
  CHECK(version == 2);
  for (bool deferred : {false, true})
    for (size_t chunk : {size_t(1), size_t(7), size_t(100), size_t(333), size_t(700), size_t(5000)}) {
      INFO("chunk " << chunk << (deferred ? ", decoded by the consumer" : ""));
      const Read r = ReadBytes("packed.bin", d, chunk, false, deferred);
      CHECK(SameBytes(r.samples, s));
      CHECK(SameBytes(r.splats, sp));
      CHECK(r.stats.blocks == 8);  // one compressed block per block written: 7 of samples, 1 of splats
    }
  // And with a settings record first (the writer keeps it uncompressed).
  const std::string p = TempPath("packed-settings.bin");
  Header h = Hd();
  auto rec = std::make_shared<RecordedSettings>();
  rec->text = "{\"renderer\": {\"name\": \"test\"}}";
  h.settings = rec;
  {
    BinaryDumpWriter w(p, h);
    w.SetCompression(1);
    w.WriteBlock(1, s.data(), s.size());
    w.Close();
  }
  const std::string ds = ReadFileBytes(p);
  uint32_t first;
  std::memcpy(&first, &ds[48], 4);
  CHECK(first == kSettingsBlock);
  CHECK(SameBytes(ReadBytes("ps.bin", ds).samples, s));
  // Blocks longer than a compressed block may be are cut, records kept in order.
  const std::vector<Record> many = RandomSamples({{0, 0}, {64, 48}}, kMaxPackedRecords + 10, 9);
  const std::string dm = PackedDump(many, {}, many.size());
  const Read rm = ReadBytes("many.bin", dm, 1 << 20);
  CHECK(SameBytes(rm.samples, many));
  CHECK(rm.stats.blocks == 2);
  CHECK(SameBytes(ReadBytes("many.bin", dm, 1 << 20, false, true).samples, many));
}

TEST_CASE("deferred decoding: whole blocks that fit are left to the consumer", "[reader][compress]") {
  const std::vector<Record> s = Awkward(2000, 15), sp = Awkward(300, 16);
  const std::string d = PackedDump(s, sp);  // blocks of 333 samples (the last 2000 - 6 * 333), then 300 splats
  ReaderOptions o;
  o.chunkRecords = 700;
  o.deferDecode = true;
  auto src = OpenDump(ByteInput::FromMemory("packed.bin", d.data(), d.size()), o);
  SampleChunk c;
  std::vector<size_t> sizes, pending;
  std::vector<Record> got;
  while (src->Next(c)) {
    sizes.push_back(c.Size());
    pending.push_back(c.pending.size());
    for (const PendingBlock& b : c.pending) CHECK(b.count <= 333);
    DecodeBlocks(c);
    CHECK(c.pending.empty());
    got.insert(got.end(), c.samples.begin(), c.samples.end());
  }
  // Whole blocks while they fit (a third of 333 does not; the last 2 do), none cut.
  CHECK(sizes == std::vector<size_t>{666, 666, 668, 300});
  CHECK(pending == std::vector<size_t>{2, 2, 3, 1});
  CHECK(SameBytes(got, s));
  // A block larger than the chunk is decoded by the reader and handed out in
  // pieces, as without deferring.
  o.chunkRecords = 100;
  src = OpenDump(ByteInput::FromMemory("packed.bin", d.data(), d.size()), o);
  got.clear();
  while (src->Next(c)) {
    for (const PendingBlock& b : c.pending) CHECK(b.count == 2);  // only the last block of samples fits
    DecodeBlocks(c);
    CHECK(c.Size() <= 100);
    got.insert(got.end(), c.samples.begin(), c.samples.end());
  }
  CHECK(SameBytes(got, s));
  // A decoding error names the block's frame, whichever thread decodes it.
  const std::vector<size_t> at = BlockOffsets(d);
  std::string bad = d;
  bad[at[1] + 8 + 16 + 7] ^= 0x40;
  const std::string e = ErrorOfBytes("packed.bin", bad, false, true);
  CHECK_THAT(e, Catch::StartsWith("packed.bin:" + std::to_string(at[1] + 24) + ": block 2: compressed block: "));
}

TEST_CASE("gzip and zstd streams read as the dump inside them", "[reader][compress]") {
  const std::vector<Record> s = Awkward(3000, 7), sp = Awkward(100, 8);
  const std::string raw = BinaryDump(Hd(), s, sp, 700);
  const std::string packed = PackedDump(s, sp);
  for (const std::string* inner : {&raw, &packed}) {
    // two zstd frames and two gzip members, one after the other, read as one
    const size_t half = inner->size() / 2;
    const std::string z2 = Zstd(inner->substr(0, half)) + Zstd(inner->substr(half), 9);
    const std::string g2 = Gzip(inner->substr(0, half)) + Gzip(inner->substr(half));
    for (const std::string& c : {Zstd(*inner), Gzip(*inner), z2, g2}) {
      const Read r = ReadBytes("c.bin", c, 64);
      CHECK(SameBytes(r.samples, s));
      CHECK(SameBytes(r.splats, sp));
    }
  }
  // A compressed JSON dump too (detection happens below both readers).
  const std::string json = JsonDump(Hd(), RandomSamples({{0, 0}, {64, 48}}, 10, 2));
  CHECK(ReadBytes("j.json.zst", Zstd(json)).samples.size() == 10);
  CHECK(ReadBytes("j.json.gz", Gzip(json)).samples.size() == 10);
  // Errors in the records name their offset in the decompressed stream.
  std::string bad = BinaryHeader(Hd()) + BinaryBlock(1, {s[0]});
  bad += std::string("\x09\0\0\0\0\0\0\0", 8);
  CHECK(ErrorOfBytes("bad.bin.zst", Zstd(bad)) == "bad.bin.zst:80: block 2: unknown kind 9, expected 1 (samples) or 2 (splats)");
  CHECK(ErrorOfBytes("bad.bin.gz", Gzip(bad)) == "bad.bin.gz:80: block 2: unknown kind 9, expected 1 (samples) or 2 (splats)");
  // Compressed twice, and the formats pbrtfilm does not decode.
  CHECK_THAT(ErrorOfBytes("twice.gz.zst", Zstd(Gzip(raw))), Catch::Contains("twice.gz.zst:0: compressed twice (gzip"));
  CHECK(ErrorOfBytes("d.xz", std::string("\xfd" "7zXZ\0\0\x04", 8)) ==
        "d.xz:0: compressed input (xz): decompress with xzcat and read from -");
}

TEST_CASE("a truncated compressed stream is an error at every cut", "[reader][compress]") {
  const std::vector<Record> s = Awkward(400, 11);
  const std::string raw = BinaryDump(Hd(), s, {}, 150);
  const std::string packed = PackedDump(s, {}, 150);
  for (const std::string* inner : {&raw, &packed}) {
    for (const std::string& c : {Zstd(*inner), Gzip(*inner)}) {
      const bool gz = c[0] == '\x1f';
      for (size_t cut = 1; cut < c.size(); cut += (cut < 64 ? 1 : 13)) {
        for (bool allow : {false, true}) {
          const std::string e = ErrorOfBytes("t.bin.z", c.substr(0, cut), allow);
          INFO("cut " << cut << " of " << c.size() << (allow ? " (allow truncated)" : ""));
          // the decoder's error or the dump reader's, never a shorter read
          const bool decoder = e.find(" (compressed ") != std::string::npos &&
                               e.find(gz ? ": gzip: " : ": zstd: ") != std::string::npos;
          CHECK((decoder || e.rfind("t.bin.z:", 0) == 0));
          CHECK(e != "no error");
        }
      }
      // the cut at the very end of the stream reads in full
      CHECK(SameBytes(ReadBytes("full", c).samples, s));
    }
  }
  const std::string z = Zstd(raw);
  CHECK_THAT(ErrorOfBytes("t.zst", z.substr(0, z.size() - 3)),
             Catch::StartsWith("t.zst:") && Catch::EndsWith(" (compressed " + std::to_string(z.size() - 3) +
                                                            "): zstd: the input ends inside a compressed frame "
                                                            "(truncated compressed stream)"));
}

TEST_CASE("corrupt compressed data is an error, never other records", "[reader][compress]") {
  const std::vector<Record> s = Awkward(400, 12);
  const std::string raw = BinaryDump(Hd(), s, {}, 150);
  const std::string packed = PackedDump(s, {}, 150);
  for (const std::string* inner : {&raw, &packed}) {
    for (const std::string& c : {Zstd(*inner), Gzip(*inner)}) {
      for (size_t at = 0; at < c.size(); at += 5) {
        std::string bad = c;
        bad[at] = char(bad[at] ^ 0x5a);
        INFO("byte " << at << " of " << c.size());
        try {
          const Read r = ReadBytes("x", bad);
          // a flip the checksum cannot see would still have to give the same records
          CHECK(SameBytes(r.samples, s));
        } catch (const InputError&) {
        }
      }
    }
  }
}

TEST_CASE("kind-3 blocks: truncation at every block and corruption are errors", "[reader][compress]") {
  const std::vector<Record> s = Awkward(900, 13), sp = Awkward(50, 14);
  const std::string p = TempPath("k3.bin");
  {
    BinaryDumpWriter w(p, Hd());
    w.SetCompression(3);
    for (size_t i = 0; i < s.size(); i += 300) {
      w.WriteBlock(1, s.data() + i, 300);
      w.WriteBlock(2, sp.data(), sp.size());  // kinds alternate: one block each
    }
    w.Close();
  }
  const std::string d = ReadFileBytes(p);
  const std::vector<size_t> at = BlockOffsets(d);
  REQUIRE(at.size() == 6);
  for (size_t k = 0; k < at.size(); ++k) {
    const size_t end = k + 1 < at.size() ? at[k + 1] : d.size();
    // cut at the block's start (complete dump of k blocks), in its header, in
    // its sub-header, in its frame
    for (size_t cut : {at[k] + 3, at[k] + 8 + 5, at[k] + 8 + 16 + 3, (at[k] + end) / 2, end - 1}) {
      INFO("block " << k + 1 << " cut at " << cut);
      for (bool deferred : {false, true}) {
        const std::string e = ErrorOfBytes("k3.bin", d.substr(0, cut), false, deferred);
        CHECK_THAT(e, Catch::StartsWith("k3.bin:"));
        CHECK(e != "no error");
        // --allow-truncated keeps the whole blocks before the cut, and says what was lost
        const Read r = ReadBytes("k3.bin", d.substr(0, cut), 400, true, deferred);
        CHECK(r.samples.size() == 300 * ((k + 1) / 2));
        CHECK(r.stats.warnings.size() == 1);
      }
    }
  }
  // The sub-header's fields are checked.
  auto patched = [&](size_t off, uint32_t v) {
    std::string b = d;
    std::memcpy(&b[off], &v, 4);
    return ErrorOfBytes("k3.bin", b);
  };
  const std::string b1 = "k3.bin:" + std::to_string(at[0] + 8) + ": block 1: compressed block: ";
  CHECK(patched(at[0] + 8, 2) == b1 + "layout 2 unknown to this version (expected 1, byte planes)");
  CHECK(patched(at[0] + 12, 5) == b1 + "record kind 5, expected 1 (samples) or 2 (splats)");
  CHECK(patched(at[0] + 16, 0) == b1 + "record count 0, expected 1 .. 1048576");
  CHECK(patched(at[0] + 20, 1) == b1 + "reserved field 1, expected 0");
  CHECK_THAT(patched(at[0] + 16, 299),
             Catch::Contains("block 1: compressed block: zstd: the frame holds 7200 bytes, expected 7176 (299 records)"));
  CHECK(patched(at[0] + 4, 3) == "k3.bin:" + std::to_string(at[0] + 4) +
                                     ": block 1: compressed block: 3 payload bytes, fewer than its 16-byte sub-header");
  // Every flipped byte of a frame is caught (the frame has a checksum) or
  // gives the same records.
  for (size_t off = at[0] + 24; off < at[1]; off += 3) {
    std::string b = d;
    b[off] = char(b[off] ^ 0x21);
    try {
      const Read r = ReadBytes("k3.bin", b);
      CHECK(SameBytes(r.samples, s));
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::StartsWith("k3.bin:" + std::to_string(at[0] + 24) + ": block 1: compressed block: "));
    }
  }
  // In a version-1 file kind 3 is an unknown kind, as before.
  std::string v1 = d;
  v1[8] = 1;
  CHECK_THAT(ErrorOfBytes("v1.bin", v1), Catch::Contains("block 1: unknown kind 3"));
}

TEST_CASE("a compressed block written in pieces is one block; a short one is refused", "[reader][compress]") {
  const std::vector<Record> s = Awkward(100, 15);
  const std::string p = TempPath("pieces.bin");
  {
    BinaryDumpWriter w(p, Hd());
    w.SetCompression(3);
    w.BeginBlock(1, 100);
    w.WriteRecords(s.data(), 40);
    w.WriteRecords(s.data() + 40, 60);
    w.BeginBlock(2, 10);
    w.WriteRecords(s.data(), 10);
    w.Close();
  }
  const Read r = ReadBytes("pieces.bin", ReadFileBytes(p));
  CHECK(SameBytes(r.samples, s));
  CHECK(r.splats.size() == 10);
  CHECK(r.stats.blocks == 2);
  const std::string q = TempPath("short.bin");
  BinaryDumpWriter w(q, Hd());
  w.SetCompression(3);
  w.BeginBlock(1, 100);
  w.WriteRecords(s.data(), 40);
  CHECK_THROWS_WITH(w.BeginBlock(1, 5), Catch::Contains("a block begun before the last one was complete"));
  CHECK_THROWS_WITH(w.WriteRecords(s.data(), 61), Catch::Contains("more records than the block announced"));
  CHECK_THROWS_WITH(w.Close(), Catch::Contains("lacks 60 of the records it announced"));
}
