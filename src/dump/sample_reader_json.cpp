// JSON dumps, read as a stream with nlohmann::json's SAX interface: records
// are handed out in chunks while the file is still being parsed, so a large
// JSON dump needs no more memory than a binary one. Strict: wrong types,
// missing keys and unknown keys are errors naming the JSON path.
//
// The header keys (format, version, resolution, crop_window, color, and the
// settings record of version 2, an object rebuilt from its events) must come
// before "samples"/"splats": the header is published when the first record
// array starts (with defaults for the optional keys), so nothing is buffered
// waiting for it.
//
// Bytes are checked on their way to the parser (InputBuf): a string or a
// number token longer than 1 MiB is refused before nlohmann has gathered it,
// and only blanks may follow the top-level value (nlohmann would stop at a
// NUL byte and ignore what follows).
#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <streambuf>
#include <thread>

#include <nlohmann/json.hpp>

#include "dump/dump_settings.h"
#include "base/errors.h"
#include "dump/sample_reader.h"

namespace pbrtfilm {
namespace {

constexpr uint64_t kMaxTokenBytes = 1 << 20;

bool IsNumberByte(unsigned char c) {
  return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E';
}

// std::streambuf over ByteInput's buffer (no copy), so nlohmann reads our
// buffered fd; each underflow hands over what arrived, so a pipe is parsed
// as it comes (a document that goes wrong early fails at once).
//
// nlohmann gathers a whole string or number before it calls the handler, so
// the bytes pass a small lexer first: it knows strings (quotes, backslash
// escapes) and refuses a string or a number token longer than 1 MiB. It is
// cheap: outside strings it only looks for the next quote (memchr); a number
// can only grow past 1 MiB across a chunk boundary (a chunk is at most 1 MiB),
// so only the number bytes at both ends of a chunk are counted. A chunk is cut
// before the offending byte, so an error the parser finds earlier is still the
// one reported.
class InputBuf final : public std::streambuf {
 public:
  explicit InputBuf(ByteInput& in) : in_(in) {}
  // Bytes the parser has taken so far (its offset in the input).
  uint64_t Consumed() const { return areaStart_ + uint64_t(gptr() - eback()); }
  // The top-level value ended at Consumed(): only blanks may follow.
  void DocumentEnded() {
    ended_ = true;
    CheckTrailing(reinterpret_cast<const unsigned char*>(gptr()), size_t(egptr() - gptr()), Consumed());
  }

 protected:
  int_type underflow() override {
    if (pending_) Throw();
    const unsigned char* p = nullptr;
    const size_t n = in_.NextBytes(&p);
    if (n == 0) return traits_type::eof();
    areaStart_ = in_.Offset() - n;
    size_t use = n;
    if (ended_) {
      CheckTrailing(p, n, areaStart_);
    } else {
      for (size_t at = 0; at < n && use == n; at += size_t(kMaxTokenBytes)) {
        const size_t k = std::min(n - at, size_t(kMaxTokenBytes));
        const size_t ok = Scan(p + at, k, areaStart_ + at);
        if (ok < k) use = at + ok;
      }
    }
    char* b = const_cast<char*>(reinterpret_cast<const char*>(p));  // read only: no putback
    setg(b, b, b + use);
    if (use == 0) Throw();
    return traits_type::to_int_type(*gptr());
  }

