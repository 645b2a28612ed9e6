// EXR through OpenEXR: scanlines, float or half, the display and data
// windows of the crop, the metadata as pbrtfilm:* attributes. A whole image
// and a banded one go through the same writer (one band, or many), so they
// give the same bytes.
#include <Iex.h>
#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <new>

#include "base/errors.h"
#include "image/exr_output.h"
#include "image/format_writers.h"

namespace pbrtfilm {

namespace {

// OpenEXR's output stream over an OutputFile.
class ExrStream final : public Imf::OStream {
 public:
  explicit ExrStream(OutputFile& out) : Imf::OStream(out.Target().c_str()), out_(out) {}
  void write(const char c[], int n) override {
    try {
      out_.WriteAt(c, size_t(n), pos_);
    } catch (const std::exception& e) {
      throw Iex::IoExc(e.what());  // OpenEXR's own exception type; the OutputFile keeps the failure
    }
    pos_ += uint64_t(n);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }

 private:
  OutputFile& out_;
  uint64_t pos_ = 0;
};

Imf::Compression ParseCompression(const std::string& c) {
  if (c.empty()) return Imf::NO_COMPRESSION;
  static const std::pair<const char*, Imf::Compression> kinds[] = {
      {"none", Imf::NO_COMPRESSION}, {"rle", Imf::RLE_COMPRESSION},     {"zips", Imf::ZIPS_COMPRESSION},
      {"zip", Imf::ZIP_COMPRESSION}, {"piz", Imf::PIZ_COMPRESSION},     {"pxr24", Imf::PXR24_COMPRESSION},
      {"b44", Imf::B44_COMPRESSION}, {"b44a", Imf::B44A_COMPRESSION},   {"dwaa", Imf::DWAA_COMPRESSION},
      {"dwab", Imf::DWAB_COMPRESSION}};
  for (auto& k : kinds)
    if (c == k.first) return k.second;
  throw UsageError("unknown EXR compression \"" + c + "\", expected none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa or dwab");
}

Imf::Header ExrHeader(Point2i fullResolution, const Bounds2i& dw, const WriteOptions& opts, const Metadata& md,
                      const std::vector<std::string>& channels) {
  const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(fullResolution.x - 1, fullResolution.y - 1));
  const Imath::Box2i data(Imath::V2i(dw.pMin.x, dw.pMin.y), Imath::V2i(dw.pMax.x - 1, dw.pMax.y - 1));
  Imf::Header header(display, data, 1.f, Imath::V2f(0, 0), 1.f, Imf::INCREASING_Y, ParseCompression(opts.exrCompression));
  for (const std::string& n : channels) header.channels().insert(n, Imf::Channel(opts.half ? Imf::HALF : Imf::FLOAT));
  for (auto& kv : md.strings) header.insert("pbrtfilm:" + kv.first, Imf::StringAttribute(kv.second));
  for (auto& kv : md.floats) header.insert("pbrtfilm:" + kv.first, Imf::FloatAttribute(kv.second));
  return header;
}

// --half: finite values beyond the half range are clamped to +-65504 and
// counted; infinities stay infinite.
void ToHalf(const float* v, size_t n, Imath::half* out, WriteStats& st) {
  for (size_t i = 0; i < n; ++i) {
    float x = v[i];
    if (std::isfinite(x) && std::abs(x) > 65504.f) {
      x = std::copysign(65504.f, x);
      ++st.halfOverflow;
    }
    out[i] = Imath::half(x);
  }
}

// The rows of rows [y0, y1): each pixel's channels interleaved, width pixels per row.
using BandValues = std::function<const float*(int y0, int y1)>;

void WriteExrInBands(OutputFile& out, Point2i fullResolution, const Bounds2i& dw, const std::vector<std::string>& channels,
                     const WriteOptions& opts, const Metadata& md, int bandRows, const BandValues& band, WriteStats& st) {
  const Imf::Header header = ExrHeader(fullResolution, dw, opts, md, channels);
  const bool half = opts.half;
  const size_t nch = channels.size(), w = size_t(dw.Width());
  // Uncompressed lines are copied, not encoded: OpenEXR's worker threads
  // would only add a hand-off per line (a futex round trip each; measured in
  // bench/NOTES.md, "EXR: no OpenEXR worker threads when uncompressed").
  const int threads = header.compression() == Imf::NO_COMPRESSION ? 0 : std::max(1, opts.threads);
  std::vector<Imath::half> halves(half ? size_t(bandRows) * w * nch : 0);
  const size_t es = half ? sizeof(Imath::half) : sizeof(float), xs = es * nch, ys = xs * w;
  try {
    if (threads > 1 && Imf::globalThreadCount() < threads) Imf::setGlobalThreadCount(threads);
    ExrStream stream(out);
    Imf::OutputFile exr(stream, header, threads);
    for (int y0 = dw.pMin.y; y0 < dw.pMax.y; y0 += bandRows) {
      const int y1 = std::min(dw.pMax.y, y0 + bandRows);
      const float* values = band(y0, y1);
      const char* data0 = reinterpret_cast<const char*>(values);
      if (half) {
        ToHalf(values, size_t(y1 - y0) * w * nch, halves.data(), st);
        data0 = reinterpret_cast<const char*>(halves.data());
      }
      // the band's frame buffer, addressed by absolute pixel coordinates
      const char* base = data0 - ptrdiff_t(dw.pMin.x) * ptrdiff_t(xs) - ptrdiff_t(y0) * ptrdiff_t(ys);
      Imf::FrameBuffer fb;
      for (size_t c = 0; c < nch; ++c)
        fb.insert(channels[c], Imf::Slice(half ? Imf::HALF : Imf::FLOAT, const_cast<char*>(base) + c * es, xs, ys));
      exr.setFrameBuffer(fb);
      exr.writePixels(y1 - y0);
    }
    // the destructor writes the line offset table (its errors stay in `out`)
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const InputError&) {
    throw;  // from the rows (a policy), or the output's own failure
  } catch (const std::exception& e) {
    out.ThrowIfFailed();  // the OS reason, when the write failed
    throw InputError("output " + out.Target() + ": " + e.what());
  }
  out.ThrowIfFailed();
}

}  // namespace

