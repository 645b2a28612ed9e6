#include "dump/compress.h"

#include <zlib.h>
#include <zstd.h>

#include <cstring>

#include "base/errors.h"

namespace pbrtfilm {

const StreamFormat* StreamFormatOf(const std::function<int(size_t)>& byte) {
  static const StreamFormat kFormats[] = {
      {"gzip", "\x1f\x8b", 2, true, StreamCodec::Gzip, ""},
      {"zstd", "\x28\xb5\x2f\xfd", 4, true, StreamCodec::Zstd, ""},
      {"xz", "\xfd" "7zXZ\0", 6, false, StreamCodec::Gzip, "xzcat"},
      {"bzip2", "BZh", 3, false, StreamCodec::Gzip, "bzcat"},  // and a block size digit
  };
  for (const StreamFormat& f : kFormats) {
    size_t i = 0;
    while (i < f.magicBytes && byte(i) == int(static_cast<unsigned char>(f.magic[i]))) ++i;
    if (i < f.magicBytes) continue;
    if (f.name == std::string("bzip2") && !(byte(3) >= '1' && byte(3) <= '9')) continue;
    return &f;
  }
  return nullptr;
}

const StreamFormat* StreamFormatOf(const unsigned char* bytes, size_t n) {
  return StreamFormatOf([&](size_t i) { return i < n ? int(bytes[i]) : -1; });
}

const char* StreamCodecName(StreamCodec c) { return c == StreamCodec::Gzip ? "gzip" : "zstd"; }

namespace {

constexpr size_t kInputBytes = 1 << 18;

class DecoderBase : public StreamDecoder {
 public:
  DecoderBase(StreamCodec c, std::string name, Pull pull) : codec_(c), name_(std::move(name)), pull_(std::move(pull)) {
    buf_.resize(kInputBytes);
  }
  void Prime(const unsigned char* p, size_t n) override {
    // Called before the first Decode, with at most the reader's look-ahead.
    if (n > buf_.size()) buf_.resize(n);
    std::memcpy(buf_.data(), p, n);
    len_ = n;
    pos_ = 0;
  }

 protected:
  // Refills the input buffer when it is used up; false once the input ended.
  bool NeedInput() {
    if (pos_ < len_) return true;
    if (eof_) return false;
    pos_ = 0;
    len_ = pull_(buf_.data(), buf_.size());
    if (len_ == 0) eof_ = true;
    return len_ > 0;
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(name_ + ":" + std::to_string(produced_) + " (compressed " + std::to_string(consumed_) + "): " +
                     StreamCodecName(codec_) + ": " + what);
  }
  [[noreturn]] void Truncated() const {
    Fail("the input ends inside a compressed frame (truncated compressed stream)");
  }

  StreamCodec codec_;
  std::string name_;
  Pull pull_;
  std::vector<unsigned char> buf_;
  size_t pos_ = 0, len_ = 0;
  bool eof_ = false;
};

class ZstdDecoder final : public DecoderBase {
 public:
  ZstdDecoder(std::string name, Pull pull) : DecoderBase(StreamCodec::Zstd, std::move(name), std::move(pull)) {
    ctx_ = ZSTD_createDCtx();
    if (!ctx_) throw InputError(name_ + ": zstd: out of memory");
  }
  ~ZstdDecoder() override { ZSTD_freeDCtx(ctx_); }
  size_t Decode(unsigned char* dst, size_t n) override {
    if (n == 0) return 0;
    for (;;) {
      const bool have = NeedInput();
      const size_t before = pos_;
      ZSTD_inBuffer in{buf_.data(), len_, pos_};
      ZSTD_outBuffer out{dst, n, 0};
      const size_t r = ZSTD_decompressStream(ctx_, &out, &in);
      consumed_ += in.pos - before;
      pos_ = in.pos;
      if (ZSTD_isError(r)) Fail(ZSTD_getErrorName(r));
      produced_ += out.pos;
      // r == 0: a frame is complete (and flushed); a call that did nothing
      // (no input left) says nothing about it
      if (in.pos != before || out.pos > 0) frameDone_ = r == 0;
      if (out.pos > 0) return out.pos;
      if (!have && pos_ == len_) {
        if (!frameDone_) Truncated();
        return 0;
      }
    }
  }