 private:
  // Of the n (<= 1 MiB) bytes at input offset `base`, how many the parser may
  // have: all, or those before the byte that makes a token too long.
  size_t Scan(const unsigned char* p, size_t n, uint64_t base) {
    size_t i = 0;
    if (!inString_ && numberBytes_ > 0) {  // a number running on from the last chunk
      while (i < n && IsNumberByte(p[i])) ++i;
      if (numberBytes_ + i > kMaxTokenBytes)
        return Pending(size_t(kMaxTokenBytes - numberBytes_), numberStart_, "number longer than 1 MiB");
      numberBytes_ += i;
      if (i == n) return n;
      numberBytes_ = 0;
    }
    while (i < n) {
      if (inString_) {
        for (; i < n; ++i) {
          const unsigned char c = p[i];
          if (escape_)
            escape_ = false;
          else if (c == '"')
            break;
          else if (c == '\\')
            escape_ = true;
        }
        if (base + i - (stringStart_ + 1) > kMaxTokenBytes)
          return Pending(size_t(stringStart_ + 1 + kMaxTokenBytes - base), stringStart_, "string longer than 1 MiB");
        if (i == n) break;
        inString_ = false;
        ++i;
      } else {
        const void* q = std::memchr(p + i, '"', n - i);
        if (!q) break;
        i = size_t(static_cast<const unsigned char*>(q) - p);
        inString_ = true;
        stringStart_ = base + i;
        ++i;
      }
    }
    if (!inString_) {  // a number that may run on into the next chunk
      size_t k = 0;
      while (k < n && IsNumberByte(p[n - 1 - k])) ++k;
      numberBytes_ = k;
      numberStart_ = base + n - k;
    }
    return n;
  }
  size_t Pending(size_t at, uint64_t offset, const char* what) {
    pending_ = what;
    pendingAt_ = offset;
    return at;
  }
  [[noreturn]] void Throw() { throw InputError::AtOffset(in_.Name(), pendingAt_, pending_); }

  void CheckTrailing(const unsigned char* p, size_t n, uint64_t at) {
    for (size_t i = 0; i < n; ++i)
      if (p[i] != ' ' && p[i] != '\t' && p[i] != '\n' && p[i] != '\r')
        throw InputError::AtOffset(in_.Name(), at + i, "trailing data after the JSON document");
  }

  ByteInput& in_;
  uint64_t areaStart_ = 0;    // input offset of eback()
  uint64_t stringStart_ = 0;  // input offset of the open string's quote
  uint64_t numberStart_ = 0, numberBytes_ = 0;  // a number token at the end of the last chunk
  bool inString_ = false, escape_ = false, ended_ = false;
  const char* pending_ = nullptr;  // the error to throw at the next underflow
  uint64_t pendingAt_ = 0;
};

// A value of the input quoted in a message: one line, at most `max` bytes of it.
std::string Shown(const std::string& v, size_t max = 40) {
  std::string out;
  size_t i = 0;
  for (; i < v.size() && out.size() < max; ++i) {
    const unsigned char c = static_cast<unsigned char>(v[i]);
    if (c < 0x20 || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", unsigned(c));
      out += hex;
    } else {
      out += char(c);
    }
  }
  if (i < v.size()) {
    while (!out.empty() && (static_cast<unsigned char>(out.back()) & 0xc0) == 0x80) out.pop_back();
    if (!out.empty() && static_cast<unsigned char>(out.back()) >= 0xc0) out.pop_back();
    out += "...";
  }
  return out;
}

struct Shared {
  std::mutex m;
  std::condition_variable cv;
  std::deque<SampleChunk> ready;
  bool headerReady = false, finished = false, cancel = false;
  std::exception_ptr error;
  Header header;
  ReadStats stats;
  size_t capacity = 2;
};

using json = nlohmann::json;

// A JSON value rebuilt from SAX events (the settings record): at most 64
// levels deep and 65536 values, so a hostile record stays small.
class Capture {
 public:
  bool Active() const { return !stack_.empty(); }
  void Key(const std::string& k) { key_ = k; }
  // A scalar, or an object/array that opens; false when the record is too big.
  bool Value(json v) {
    if (++values_ > 65536 || stack_.size() >= 64) return false;
    const bool open = v.is_object() || v.is_array();
    json* slot = nullptr;
    if (stack_.empty() && open) {
      root_ = std::move(v);
      slot = &root_;
    } else if (stack_.back()->is_object()) {
      slot = &((*stack_.back())[key_] = std::move(v));
    } else {
      stack_.back()->push_back(std::move(v));
      slot = &stack_.back()->back();
    }
    if (open) stack_.push_back(slot);
    return true;
  }
  // Closes the innermost object or array; true when the record is complete.
  bool Close() {
    stack_.pop_back();
    return stack_.empty();
  }
  const json& Root() const { return root_; }