void CheckExrCompression(const std::string& name) { ParseCompression(name); }

void WriteExrImage(OutputFile& out, ImageFormat, const Image& img, const WriteOptions& opts, const Metadata& md,
                   const ExtraChannels& extra, WriteStats& st) {
  std::vector<std::string> channels = {"R", "G", "B"};
  for (auto& e : extra) channels.push_back(e.first);
  // a plain RGB image is written straight from its pixels
  std::vector<float, DefaultInitAllocator<float>> interleaved;
  if (!extra.empty()) interleaved = InterleaveChannels(img, extra);
  const float* values = extra.empty() ? img.rgb.data() : interleaved.data();
  const size_t rowValues = size_t(img.Width()) * channels.size();
  WriteExrInBands(out, img.fullResolution, img.dataWindow, channels, opts, md, std::max(1, img.Height()),
                  [&](int y0, int) { return values + size_t(y0 - img.dataWindow.pMin.y) * rowValues; }, st);
}

void WriteExrBands(OutputFile& out, Point2i fullResolution, const Bounds2i& dw, const RowSource& rows,
                   const WriteOptions& opts, const Metadata& md, WriteStats& st) {
  const int bandRows = BandRows(dw.Width(), dw.Height());
  std::vector<float> band(size_t(dw.Width()) * 3 * size_t(bandRows));
  WriteExrInBands(out, fullResolution, dw, {"R", "G", "B"}, opts, md, bandRows,
                  [&](int y0, int y1) {
                    rows(y0, y1, band.data());
                    return band.data();
                  },
                  st);
}

void WriteExr(OutputFile& out, const Imf::Header& header, const Imf::FrameBuffer& fb, int threads) {
  try {
    if (threads > 1 && Imf::globalThreadCount() < threads) Imf::setGlobalThreadCount(threads);
    ExrStream stream(out);
    Imf::OutputFile exr(stream, header, threads);
    exr.setFrameBuffer(fb);
    exr.writePixels(header.dataWindow().max.y - header.dataWindow().min.y + 1);
    // the destructor writes the line offset table (its errors stay in `out`)
  } catch (const std::exception& e) {
    out.ThrowIfFailed();  // the OS reason, when the write failed
    throw InputError("output " + out.Target() + ": " + e.what());
  }
  out.ThrowIfFailed();
}

}  // namespace pbrtfilm