 private:
  ZSTD_DCtx* ctx_ = nullptr;
  bool frameDone_ = false;
};

class GzipDecoder final : public DecoderBase {
 public:
  GzipDecoder(std::string name, Pull pull) : DecoderBase(StreamCodec::Gzip, std::move(name), std::move(pull)) {
    std::memset(&z_, 0, sizeof z_);
    if (inflateInit2(&z_, 15 + 16) != Z_OK) throw InputError(name_ + ": gzip: cannot start zlib");
  }
  ~GzipDecoder() override { inflateEnd(&z_); }
  size_t Decode(unsigned char* dst, size_t n) override {
    if (n == 0) return 0;
    for (;;) {
      const bool have = NeedInput();
      if (memberDone_) {  // another member follows, or the end
        if (!have) return 0;
        inflateReset(&z_);
        memberDone_ = false;
      }
      z_.next_in = buf_.data() + pos_;
      z_.avail_in = uInt(len_ - pos_);
      z_.next_out = dst;
      z_.avail_out = uInt(n);
      const int r = inflate(&z_, Z_NO_FLUSH);
      const size_t used = (len_ - pos_) - z_.avail_in, got = n - z_.avail_out;
      consumed_ += used;
      pos_ += used;
      produced_ += got;
      if (r == Z_STREAM_END)
        memberDone_ = true;
      else if (r == Z_NEED_DICT)
        Fail("needs a preset dictionary");
      else if (r != Z_OK && r != Z_BUF_ERROR)
        Fail(z_.msg ? z_.msg : "corrupt data");
      if (got > 0) return got;
      if (!have && pos_ == len_ && !memberDone_) Truncated();
    }
  }