 private:
  json root_;
  std::vector<json*> stack_;
  std::string key_;
  size_t values_ = 0;
};

class Handler final : public json::json_sax_t {
 public:
  Handler(Shared& s, const std::string& file, size_t chunkRecords, InputBuf& buf)
      : s_(s), file_(file), chunkRecords_(chunkRecords), buf_(buf) {}

  bool null() override { return cap_.Active() ? Captured(nullptr) : Scalar("null"); }
  bool boolean(bool b) override { return cap_.Active() ? Captured(b) : Scalar("boolean"); }
  bool number_integer(number_integer_t v) override { return cap_.Active() ? Captured(v) : Number(double(v), true); }
  bool number_unsigned(number_unsigned_t v) override { return cap_.Active() ? Captured(v) : Number(double(v), true); }
  bool number_float(number_float_t v, const string_t&) override { return cap_.Active() ? Captured(v) : Number(v, false); }
  bool binary(binary_t&) override { return Scalar("binary"); }
  bool string(string_t& v) override {
    if (cap_.Active()) return Captured(v);
    if (depth_ == 1 && topKey_ == "format") {
      if (v != "pbrt-samples") Fail(topKey_, "expected \"pbrt-samples\", found \"" + Shown(v) + "\"");
      return true;
    }
    if (depth_ == 1 && topKey_ == "color") {
      if (v == "rgb")
        header_.color = ColorSpace::RGB;
      else if (v == "xyz")
        header_.color = ColorSpace::XYZ;
      else
        Fail(topKey_, "unknown colour \"" + Shown(v) + "\", expected \"rgb\" or \"xyz\"");
      return true;
    }
    return Scalar("string");
  }

