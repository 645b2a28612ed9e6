#include "dump/sample_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>
#include <set>
#include <sstream>

#include "dump/compress.h"
#include "dump/dump_settings.h"
#include "base/errors.h"
#include "base/memory_budget.h"

namespace pbrtfilm {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the binary dump reader assumes a little-endian host");

// ---------------------------------------------------------------- ByteInput

static constexpr size_t kBufferBytes = 1 << 20;

std::unique_ptr<ByteInput> ByteInput::Open(const std::string& path) {
  std::unique_ptr<ByteInput> in(new ByteInput);
  in->name_ = path == "-" ? std::string("<stdin>") : path;
  if (path == "-") {
    in->fd_ = 0;
  } else {
    in->fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (in->fd_ < 0) throw InputError(path + ": cannot open: " + std::strerror(errno));
    in->ownsFd_ = true;
  }
  struct stat st {};
  if (fstat(in->fd_, &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw InputError(in->name_ + ": is a directory, expected a sample dump");
    if (S_ISREG(st.st_mode)) in->size_ = uint64_t(st.st_size);
  }
  in->buf_.resize(kBufferBytes);
  return in;
}

std::unique_ptr<ByteInput> ByteInput::FromMemory(const std::string& name, const void* data, size_t size) {
  std::unique_ptr<ByteInput> in(new ByteInput);
  in->name_ = name;
  in->mem_ = static_cast<const unsigned char*>(data);
  in->memSize_ = size;
  in->size_ = size;
  in->buf_.resize(std::min<size_t>(kBufferBytes, size + 4096));
  return in;
}

ByteInput::~ByteInput() {
  if (ownsFd_ && fd_ >= 0) ::close(fd_);
}

void ByteInput::StartDecoding(StreamCodec c) {
  if (dec_ || offset_ != 0) throw InputError(name_ + ": internal: decoding started twice or after reading");
  compressedSize_ = size_;
  dec_ = StreamDecoder::Make(c, name_, [this](void* dst, size_t n) { return SourceRead(dst, n, false); });
  dec_->Prime(buf_.data() + pos_, len_ - pos_);  // the bytes looked at for the magic
  pos_ = len_ = 0;
  size_ = 0;  // the decompressed size is not known
  if (buf_.size() < kBufferBytes) buf_.resize(kBufferBytes);
}

size_t ByteInput::RawRead(void* dst, size_t n, bool whole) {
  if (!dec_) return SourceRead(dst, n, whole);
  auto* p = static_cast<unsigned char*>(dst);
  size_t got = 0;
  while (got < n) {
    const size_t k = dec_->Decode(p + got, n - got);
    if (k == 0) break;
    got += k;
    if (!whole) break;
  }
  return got;
}

size_t ByteInput::SourceRead(void* dst, size_t n, bool whole) {
  if (mem_) {
    const size_t k = std::min(n, memSize_ - memPos_);
    std::memcpy(dst, mem_ + memPos_, k);
    memPos_ += k;
    return k;
  }
  size_t got = 0;
  auto* p = static_cast<unsigned char*>(dst);
  while (got < n) {
    ssize_t r = ::read(fd_, p + got, n - got);
    if (r < 0) {
      if (errno == EINTR) continue;
      throw InputError::AtOffset(name_, offset_ + (len_ - pos_) + got,
                                 std::string("read failed: ") + std::strerror(errno));
    }
    if (r == 0) break;
    got += size_t(r);
    if (!whole) break;  // what arrived; a regular file still gives all of n
  }
  return got;
}

bool ByteInput::Fill() {
  if (pos_ > 0 && pos_ < len_) std::memmove(buf_.data(), buf_.data() + pos_, len_ - pos_);
  len_ -= pos_;
  pos_ = 0;
  size_t got = RawRead(buf_.data() + len_, buf_.size() - len_, false);
  len_ += got;
  return got > 0;
}

size_t ByteInput::Read(void* dst, size_t n) {
  auto* p = static_cast<unsigned char*>(dst);
  size_t done = 0;
  while (done < n) {
    if (pos_ < len_) {
      size_t k = std::min(n - done, len_ - pos_);
      std::memcpy(p + done, buf_.data() + pos_, k);
      pos_ += k;
      done += k;
      offset_ += k;
      continue;
    }
    size_t want = n - done;
    if (want >= buf_.size() / 4) {  // large: straight into the caller's memory
      size_t got = RawRead(p + done, want, true);
      done += got;
      offset_ += got;
      break;
    }
    pos_ = len_ = 0;
    if (!Fill()) break;
  }
  return done;
}

size_t ByteInput::Peek(void* dst, size_t n) {
  n = std::min(n, kPeekMax);
  while (len_ - pos_ < n) {
    if (!Fill()) break;
  }
  size_t k = std::min(n, len_ - pos_);
  std::memcpy(dst, buf_.data() + pos_, k);
  return k;
}

int ByteInput::PeekByte(size_t i) {
  if (i >= kPeekMax) return -1;
  while (len_ - pos_ <= i) {
    if (!Fill()) return -1;
  }
  return buf_[pos_ + i];
}

size_t ByteInput::NextBytes(const unsigned char** data) {
  if (pos_ == len_) {
    pos_ = len_ = 0;
    if (!Fill()) {
      *data = nullptr;
      return 0;
    }
  }
  *data = buf_.data() + pos_;
  const size_t k = len_ - pos_;
  pos_ = len_;
  offset_ += k;
  return k;
}

// ----------------------------------------------------------- header checks

namespace {

// Which field is wrong; the readers turn it into an offset or a JSON key.
enum class Field { Version, Resolution, Crop, Color };

struct HeaderProblem {
  bool ok = true;
  Field field = Field::Version;
  std::string message;
};

constexpr int kMaxResolution = 1 << 20;  // per axis: keeps tile indices and sizes in range


HeaderProblem FindHeaderProblem(const Header& h) {
  HeaderProblem p;
  auto bad = [&](Field f, std::string m) {
    p.ok = false;
    p.field = f;
    p.message = std::move(m);
    return p;
  };
  if (h.version != 1 && h.version != 2)
    return bad(Field::Version, "unknown version " + std::to_string(h.version) + ", expected 1 or 2");
  const int W = h.fullResolution.x, H = h.fullResolution.y;
  if (W <= 0 || H <= 0)
    return bad(Field::Resolution, "resolution " + std::to_string(W) + " x " + std::to_string(H) +
                                      ", expected both > 0");
  if (W > kMaxResolution || H > kMaxResolution) {
    double need = double(W) * double(H) * 32.0;  // double RGB + weight per pixel
    return bad(Field::Resolution, "resolution " + std::to_string(W) + " x " + std::to_string(H) +
                                      " is absurd (the film would need " + FormatBytes(need < 1.8e19 ? uint64_t(need) : UINT64_MAX) +
                                      "); at most " + std::to_string(kMaxResolution) + " per axis");
  }
  const auto& c = h.cropWindow;
  for (float v : c)
    if (!(v >= 0.f && v <= 1.f)) {
      std::ostringstream s;
      s << "crop window [" << c[0] << " " << c[1] << " " << c[2] << " " << c[3]
        << "] is outside [0, 1]";
      return bad(Field::Crop, s.str());
    }
  if (!(c[0] < c[1]) || !(c[2] < c[3])) {
    std::ostringstream s;
    s << "crop window [" << c[0] << " " << c[1] << " " << c[2] << " " << c[3]
      << "] is inverted or empty, expected x_min < x_max and y_min < y_max";
    return bad(Field::Crop, s.str());
  }
  // croppedPixelBounds as pbrt-v3 computes it (float product, ceil).
  int x0 = int(std::ceil(W * c[0])), x1 = int(std::ceil(W * c[1]));
  int y0 = int(std::ceil(H * c[2])), y1 = int(std::ceil(H * c[3]));
  if (x1 <= x0 || y1 <= y0) {
    std::ostringstream s;
    s << "crop window [" << c[0] << " " << c[1] << " " << c[2] << " " << c[3]
      << "] covers no pixel of the " << W << " x " << H << " image";
    return bad(Field::Crop, s.str());
  }
  if (h.color != ColorSpace::RGB && h.color != ColorSpace::XYZ)
    return bad(Field::Color, "unknown colour code " + std::to_string(uint32_t(h.color)) +
                                 ", expected 0 (rgb) or 1 (xyz)");
  return p;
}

}  // namespace

void CheckSettingsAgainstHeader(const Header& h, const std::string& where) {
  if (!h.settings) return;
  const RecordedSettings& s = *h.settings;
  if (s.fullResolution && (s.fullResolution->x != h.fullResolution.x || s.fullResolution->y != h.fullResolution.y))
    throw InputError(where + ": full_resolution " + std::to_string(s.fullResolution->x) + " x " +
                     std::to_string(s.fullResolution->y) + " differs from the header's " +
                     std::to_string(h.fullResolution.x) + " x " + std::to_string(h.fullResolution.y));
  if (s.cropWindow && *s.cropWindow != h.cropWindow) {
    const auto& a = *s.cropWindow;
    const auto& b = h.cropWindow;
    throw InputError(where + ": crop_window " + FloatText(a[0]) + " " + FloatText(a[1]) + " " + FloatText(a[2]) + " " +
                     FloatText(a[3]) + " differs from the header's " + FloatText(b[0]) + " " + FloatText(b[1]) + " " +
                     FloatText(b[2]) + " " + FloatText(b[3]));
  }
}

void ValidateHeader(const Header& h, const std::string& file, bool json) {
  HeaderProblem p = FindHeaderProblem(h);
  if (p.ok) return;
  if (json) {
    const char* key = p.field == Field::Version      ? "version"
                      : p.field == Field::Resolution ? "resolution"
                      : p.field == Field::Crop       ? "crop_window"
                                                     : "color";
    throw InputError::AtPath(file, key, p.message);
  }
  uint64_t off = p.field == Field::Version ? 8 : p.field == Field::Resolution ? 16 : p.field == Field::Crop ? 24 : 40;
  throw InputError::AtOffset(file, off, p.message);
}

// ------------------------------------------------------------ binary reader

namespace {

uint32_t U32(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

InputError DecodeError(const PendingBlock& b, const std::string& err) {
  return InputError::AtOffset(b.file, b.offset, "block " + std::to_string(b.block) + ": compressed block: " + err);
}

}  // namespace

void DecodeBlock(SampleChunk& chunk, size_t i) {
  const PendingBlock& b = chunk.pending[i];
  RecordVector& dst = b.kind == 1 ? chunk.samples : chunk.splats;
  thread_local std::vector<unsigned char> scratch;
  const std::string err = UnpackRecords(chunk.frames.data() + b.frameAt, b.frameBytes, b.count, dst.data() + b.first,
                                        scratch);
  if (!err.empty()) throw DecodeError(b, err);
}

void DecodeBlocks(SampleChunk& chunk) {
  for (size_t i = 0; i < chunk.pending.size(); ++i) DecodeBlock(chunk, i);
  chunk.pending.clear();
}

namespace {

class BinaryReader final : public SampleSource {
 public:
  BinaryReader(std::unique_ptr<ByteInput> in, const ReaderOptions& opts)
      : in_(std::move(in)), opts_(opts) {
    ReadHeader();
  }
  const Header& GetHeader() const override { return header_; }
  const ReadStats& Stats() const override { return stats_; }
  std::string Name() const override { return in_->Name(); }
  uint64_t TotalBytes() const override { return in_->Size(); }
  uint64_t BytesRead() const override { return in_->Offset(); }
  void SetChunking(const ReaderOptions& r) override {
    opts_.chunkRecords = r.chunkRecords;
    opts_.liveChunkRecords = r.liveChunkRecords;
  }

  bool Next(SampleChunk& chunk) override {
    chunk.Clear();
    const size_t limit =
        opts_.liveChunkRecords ? opts_.liveChunkRecords->load(std::memory_order_relaxed) : opts_.chunkRecords;
    // Capacity for the whole chunk at once: address space only (the pages
    // are touched as records arrive), and no doubling copies into freshly
    // faulted memory as a chunk fills.
    ReserveChunk(chunk, limit);
    while (!done_ && chunk.Size() < limit) {
      if (left_ == 0 && !ReadBlockHeader()) break;
      if (framed_) {  // a compressed block whose frame is next in the input
        if (opts_.deferDecode && blockRecords_ <= limit) {
          if (blockRecords_ > limit - chunk.Size()) break;  // whole, in the next chunk
          if (!HandOutFrame(chunk)) break;
          continue;
        }
        if (!DecodeFrame()) break;  // here: the caller wants records, or the block outgrows a chunk
      }
      RecordVector& dst = kind_ == 1 ? chunk.samples : chunk.splats;
      size_t n = size_t(std::min<uint64_t>(left_, limit - chunk.Size()));
      size_t old = dst.size();
      dst.resize(old + n);
      if (packed_) {  // a compressed block, decoded when its header was read
        // Messages place record k of the block at the block's offset + 24 k.
        chunk.spans.push_back(RecordSpan{kind_, false, old, n, blockAt_ + packedPos_ * sizeof(Record), block_,
                                         blockRecords_});
        std::memcpy(dst.data() + old, packedRecs_.data() + packedPos_, n * sizeof(Record));
        packedPos_ += n;
        left_ -= n;
        continue;
      }
      chunk.spans.push_back(RecordSpan{kind_, false, old, n, in_->Offset(), block_, blockRecords_});
      size_t got = in_->Read(dst.data() + old, n * sizeof(Record));
      if (got < n * sizeof(Record)) {
        size_t whole = got / sizeof(Record);
        dst.resize(old + whole);
        Truncated(left_ - whole, in_->Offset());
        break;
      }
      left_ -= n;
    }
    stats_.bytes = in_->Offset();
    return chunk.Size() > 0 || !done_;
  }

 private:
  void ReadHeader() {
    unsigned char h[48];
    const std::string& f = in_->Name();
    // The magic byte by byte, as the bytes arrive: a pipe whose first bytes
    // are wrong is refused at once, not after 48 bytes that may never come.
    static const unsigned char kMagic[8] = {'P', 'B', 'R', 'T', 'S', 'M', 'P', 0};
    for (size_t i = 0; i < 8; ++i) {
      const int c = in_->PeekByte(i);
      if (c < 0 && i == 0) throw InputError::AtOffset(f, 0, "empty file, expected a sample dump header");
      if (c != kMagic[i])
        throw InputError::AtOffset(f, 0, "wrong magic, expected \"PBRTSMP\\0\" (not a pbrt sample dump)");
    }
    size_t got = in_->Read(h, 48);
    if (got < 48)
      throw InputError::AtOffset(f, got, "header cut off after " + std::to_string(got) +
                                             " bytes, expected 48");
    header_.version = U32(h + 8);
    if (header_.version != 1 && header_.version != 2)
      throw InputError::AtOffset(f, 8, "unknown version " + std::to_string(header_.version) +
                                           ", expected 1 or 2");
    uint32_t headerBytes = U32(h + 12);
    if (headerBytes < 48)
      throw InputError::AtOffset(f, 12, "header_bytes " + std::to_string(headerBytes) +
                                            " is smaller than the 48-byte version-1 header");
    if (in_->Size() && headerBytes > in_->Size())
      throw InputError::AtOffset(f, 12, "header_bytes " + std::to_string(headerBytes) +
                                            " runs past the end of the file (" +
                                            std::to_string(in_->Size()) + " bytes)");
    std::memcpy(&header_.fullResolution.x, h + 16, 4);
    std::memcpy(&header_.fullResolution.y, h + 20, 4);
    std::memcpy(header_.cropWindow.data(), h + 24, 16);
    header_.color = ColorSpace(U32(h + 40));
    ValidateHeader(header_, f, false);
    // pbrtfilm's shard extension (samples.h SplitInfo), then skip the rest of
    // a grown header of a later minor revision.
    uint64_t skipFrom = 48;
    if (headerBytes >= 88) {
      unsigned char x[40];
      if (in_->Read(x, 40) < 40)
        throw InputError::AtOffset(f, in_->Offset(), "header_bytes " + std::to_string(headerBytes) +
                                                         " runs past the end of the input");
      skipFrom = 88;
      if (std::memcmp(x, "PFSPLIT1", 8) == 0) {
        SplitInfo& sp = header_.split;
        sp.present = true;
        std::memcpy(&sp.index, x + 8, 4);
        std::memcpy(&sp.count, x + 12, 4);
        std::memcpy(&sp.sourceHash, x + 16, 8);
        std::memcpy(&sp.sourceRecords, x + 24, 8);
        if (sp.count == 0 || sp.index >= sp.count)
          throw InputError::AtOffset(f, 56, "shard extension: shard " + std::to_string(sp.index) + " of " +
                                                std::to_string(sp.count) + " is not a shard");
      }
    }
    for (uint64_t skip = headerBytes - skipFrom; skip > 0;) {
      unsigned char tmp[4096];
      size_t k = size_t(std::min<uint64_t>(skip, sizeof tmp));
      if (in_->Read(tmp, k) < k)
        throw InputError::AtOffset(f, in_->Offset(), "header_bytes " + std::to_string(headerBytes) +
                                                         " runs past the end of the input");
      skip -= k;
    }
    // Version 2: a settings record is the first block, read with the header
    // so that the film's settings are known before any record.
    if (header_.version >= 2) {
      unsigned char b[8];
      if (in_->Peek(b, 8) == 8 && U32(b) == kSettingsBlock) {
        const uint64_t at = in_->Offset();
        in_->Read(b, 8);
        ++block_;
        header_.settings = std::make_shared<const RecordedSettings>(ReadSettingsBlock(U32(b + 4), at));
        CheckSettingsAgainstHeader(header_, f + ":" + std::to_string(at) + ": block 1: settings");
      }
    }
    stats_.bytes = in_->Offset();
  }

  // The payload of a settings block (kind 128), parsed.
  RecordedSettings ReadSettingsBlock(uint32_t bytes, uint64_t at) {
    const std::string& f = in_->Name();
    const std::string where = f + ":" + std::to_string(at) + ": block " + std::to_string(block_) + ": settings";
    if (bytes > kMaxSettingsBytes)
      throw InputError(where + ": " + std::to_string(bytes) + " bytes, more than the " +
                       std::to_string(kMaxSettingsBytes) + " a settings record may have");
    std::string text(bytes, '\0');
    if (in_->Read(text.data(), bytes) < bytes)
      throw InputError(where + ": input ends inside the record (" + std::to_string(bytes) + " bytes announced)");
    return ParseSettings(text, where);
  }

  // An extension block (version 2, kind 3..255): `bytes` of payload. Critical
  // kinds (3..127) may hold records, so one this reader does not know is an
  // error; ancillary kinds (129..255) are skipped with a warning.
  void SkipExtension(uint32_t kind, uint64_t bytes, uint64_t at) {
    const std::string& f = in_->Name();
    const std::string block = "block " + std::to_string(block_) + ": ";
    if (kind == kSettingsBlock)
      throw InputError::AtOffset(f, at, block + "a settings record after the first block (it must come first, "
                                                "before every record)");
    if (kind < kSettingsBlock)
      throw InputError::AtOffset(f, at, block + "critical extension kind " + std::to_string(kind) + " (" +
                                            std::to_string(bytes) + " bytes), which this version of pbrtfilm cannot "
                                            "read (a newer writer?): its records cannot be skipped");
    if (in_->Size() && bytes > in_->Size() - in_->Offset())
      throw InputError::AtOffset(f, at, block + "extension kind " + std::to_string(kind) + " announces " +
                                            std::to_string(bytes) + " bytes but only " +
                                            std::to_string(in_->Size() - in_->Offset()) + " remain");
    for (uint64_t left = bytes; left > 0;) {
      unsigned char tmp[4096];
      const size_t k = size_t(std::min<uint64_t>(left, sizeof tmp));
      if (in_->Read(tmp, k) < k)
        throw InputError::AtOffset(f, in_->Offset(), block + "input ends inside extension kind " + std::to_string(kind));
      left -= k;
    }
    if (skippedKinds_.insert(kind).second)
      stats_.warnings.push_back(f + ":" + std::to_string(at) + ": " + block + "ancillary extension kind " +
                                std::to_string(kind) + " (" + std::to_string(bytes) +
                                " bytes) unknown to this version: skipped (it holds no records)");
  }

  bool ReadBlockHeader() {
    for (;;)
      if (auto r = NextBlockHeader()) return *r;
  }

  // One block header: true for a record block, false at the end, nullopt
  // after an extension block that was skipped.
  std::optional<bool> NextBlockHeader() {
    const std::string& f = in_->Name();
    unsigned char b[8];
    uint64_t at = in_->Offset();
    size_t got = in_->Read(b, 8);
    if (got == 0) {
      done_ = true;
      return false;
    }
    if (got < 8) {
      if (opts_.allowTruncated) {
        stats_.warnings.push_back(f + ":" + std::to_string(at) + ": " + std::to_string(got) +
                                  " trailing bytes after the last block ignored");
        done_ = true;
        return false;
      }
      throw InputError::AtOffset(f, at, "trailing garbage: " + std::to_string(got) +
                                            " bytes after the last block, too short for a block header");
    }
    ++block_;
    kind_ = U32(b);
    uint64_t count = U32(b + 4);
    packed_ = framed_ = false;
    if (header_.version >= 2 && kind_ == kPackedBlock) return ReadPackedBlock(count, at);
    if (header_.version >= 2 && kind_ >= 3 && kind_ <= 255) {
      SkipExtension(kind_, count, at);
      return std::nullopt;
    }
    if (kind_ != 1 && kind_ != 2)
      throw InputError::AtOffset(f, at, "block " + std::to_string(block_) + ": unknown kind " +
                                            std::to_string(kind_) + ", expected 1 (samples) or 2 (splats)" +
                                            (header_.version >= 2 ? " or an extension (3 .. 255)" : ""));
    ++stats_.blocks;
    left_ = count;
    blockRecords_ = count;
    blockAt_ = at;
    if (in_->Size()) {
      uint64_t need = count * sizeof(Record), have = in_->Size() - in_->Offset();
      if (need > have && !opts_.allowTruncated)
        throw InputError::AtOffset(
            f, at, "block " + std::to_string(block_) + ": count " + std::to_string(count) + " needs " +
                       std::to_string(need) + " bytes but only " + std::to_string(have) +
                       " remain (truncated dump; --allow-truncated keeps the complete records)");
    }
    return true;
  }

  // A compressed record block (kind 3, src/dump/compress.h): its sub-header,
  // checked. Next then reads the frame and decodes it (DecodeFrame) or, under
  // ReaderOptions::deferDecode, reads it straight into the chunk, undecoded,
  // for the run's workers (HandOutFrame). True when it holds records, nullopt
  // when a cut-off block was dropped under --allow-truncated.
  std::optional<bool> ReadPackedBlock(uint64_t bytes, uint64_t at) {
    const std::string& f = in_->Name();
    const std::string block = "block " + std::to_string(block_) + ": compressed block: ";
    if (bytes < kPackedHeaderBytes)
      throw InputError::AtOffset(f, at + 4, block + std::to_string(bytes) + " payload bytes, fewer than its " +
                                                std::to_string(kPackedHeaderBytes) + "-byte sub-header");
    unsigned char sub[kPackedHeaderBytes];
    const size_t gotSub = in_->Read(sub, sizeof sub);
    if (gotSub < sizeof sub) return PackedCut(at, 0);
    const PackedHeader ph = ReadPackedHeader(sub);
    const std::string problem = PackedHeaderProblem(ph, bytes);
    if (!problem.empty()) throw InputError::AtOffset(f, at + 8, block + problem);
    const uint64_t frameBytes = bytes - kPackedHeaderBytes;
    if (in_->Size() && frameBytes > in_->Size() - in_->Offset() && !opts_.allowTruncated)
      throw InputError::AtOffset(f, at, block + std::to_string(bytes) + " payload bytes announced but only " +
                                            std::to_string(in_->Size() - in_->Offset() + kPackedHeaderBytes) +
                                            " remain (truncated dump; --allow-truncated drops the block's " +
                                            std::to_string(ph.count) + " records)");
    kind_ = ph.kind;
    left_ = ph.count;
    blockRecords_ = ph.count;
    blockAt_ = at;
    frameBytes_ = size_t(frameBytes);
    framed_ = true;
    return true;
  }

  // Reads the current block's frame into dst (frameBytes_ of room); false
  // when the input ends inside it (PackedCut: an error, or the end under
  // --allow-truncated).
  bool ReadFrame(unsigned char* dst) {
    framed_ = false;
    if (in_->Read(dst, frameBytes_) < frameBytes_) {
      left_ = 0;
      PackedCut(blockAt_, uint32_t(blockRecords_));  // throws, or ends the input
      return false;
    }
    ++stats_.blocks;
    return true;
  }

  // Where a decoding error of the current compressed block points: its frame.
  PendingBlock Pending(size_t first) const {
    return PendingBlock{kind_, uint32_t(blockRecords_), first, 0, frameBytes_, in_->Name(),
                        blockAt_ + 8 + kPackedHeaderBytes, block_};
  }

  bool DecodeFrame() {
    frame_.resize(frameBytes_);
    if (!ReadFrame(frame_.data())) return false;
    packedRecs_.resize(size_t(blockRecords_));
    const PendingBlock b = Pending(0);
    const std::string err = UnpackRecords(frame_.data(), frame_.size(), b.count, packedRecs_.data(), scratch_);
    if (!err.empty()) throw DecodeError(b, err);
    packed_ = true;
    packedPos_ = 0;
    return true;
  }

  // The whole block into the chunk: room for its records, and its frame read
  // in place.
  bool HandOutFrame(SampleChunk& chunk) {
    const size_t at = chunk.frames.size();
    chunk.frames.resize(at + frameBytes_);
    if (!ReadFrame(chunk.frames.data() + at)) {
      chunk.frames.resize(at);
      return false;
    }
    RecordVector& dst = kind_ == 1 ? chunk.samples : chunk.splats;
    const size_t old = dst.size(), n = size_t(blockRecords_);
    dst.resize(old + n);
    chunk.spans.push_back(RecordSpan{kind_, false, old, n, blockAt_, block_, blockRecords_});
    PendingBlock b = Pending(old);
    b.frameAt = at;
    chunk.pending.push_back(std::move(b));
    left_ = 0;
    return true;
  }

  // The input ends inside a compressed block: its records cannot be decoded.
  std::optional<bool> PackedCut(uint64_t at, uint32_t count) {
    const std::string& f = in_->Name();
    const std::string lost = count ? std::to_string(count) + " records" : std::string("its records");
    if (!opts_.allowTruncated)
      throw InputError::AtOffset(f, at, "block " + std::to_string(block_) + ": compressed block: input ends inside "
                                            "the block, " + lost + " lost (truncated dump; --allow-truncated keeps "
                                            "the blocks before it)");
    stats_.truncatedRecordsLost += count;
    stats_.warnings.push_back(f + ":" + std::to_string(at) + ": block " + std::to_string(block_) +
                              " (compressed) is truncated: " + lost + " lost");
    done_ = true;
    return false;
  }

  void Truncated(uint64_t lost, uint64_t at) {
    const std::string& f = in_->Name();
    if (!opts_.allowTruncated)
      throw InputError::AtOffset(f, at, "block " + std::to_string(block_) + ": input ends inside the block, " +
                                            std::to_string(lost) +
                                            " records missing (truncated dump; --allow-truncated keeps the "
                                            "complete records)");
    stats_.truncatedRecordsLost += lost;
    stats_.warnings.push_back(f + ":" + std::to_string(blockAt_) + ": block " + std::to_string(block_) +
                              " is truncated: " + std::to_string(lost) + " records lost");
    left_ = 0;
    done_ = true;
  }

  std::unique_ptr<ByteInput> in_;
  ReaderOptions opts_;
  Header header_;
  ReadStats stats_;
  uint64_t left_ = 0, blockAt_ = 0, block_ = 0;
  uint32_t kind_ = 0;
  bool done_ = false;
  std::set<uint32_t> skippedKinds_;
  uint64_t blockRecords_ = 0;
  // The current compressed block: read (framed_), or decoded (packed_) and
  // how far it was handed out.
  bool framed_ = false, packed_ = false;
  size_t frameBytes_ = 0;
  size_t packedPos_ = 0;
  RecordVector packedRecs_;
  std::vector<unsigned char> frame_, scratch_;
};

// Several inputs as one stream. All headers are read up front so that a
// mismatch is refused before any work is done.
class MultiSource final : public SampleSource {
 public:
  explicit MultiSource(std::vector<std::unique_ptr<SampleSource>> parts) : parts_(std::move(parts)) {
    const Header& a = parts_[0]->GetHeader();
    for (size_t i = 1; i < parts_.size(); ++i) {
      const Header& b = parts_[i]->GetHeader();
      std::string what;
      std::ostringstream s;
      if (a.fullResolution.x != b.fullResolution.x || a.fullResolution.y != b.fullResolution.y)
        s << "resolution " << b.fullResolution.x << " x " << b.fullResolution.y << ", but "
          << parts_[0]->Name() << " has " << a.fullResolution.x << " x " << a.fullResolution.y;
      else if (a.cropWindow != b.cropWindow)
        s << "crop window [" << b.cropWindow[0] << " " << b.cropWindow[1] << " " << b.cropWindow[2] << " "
          << b.cropWindow[3] << "], but " << parts_[0]->Name() << " has [" << a.cropWindow[0] << " "
          << a.cropWindow[1] << " " << a.cropWindow[2] << " " << a.cropWindow[3] << "]";
      else if (a.color != b.color)
        s << "colour " << ColorSpaceName(b.color) << ", but " << parts_[0]->Name() << " has "
          << ColorSpaceName(a.color);
      if (!s.str().empty())
        throw InputError(parts_[i]->Name() + ": header does not agree with the first input: " + s.str());
      if (bool(a.settings) != bool(b.settings))
        throw InputError(parts_[i]->Name() + ": " + (b.settings ? "carries film settings" : "carries no film settings") +
                         ", but " + parts_[0]->Name() + (a.settings ? " does" : " does not") +
                         ": inputs of one stream must record the same film (pbrtfilm annotate adds them)");
      if (a.settings) {
        const std::string d = FirstDifference(*b.settings, *a.settings);
        if (!d.empty())
          throw InputError(parts_[i]->Name() + ": its film settings differ from " + parts_[0]->Name() + "'s: " + d);
      }
    }
  }
  const Header& GetHeader() const override { return parts_[0]->GetHeader(); }
  const ReadStats& Stats() const override {
    stats_ = ReadStats{};
    for (auto& p : parts_) {
      const ReadStats& s = p->Stats();
      stats_.bytes += s.bytes;
      stats_.blocks += s.blocks;
      stats_.truncatedRecordsLost += s.truncatedRecordsLost;
      stats_.warnings.insert(stats_.warnings.end(), s.warnings.begin(), s.warnings.end());
    }
    return stats_;
  }
  std::string Name() const override { return parts_[cur_ < parts_.size() ? cur_ : 0]->Name(); }
  std::vector<InputInfo> Inputs() const override {
    std::vector<InputInfo> v;
    for (auto& p : parts_) v.push_back(p->Inputs()[0]);
    return v;
  }
  uint64_t TotalBytes() const override {
    uint64_t t = 0;
    for (auto& p : parts_) {
      if (!p->TotalBytes()) return 0;
      t += p->TotalBytes();
    }
    return t;
  }
  uint64_t BytesRead() const override {
    uint64_t t = 0;
    for (auto& p : parts_) t += p->BytesRead();
    return t;
  }
  void SetChunking(const ReaderOptions& r) override {
    for (auto& p : parts_) p->SetChunking(r);
  }
  bool Next(SampleChunk& chunk) override {
    while (cur_ < parts_.size()) {
      if (parts_[cur_]->Next(chunk) && chunk.Size() > 0) {
        chunk.input = uint32_t(cur_);
        return true;
      }
      if (chunk.Size() == 0) {
        ++cur_;
        continue;
      }
    }
    chunk.Clear();
    return false;
  }

 private:
  std::vector<std::unique_ptr<SampleSource>> parts_;
  size_t cur_ = 0;
  mutable ReadStats stats_;
};

}  // namespace

std::unique_ptr<SampleSource> OpenBinaryDump(std::unique_ptr<ByteInput> in, const ReaderOptions& opts) {
  return std::make_unique<BinaryReader>(std::move(in), opts);
}

std::unique_ptr<SampleSource> OpenDump(const std::string& path, const ReaderOptions& opts) {
  return OpenDump(ByteInput::Open(path), opts);
}

namespace {

// True when the input starts with `magic`. Looks only as far as the bytes
// match, so one byte that differs settles it without waiting for more.
bool StartsWith(ByteInput& in, const char* magic, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (in.PeekByte(i) != int(static_cast<unsigned char>(magic[i]))) return false;
  return true;
}

bool IsBlank(int c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

}  // namespace

std::unique_ptr<SampleSource> OpenDump(std::unique_ptr<ByteInput> in, const ReaderOptions& opts) {
  // Judged from the first bytes only, each looked at as it arrives (a pipe
  // may not send more until we answer).
  // gzip and zstd are decoded here, below both readers (so a compressed JSON
  // dump reads too); the other two are named with their tool.
  if (const StreamFormat* c = StreamFormatOf([&](size_t i) { return in->PeekByte(i); })) {
    if (in->Decoding())
      throw InputError::AtOffset(in->Name(), 0, std::string("compressed twice (") + c->name +
                                                    " inside the outer stream): decompress the outer one first");
    if (!c->decoded)
      throw InputError::AtOffset(in->Name(), 0, std::string("compressed input (") + c->name + "): decompress with " +
                                                    c->tool + " and read from -");
    in->StartDecoding(c->codec);
    return OpenDump(std::move(in), opts);
  }
  // JSON: the first byte that is not blank (after a UTF-8 byte order mark)
  // opens an object or an array. Blanks past the look-ahead cannot start a
  // binary dump either, so the JSON reader reports them.
  size_t i = StartsWith(*in, "\xef\xbb\xbf", 3) ? 3 : 0;
  for (;; ++i) {
    if (i >= ByteInput::kPeekMax) return OpenJsonDump(std::move(in), opts);
    const int c = in->PeekByte(i);
    if (IsBlank(c)) continue;
    if (c == '{' || c == '[') return OpenJsonDump(std::move(in), opts);
    break;
  }
  return OpenBinaryDump(std::move(in), opts);
}

std::unique_ptr<SampleSource> OpenDumps(const std::vector<std::string>& paths, const ReaderOptions& opts) {
  if (paths.empty()) throw UsageError("no input dump given");
  int stdinCount = 0;
  for (auto& p : paths) stdinCount += p == "-";
  if (stdinCount > 1) throw UsageError("stdin (-) can be given only once");
  if (paths.size() == 1) return OpenDump(paths[0], opts);
  std::vector<std::unique_ptr<SampleSource>> parts;
  for (auto& p : paths) parts.push_back(OpenDump(p, opts));
  return std::make_unique<MultiSource>(std::move(parts));
}

}  // namespace pbrtfilm
