#include "image/read_image.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/Iex.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <istream>
#include <streambuf>

#include "base/errors.h"

namespace pbrtfilm {

bool SniffFloatImage(const char* b, size_t n, FloatImageFormat* format) {
  if (n >= 4 && std::memcmp(b, "\x76\x2f\x31\x01", 4) == 0) return *format = FloatImageFormat::Exr, true;
  if (n >= 3 && b[0] == 'P' && (b[1] == 'F' || b[1] == 'f') && std::isspace(static_cast<unsigned char>(b[2])))
    return *format = FloatImageFormat::Pfm, true;
  return false;
}

namespace {

// A file in memory as an OpenEXR input stream.
class MemoryIStream final : public Imf::IStream {
 public:
  MemoryIStream(const std::string& name, const std::string& bytes) : IStream(name.c_str()), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || pos_ + uint64_t(n) > bytes_.size()) throw IEX_NAMESPACE::InputExc("unexpected end of file");
    std::memcpy(c, bytes_.data() + pos_, size_t(n));
    pos_ += uint64_t(n);
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = pos; }

 private:
  const std::string& bytes_;
  uint64_t pos_ = 0;
};

// A read-only std::streambuf over memory (the PFM reader takes a std::istream).
struct MemoryBuf : std::streambuf {
  MemoryBuf(const std::string& s) {
    char* p = const_cast<char*>(s.data());
    setg(p, p, p + s.size());
  }
};

}  // namespace

struct FloatImageFile::Impl {
  // EXR
  std::unique_ptr<MemoryIStream> mem;
  std::unique_ptr<Imf::InputFile> exr;
  // PFM
  std::unique_ptr<MemoryBuf> buf;
  std::unique_ptr<std::istream> pfm;
  double scale = 1;
};

FloatImageFile::FloatImageFile(const std::string& name, const std::string& path, const std::string* bytes,
                               const std::string& noun)
    : impl_(std::make_unique<Impl>()), name_(name), noun_(noun) {
  char head[4] = {};
  size_t got = 0;
  if (bytes) {
    got = std::min<size_t>(4, bytes->size());
    std::memcpy(head, bytes->data(), got);
  } else {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw CannotJudgeError(name + ": cannot read the " + noun + ": " + std::strerror(errno));
    f.read(head, 4);
    got = size_t(f.gcount());
  }
  if (!SniffFloatImage(head, got, &format_)) throw CannotJudgeError(name + ": not an EXR or PFM image");
  if (format_ == FloatImageFormat::Exr) {
    try {
      if (bytes) {
        impl_->mem = std::make_unique<MemoryIStream>(name, *bytes);
        impl_->exr = std::make_unique<Imf::InputFile>(*impl_->mem);
      } else {
        impl_->exr = std::make_unique<Imf::InputFile>(path.c_str());
      }
    } catch (const std::exception& e) {
      throw CannotJudgeError(name + ": cannot read the " + noun + ": " + e.what());
    }
    const Imf::Header& h = impl_->exr->header();
    const Imath::Box2i d = h.displayWindow(), dw = h.dataWindow();
    displayOrigin_ = {d.min.x, d.min.y};
    full_ = {d.max.x - d.min.x + 1, d.max.y - d.min.y + 1};
    data_ = {{dw.min.x, dw.min.y}, {dw.max.x + 1, dw.max.y + 1}};
    channels_ = 0;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) ++channels_;
    hasRgb_ = true;
    for (const char* c : {"R", "G", "B"}) {
      const Imf::Channel* ch = h.channels().findChannel(c);
      hasRgb_ = hasRgb_ && ch && (ch->type == Imf::HALF || ch->type == Imf::FLOAT) && ch->xSampling == 1 &&
                ch->ySampling == 1;
    }
    return;
  }
  if (bytes) {
    impl_->buf = std::make_unique<MemoryBuf>(*bytes);
    impl_->pfm = std::make_unique<std::istream>(impl_->buf.get());
  } else {
    auto f = std::make_unique<std::ifstream>(path, std::ios::binary);
    if (!*f) throw CannotJudgeError(name + ": cannot read the " + noun + ": " + std::strerror(errno));
    impl_->pfm = std::move(f);
  }
  std::istream& in = *impl_->pfm;
  std::string magic;
  int w = 0, h = 0;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  const int sep = in.get();  // the one whitespace byte before the data
  if (!in || (magic != "PF" && magic != "Pf") || w <= 0 || h <= 0 || w > (1 << 20) || h > (1 << 20) || scale == 0 ||
      !std::isfinite(scale))
    throw CannotJudgeError(name + ": not a PFM (expected \"PF\" or \"Pf\", width, height, scale)");
  if (sep != '\n' && sep != ' ' && sep != '\t')
    throw CannotJudgeError(name + ": PFM: expected one whitespace byte (a newline) after the scale");
  full_ = {w, h};
  data_ = {{0, 0}, {w, h}};
  channels_ = magic == "PF" ? 3 : 1;
  hasRgb_ = channels_ == 3;
  impl_->scale = scale;
}