  bool start_object(std::size_t) override {
    if (cap_.Active() || (depth_ == 1 && topKey_ == "settings")) return Captured(json::object());
    if (depth_ == 0) {
      depth_ = 1;
      return true;
    }
    if (depth_ == 2 && (topKey_ == "samples" || topKey_ == "splats")) {
      depth_ = 3;
      rec_ = Record{};
      rec_.weight = 1.f;
      recSeen_ = 0;
      return true;
    }
    return Scalar("object");
  }
  bool key(string_t& k) override {
    if (cap_.Active()) {
      cap_.Key(k);
      return true;
    }
    if (depth_ == 1) {
      static const char* known[] = {"format",   "version", "resolution", "crop_window",
                                    "color",    "settings", "samples",    "splats"};
      int id = -1;
      for (int i = 0; i < 8; ++i)
        if (k == known[i]) id = i;
      if (id < 0)
        Fail(Shown(k), "unknown key, expected one of format, version, resolution, crop_window, color, settings, "
                       "samples, splats");
      if (topSeen_ & (1u << id)) Fail(k, "duplicate key");
      if (id < 6 && headerPublished_)
        Fail(k, "header key after the records: header keys must come before samples/splats");
      topSeen_ |= 1u << id;
      topKey_ = k;
      return true;
    }
    if (depth_ == 3) {
      bool splat = topKey_ == "splats";
      int id = k == "pFilm" ? 0 : k == "L" ? 1 : k == "weight" ? 2 : -1;
      if (id < 0)
        Fail(RecPath() + "." + Shown(k), std::string("unknown key, expected pFilm, L") + (splat ? " or weight" : " or weight"));
      if (recSeen_ & (1u << id)) Fail(RecPath() + "." + k, "duplicate key");
      recSeen_ |= 1u << id;
      recKey_ = k;
      return true;
    }
    return true;
  }
  bool end_object() override {
    if (cap_.Active()) {
      if (cap_.Close())
        header_.settings = std::make_shared<const RecordedSettings>(ParseSettings(cap_.Root().dump(), file_ + ": settings"));
      return true;
    }
    if (depth_ == 3) {
      if (!(recSeen_ & 1)) Fail(RecPath(), "missing key pFilm");
      if (!(recSeen_ & 2)) Fail(RecPath(), "missing key L");
      depth_ = 2;
      return Push();
    }
    if (depth_ == 1) {
      depth_ = 0;
      if (!(topSeen_ & 1)) Fail("", "missing key \"format\"");
      if (!(topSeen_ & 2)) Fail("", "missing key \"version\"");
      if (!(topSeen_ & 4)) Fail("", "missing key \"resolution\"");
      buf_.DocumentEnded();
      return true;
    }
    return true;
  }
  bool start_array(std::size_t) override {
    if (cap_.Active()) return Captured(json::array());
    if (depth_ == 1) {
      if (topKey_ == "resolution" || topKey_ == "crop_window") {
        nums_.clear();
        depth_ = 2;
        inHeaderArray_ = true;
        return true;
      }
      if (topKey_ == "samples" || topKey_ == "splats") {
        StartRecords();
        depth_ = 2;
        index_ = 0;
        return true;
      }
      return Scalar("array");
    }
    if (depth_ == 3 && (recKey_ == "pFilm" || recKey_ == "L")) {
      depth_ = 4;
      nums_.clear();
      return true;
    }
    return Scalar("array");
  }
  bool end_array() override {
    if (cap_.Active()) {
      cap_.Close();
      return true;
    }
    if (depth_ == 4) {
      size_t want = recKey_ == "pFilm" ? 2 : 3;
      if (nums_.size() != want)
        Fail(RecPath() + "." + recKey_, "expected " + std::to_string(want) + " numbers, found " +
                                            std::to_string(nums_.size()));
      if (want == 2) {
        rec_.px = float(nums_[0]);
        rec_.py = float(nums_[1]);
      } else {
        for (int c = 0; c < 3; ++c) rec_.L[c] = float(nums_[c]);
      }
      depth_ = 3;
      return true;
    }
    if (depth_ == 2 && inHeaderArray_) {
      inHeaderArray_ = false;
      depth_ = 1;
      if (topKey_ == "resolution") {
        if (nums_.size() != 2 || !allInts_)
          Fail(topKey_, "expected an array of 2 integers, found " + std::to_string(nums_.size()) +
                            (allInts_ ? " values" : " values, not all integers"));
        header_.fullResolution = {Clamp(nums_[0]), Clamp(nums_[1])};
      } else {
        if (nums_.size() != 4) Fail(topKey_, "expected an array of 4 numbers, found " + std::to_string(nums_.size()));
        for (int i = 0; i < 4; ++i) header_.cropWindow[i] = float(nums_[i]);
      }
      allInts_ = true;
      return true;
    }
    if (depth_ == 2) {
      depth_ = 1;
      return true;
    }
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) override {
    std::string w = ex.what();
    auto p = w.find("] ");
    if (p != std::string::npos) w = w.substr(p + 2);
    w = Shown(w, 240);  // nlohmann quotes the whole token it was reading
    throw InputError::AtOffset(file_, position > 0 ? position - 1 : 0, "malformed JSON: " + w);
  }

  // After the whole document: flush what is left.
  void Finish() {
    FlushHeader();
    if (!cur_.samples.empty() || !cur_.splats.empty()) Emit();
  }
  bool HeaderKnown() const { return headerPublished_; }

 private:
  static int Clamp(double v) { return v > 2e9 ? 2000000000 : v < -2e9 ? -2000000000 : int(v); }

  std::string RecPath() const { return topKey_ + "[" + std::to_string(index_) + "]"; }

  [[noreturn]] void Fail(const std::string& path, const std::string& msg) {
    throw InputError::AtPath(file_, path, msg);
  }

  // An event inside the settings record.
  bool Captured(json v) {
    if (!cap_.Active() && !v.is_object()) Fail("settings", "expected an object");
    if (!cap_.Value(std::move(v))) Fail("settings", "record nested deeper than 64 levels or with over 65536 values");
    return true;
  }