 private:
  z_stream z_;
  bool memberDone_ = false;
};

}  // namespace

std::unique_ptr<StreamDecoder> StreamDecoder::Make(StreamCodec c, std::string name, Pull pull) {
  if (c == StreamCodec::Gzip) return std::make_unique<GzipDecoder>(std::move(name), std::move(pull));
  return std::make_unique<ZstdDecoder>(std::move(name), std::move(pull));
}

// ------------------------------------------------ compressed record block

void RecordsToPlanes(const Record* recs, size_t n, unsigned char* planes) {
  const auto* b = reinterpret_cast<const unsigned char*>(recs);
  for (size_t i = 0; i < n; ++i, b += sizeof(Record))
    for (size_t j = 0; j < sizeof(Record); ++j) planes[j * n + i] = b[j];
}

void PlanesToRecords(const unsigned char* planes, size_t n, Record* recs) {
  auto* b = reinterpret_cast<unsigned char*>(recs);
  // Plane by plane in blocks of records: reads stay sequential in each plane.
  constexpr size_t kStep = 256;
  for (size_t i0 = 0; i0 < n; i0 += kStep) {
    const size_t i1 = std::min(n, i0 + kStep);
    for (size_t j = 0; j < sizeof(Record); ++j) {
      const unsigned char* src = planes + j * n;
      for (size_t i = i0; i < i1; ++i) b[i * sizeof(Record) + j] = src[i];
    }
  }
}

namespace {
struct CCtx {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ~CCtx() { ZSTD_freeCCtx(c); }
};
struct DCtx {
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~DCtx() { ZSTD_freeDCtx(d); }
};
void PutU32(unsigned char* p, uint32_t v) { std::memcpy(p, &v, 4); }
uint32_t GetU32(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
}  // namespace

std::vector<unsigned char> PackRecords(uint32_t kind, const Record* recs, size_t n, int level) {
  if (n == 0 || n > kMaxPackedRecords) throw InputError("compressed block of " + std::to_string(n) + " records");
  thread_local CCtx ctx;
  thread_local std::vector<unsigned char> planes;
  planes.resize(n * sizeof(Record));
  RecordsToPlanes(recs, n, planes.data());
  std::vector<unsigned char> out(kPackedHeaderBytes + ZSTD_compressBound(planes.size()));
  PutU32(out.data(), kPackedLayoutPlanes);
  PutU32(out.data() + 4, kind);
  PutU32(out.data() + 8, uint32_t(n));
  PutU32(out.data() + 12, 0);
  ZSTD_CCtx_reset(ctx.c, ZSTD_reset_session_and_parameters);
  ZSTD_CCtx_setParameter(ctx.c, ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(ctx.c, ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(ctx.c, ZSTD_c_contentSizeFlag, 1);
  const size_t r = ZSTD_compress2(ctx.c, out.data() + kPackedHeaderBytes, out.size() - kPackedHeaderBytes,
                                  planes.data(), planes.size());
  if (ZSTD_isError(r)) throw InputError(std::string("zstd: ") + ZSTD_getErrorName(r));
  out.resize(kPackedHeaderBytes + r);
  return out;
}

PackedHeader ReadPackedHeader(const unsigned char* p) {
  return PackedHeader{GetU32(p), GetU32(p + 4), GetU32(p + 8), GetU32(p + 12)};
}

uint64_t MaxPackedPayload(uint32_t count) {
  return kPackedHeaderBytes + ZSTD_compressBound(size_t(count) * sizeof(Record)) + 64;
}

std::string PackedHeaderProblem(const PackedHeader& h, uint64_t payloadBytes) {
  if (h.layout != kPackedLayoutPlanes)
    return "layout " + std::to_string(h.layout) + " unknown to this version (expected 1, byte planes)";
  if (h.kind != 1 && h.kind != 2) return "record kind " + std::to_string(h.kind) + ", expected 1 (samples) or 2 (splats)";
  if (h.count == 0 || h.count > kMaxPackedRecords)
    return "record count " + std::to_string(h.count) + ", expected 1 .. " + std::to_string(kMaxPackedRecords);
  if (h.reserved != 0) return "reserved field " + std::to_string(h.reserved) + ", expected 0";
  if (payloadBytes > MaxPackedPayload(h.count))
    return std::to_string(payloadBytes) + " payload bytes, more than " + std::to_string(h.count) +
           " records can compress to";
  return "";
}

std::string UnpackRecords(const unsigned char* frame, size_t frameBytes, uint32_t count, Record* out,
                          std::vector<unsigned char>& scratch) {
  const size_t want = size_t(count) * sizeof(Record);
  const unsigned long long content = ZSTD_getFrameContentSize(frame, frameBytes);
  if (content == ZSTD_CONTENTSIZE_ERROR) return "zstd: not a zstd frame";
  if (content == ZSTD_CONTENTSIZE_UNKNOWN) return "zstd: the frame does not state its size";
  if (content != want)
    return "zstd: the frame holds " + std::to_string(content) + " bytes, expected " + std::to_string(want) + " (" +
           std::to_string(count) + " records)";
  const size_t frameSize = ZSTD_findFrameCompressedSize(frame, frameBytes);
  if (ZSTD_isError(frameSize)) return std::string("zstd: ") + ZSTD_getErrorName(frameSize);
  if (frameSize != frameBytes)
    return std::to_string(frameBytes - frameSize) + " bytes after the zstd frame, inside the block";
  thread_local DCtx ctx;
  scratch.resize(want);
  const size_t r = ZSTD_decompressDCtx(ctx.d, scratch.data(), want, frame, frameBytes);
  if (ZSTD_isError(r)) return std::string("zstd: ") + ZSTD_getErrorName(r);
  if (r != want) return "zstd: the frame decoded to " + std::to_string(r) + " bytes, expected " + std::to_string(want);
  PlanesToRecords(scratch.data(), count, out);
  return "";
}

}  // namespace pbrtfilm