FloatImageFile::~FloatImageFile() = default;

double FloatImageFile::pfmScale() const { return impl_->scale; }

std::string FloatImageFile::StringAttribute(const std::string& key) const {
  if (!impl_->exr) return "";
  const auto* a = impl_->exr->header().findTypedAttribute<Imf::StringAttribute>(key);
  return a ? a->value() : "";
}

Image FloatImageFile::ReadRgb() {
  if (!hasRgb_) throw CannotJudgeError(name_ + ": no R, G, B channels");
  Image img;
  img.fullResolution = full_;
  img.dataWindow = data_;
  const int w = data_.Width(), h = data_.Height();
  img.rgb.resize(size_t(w) * size_t(h) * 3);
  if (impl_->exr) {
    try {
      const size_t xs = 3 * sizeof(float), ys = xs * size_t(w);
      char* base = reinterpret_cast<char*>(img.rgb.data()) - ptrdiff_t(data_.pMin.x) * ptrdiff_t(xs) -
                   ptrdiff_t(data_.pMin.y) * ptrdiff_t(ys);
      Imf::FrameBuffer fb;
      for (int c = 0; c < 3; ++c)
        fb.insert(c == 0 ? "R" : c == 1 ? "G" : "B", Imf::Slice(Imf::FLOAT, base + size_t(c) * sizeof(float), xs, ys));
      impl_->exr->setFrameBuffer(fb);
      impl_->exr->readPixels(data_.pMin.y, data_.pMax.y - 1);
    } catch (const std::exception& e) {
      throw CannotJudgeError(name_ + ": cannot read the " + noun_ + ": " + e.what());
    }
    return img;
  }
  std::istream& in = *impl_->pfm;
  uint32_t probe = 1;
  const bool hostLittle = *reinterpret_cast<uint8_t*>(&probe) == 1;
  for (int y = h - 1; y >= 0; --y) {  // rows bottom to top
    float* row = img.rgb.data() + size_t(y) * size_t(w) * 3;
    if (!in.read(reinterpret_cast<char*>(row), std::streamsize(sizeof(float) * size_t(w) * 3)))
      throw CannotJudgeError(name_ + ": PFM data ends early (row " + std::to_string(h - 1 - y) + " of " +
                             std::to_string(h) + ")");
    if ((impl_->scale < 0) != hostLittle)  // negative scale: little-endian
      for (size_t i = 0; i < size_t(w) * 3; ++i) {
        uint32_t v;
        std::memcpy(&v, row + i, 4);
        v = __builtin_bswap32(v);
        std::memcpy(row + i, &v, 4);
      }
  }
  if (in.peek() != std::char_traits<char>::eof())
    throw CannotJudgeError(name_ + ": PFM: bytes after the " + std::to_string(w) + " x " + std::to_string(h) +
                           " pixels (a header that is not what it says?)");
  return img;
}

}  // namespace pbrtfilm