  bool Scalar(const char* type) {
    std::string path;
    std::string expect;
    if (depth_ == 0) {
      path = "";
      expect = "an object";
    } else if (depth_ == 1) {
      path = topKey_;
      expect = topKey_ == "settings"                     ? "an object"
               : topKey_ == "format" || topKey_ == "color" ? "a string"
               : topKey_ == "version"                    ? "an integer"
                                                         : "an array";
    } else if (depth_ == 2) {
      path = inHeaderArray_ ? topKey_ + "[" + std::to_string(nums_.size()) + "]" : RecPath();
      expect = inHeaderArray_ ? "a number" : "an object";
    } else if (depth_ == 3) {
      path = RecPath() + "." + recKey_;
      expect = recKey_ == "weight" ? "a number" : "an array of numbers";
    } else {
      path = RecPath() + "." + recKey_ + "[" + std::to_string(nums_.size()) + "]";
      expect = "a number";
    }
    Fail(path, "expected " + expect + ", found " + type);
  }

  bool Number(double v, bool integer) {
    if (depth_ == 1 && topKey_ == "version") {
      if (!integer) Fail(topKey_, "expected an integer, found a fraction");
      header_.version = v < 0 || v > 4e9 ? 0xffffffffu : uint32_t(v);
      if (header_.version != 1 && header_.version != 2) ValidateHeader(header_, file_, true);
      return true;
    }
    if (depth_ == 2 && inHeaderArray_) {
      nums_.push_back(v);
      allInts_ = allInts_ && integer;
      return true;
    }
    if (depth_ == 4) {
      nums_.push_back(v);
      return true;
    }
    if (depth_ == 3 && recKey_ == "weight") {
      rec_.weight = float(v);
      return true;
    }
    return Scalar("number");
  }

  bool Push() {
    const uint32_t kind = topKey_ == "samples" ? 1 : 2;
    RecordVector& v = kind == 1 ? cur_.samples : cur_.splats;
    if (cur_.spans.empty() || cur_.spans.back().kind != kind ||
        cur_.spans.back().offset + cur_.spans.back().count != index_)
      cur_.spans.push_back(RecordSpan{kind, true, v.size(), 0, index_});
    ++cur_.spans.back().count;
    v.push_back(rec_);
    ++index_;
    if (cur_.Size() >= chunkRecords_) return Emit();
    return true;
  }

  // The first record array starts: the header is final (the optional keys
  // not seen keep their defaults) and the records stream from here.
  void StartRecords() {
    if (headerPublished_) return;
    std::string missing;
    const char* required[] = {"format", "version", "resolution"};
    for (int i = 0; i < 3; ++i)
      if (!(topSeen_ & (1u << i))) missing += std::string(missing.empty() ? "" : ", ") + required[i];
    if (!missing.empty())
      Fail(topKey_, "records before the header key(s) " + missing +
                        ": header keys must come before samples/splats");
    FlushHeader();
  }

  // Validates and publishes the header (at the first record array, or at the
  // end of a document without records).
  void FlushHeader() {
    if (headerPublished_) return;
    ValidateHeader(header_, file_, true);
    if ((topSeen_ & (1u << 5)) && header_.version < 2)
      Fail("settings", "a settings record needs \"version\": 2 (the dump says " + std::to_string(header_.version) + ")");
    CheckSettingsAgainstHeader(header_, file_ + ": settings");
    std::lock_guard<std::mutex> lk(s_.m);
    s_.header = header_;
    s_.headerReady = true;
    headerPublished_ = true;
    s_.cv.notify_all();
  }

  bool Emit() {
    std::unique_lock<std::mutex> lk(s_.m);
    s_.cv.wait(lk, [&] { return s_.cancel || s_.ready.size() < s_.capacity; });
    if (s_.cancel) return false;
    s_.ready.push_back(std::move(cur_));
    s_.stats.bytes = buf_.Consumed();
    cur_ = SampleChunk{};
    cur_.samples.reserve(chunkRecords_ / 2);
    s_.cv.notify_all();
    return true;
  }

