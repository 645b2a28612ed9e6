// Image output, format by extension: EXR through OpenEXR, PFM in pbrt-v3's
// layout by our own writer, PNG/TIFF/HDR through OpenImageIO (loaded on
// demand, see oiio_module.h). Every byte goes through a checked OutputFile
// (output_file.h): a failure anywhere leaves the old file and no temporary.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "image/display_transform.h"
#include "image/image.h"
#include "base/output_file.h"

namespace pbrtfilm {

enum class ImageFormat { EXR, PNG, PFM, TIFF, HDR };

// What a format keeps of the metadata: nothing (PFM, HDR), text only (PNG:
// a float is kept only if written as a string), strings and floats (EXR, TIFF).
enum class Attributes { None, Text, Typed };
struct WriteOptions;
struct Metadata;
struct WriteStats;
using ExtraChannels = std::vector<std::pair<std::string, std::vector<float>>>;
// An image produced band by band: fills rows [y0, y1) of the data window
// (image coordinates), width * 3 floats per row, into `rgb`.
using RowSource = std::function<void(int y0, int y1, float* rgb)>;
// A format's writers (format_writers.h; one file per writer). The image is
// already scaled by --exposure and the metadata records the display options.
using WholeImageWriter = void (*)(OutputFile& out, ImageFormat fmt, const Image& img, const WriteOptions& opts,
                                  const Metadata& md, const ExtraChannels& extra, WriteStats& st);
using BandWriter = void (*)(OutputFile& out, Point2i fullResolution, const Bounds2i& dataWindow, const RowSource& rows,
                            const WriteOptions& opts, const Metadata& md, WriteStats& st);

// Each output format described in one place: how it is named and recognised,
// what it stores and the functions that write it. WriteImage and
// WriteImageRows dispatch through it, the option checks and the memory
// estimate read it: a new format is a row here and its writer's file (a
// format OpenImageIO writes: the row alone).
struct FormatSpec {
  ImageFormat format;
  const char* label;               // "EXR", in messages
  const char* writer;              // the OpenImageIO format name ("openexr"); FormatName
  std::vector<const char*> names;  // file extensions and --format names (also `writer`), the usual one first
  bool eightBit;                   // 8-bit sRGB (values clamped, NaN written as 0)
  bool halfAndCompression;         // --half and --exr-compression apply
  bool extraChannels;              // --aov channels after R, G, B
  Attributes attributes;           // which of the pbrtfilm:* attributes it keeps
  bool readsImage;                 // float R, G, B written from the image itself (no interleaved copy),
                                   // unless extra channels or --half make the writer build one
  WholeImageWriter write;          // the whole image
  BandWriter writeBands;           // band by band, never whole (R, G, B only); nullptr: through a whole image
  bool banded() const { return writeBands != nullptr; }
};
const std::vector<FormatSpec>& AllFormats();
const FormatSpec& SpecOf(ImageFormat f);
// Format from the file extension (case-insensitive); throws UsageError.
ImageFormat FormatFromPath(const std::string& path);
// --format NAME (exr, pfm, png, tif/tiff, hdr); throws UsageError.
ImageFormat ParseImageFormat(const std::string& name);
// The format of an output: `format` when given (--format, it overrides the
// extension), else the extension; "-" (stdout) needs --format.
ImageFormat OutputFormat(const std::string& path, const std::string& format);
const char* FormatName(ImageFormat f);

struct WriteOptions {
  bool half = false;  // EXR only: half-float channels (overflow clamped to +-65504 and counted)
  int threads = 1;    // EXR compression threads
  std::string exrCompression;  // "" (= none), none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab
  OutputOptions output;        // --fsync
  DisplayTransform display;    // --exposure (every format), --tonemap (8-bit outputs only)
};

// Throws UsageError if the options do not apply to the format (--half,
// --exr-compression other than EXR; extra channels other than EXR/TIFF;
// --tonemap other than a display-referred 8-bit format; a non-finite or
// out-of-range --exposure) or name an unknown compression.
void ValidateWriteOptions(ImageFormat fmt, const WriteOptions& opts, size_t extraChannels);

// Key/value metadata, stored as EXR/TIFF/PNG attributes ("pbrtfilm:<key>").
struct Metadata {
  std::vector<std::pair<std::string, std::string>> strings;
  std::vector<std::pair<std::string, float>> floats;
};

struct WriteStats {
  uint64_t halfOverflow = 0;  // values clamped to the half range
  uint64_t nanWritten = 0;    // NaN written as 0 (8-bit formats)
};

// Writes `img` to `path` atomically. Extra channels (name, values) are written
// after R, G, B (EXR, TIFF).
WriteStats WriteImage(const std::string& path, const Image& img, const WriteOptions& opts, const Metadata& md,
                      const ExtraChannels& extra = {});
// The same into an OutputFile opened before the work; the caller commits it.
WriteStats WriteImage(OutputFile& out, ImageFormat fmt, const Image& img, const WriteOptions& opts, const Metadata& md,
                      const ExtraChannels& extra = {});

// Writes the image `rows` produces without holding it whole: EXR (RGB, float
// or half) in bands of 64 rows from the top, PFM in bands from the bottom;
// the same bytes as WriteImage of the whole image. Other formats (and extra
// channels) go through a whole image.
WriteStats WriteImageRows(OutputFile& out, ImageFormat fmt, Point2i fullResolution, const Bounds2i& dataWindow,
                          const RowSource& rows, const WriteOptions& opts, const Metadata& md);
// Rows per band: up to 64, as many as fit 8 MiB of float RGB, at least 1.
inline int BandRows(int width, int height) {
  const long long fit = (8ll << 20) / (12ll * (width > 0 ? width : 1));
  long long r = fit < 64 ? fit : 64;
  if (r > height) r = height;
  return r < 1 ? 1 : int(r);
}

// Image comparison (compare): src/image/compare.h.

// Loads the OpenImageIO module once and returns its function `name`;
// throws InputError (starting with `what`) when it cannot.
void* OiioSymbol(const char* name, const std::string& what);

// Where the OpenImageIO module is looked for: $PBRTFILM_OIIO_MODULE, else
// libpbrtfilm_oiio.so beside the executable, else the loader's search path.
std::string OiioModulePath();
// A function of the OpenImageIO module (oiio_module.h), loaded on first use;
// throws InputError (naming `what`) when the module or the function is missing.
void* OiioModuleFunction(const char* name, const std::string& what);

}  // namespace pbrtfilm