  Shared& s_;
  std::string file_;
  size_t chunkRecords_;
  InputBuf& buf_;
  Header header_;
  Capture cap_;
  int depth_ = 0;
  std::string topKey_, recKey_;
  unsigned topSeen_ = 0, recSeen_ = 0;
  bool inHeaderArray_ = false, allInts_ = true, headerPublished_ = false;
  std::vector<double> nums_;
  uint64_t index_ = 0;
  Record rec_;
  SampleChunk cur_;
};

class JsonReader final : public SampleSource {
 public:
  JsonReader(std::unique_ptr<ByteInput> in, const ReaderOptions& opts) : s_(std::make_shared<Shared>()) {
    name_ = in->Name();
    total_ = in->Size();
    std::shared_ptr<Shared> s = s_;
    size_t chunk = opts.chunkRecords;
    std::shared_ptr<ByteInput> input(std::move(in));
    thread_ = std::thread([s, input, chunk] {
      try {
        InputBuf buf(*input);
        std::istream is(&buf);
        Handler h(*s, input->Name(), chunk, buf);
        bool ok = json::sax_parse(is, &h, json::input_format_t::json, true);
        if (ok) {
          h.Finish();
          std::lock_guard<std::mutex> lk(s->m);
          s->stats.bytes = input->Offset();
        }
      } catch (...) {
        std::lock_guard<std::mutex> lk(s->m);
        s->error = std::current_exception();
      }
      std::lock_guard<std::mutex> lk(s->m);
      s->finished = true;
      s->cv.notify_all();
    });
    std::unique_lock<std::mutex> lk(s_->m);
    s_->cv.wait(lk, [&] { return s_->headerReady || s_->finished; });
    if (!s_->headerReady) {
      lk.unlock();
      thread_.join();
      if (s_->error) std::rethrow_exception(s_->error);
      throw InputError(name_ + ": no JSON document found");
    }
    header_ = s_->header;
  }
  ~JsonReader() override {
    bool finished;
    {
      std::lock_guard<std::mutex> lk(s_->m);
      s_->cancel = true;
      finished = s_->finished;
      s_->cv.notify_all();
    }
    // A cancelled parser stops at its next chunk or at the end of the input,
    // so a file or memory input (known size, reads never block) is joined. A
    // parser blocked reading a pipe cannot be interrupted: it is detached and
    // owns its state (the shared block and the input).
    if (thread_.joinable()) {
      if (finished || total_ > 0)
        thread_.join();
      else
        thread_.detach();
    }
  }
  const Header& GetHeader() const override { return header_; }
  const ReadStats& Stats() const override {
    std::lock_guard<std::mutex> lk(s_->m);
    stats_ = s_->stats;
    return stats_;
  }
  std::string Name() const override { return name_; }
  uint64_t TotalBytes() const override { return total_; }
  bool Next(SampleChunk& chunk) override {
    std::unique_lock<std::mutex> lk(s_->m);
    s_->cv.wait(lk, [&] { return !s_->ready.empty() || s_->finished; });
    if (!s_->ready.empty()) {
      chunk = std::move(s_->ready.front());
      s_->ready.pop_front();
      s_->cv.notify_all();
      return true;
    }
    if (s_->error) std::rethrow_exception(s_->error);
    chunk.Clear();
    return false;
  }

 private:
  std::shared_ptr<Shared> s_;
  std::thread thread_;
  Header header_;
  std::string name_;
  uint64_t total_ = 0;
  mutable ReadStats stats_;
};

}  // namespace

std::unique_ptr<SampleSource> OpenJsonDump(std::unique_ptr<ByteInput> in, const ReaderOptions& opts) {
  return std::make_unique<JsonReader>(std::move(in), opts);
}

}  // namespace pbrtfilm
