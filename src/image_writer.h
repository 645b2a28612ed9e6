// Image output, format by extension: EXR through OpenEXR, PFM in pbrt-v3's
// layout by our own writer, PNG/TIFF/HDR through OpenImageIO (loaded on
// demand, see oiio_module.h). Every file is written to a temporary name
// beside the target and renamed, so a failure leaves no partial image.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "film.h"

namespace pbrtfilm {

enum class ImageFormat { EXR, PNG, PFM, TIFF, HDR };
// Format from the file extension (case-insensitive); throws UsageError.
ImageFormat FormatFromPath(const std::string& path);
const char* FormatName(ImageFormat f);

struct WriteOptions {
  bool half = false;  // EXR only: half-float channels (overflow clamped to +-65504 and counted)
  int threads = 1;    // EXR compression threads
  std::string exrCompression = "none";  // none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab
};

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
// after R, G, B where the format allows (EXR, TIFF).
WriteStats WriteImage(const std::string& path, const Image& img, const WriteOptions& opts, const Metadata& md,
                      const std::vector<std::pair<std::string, std::vector<float>>>& extra = {});

// Throws UsageError/InputError now if `path` cannot be written later
// (unknown extension, missing or unwritable folder, a directory).
void CheckOutputPath(const std::string& path);
// True if both paths name the same existing file (links included).
bool SameFile(const std::string& a, const std::string& b);

// Image comparison through OpenImageIO (ImageBufAlgo::compare), over the union
// of the data windows; the display windows must agree.
struct CompareResult {
  double meanAbs = 0, rmse = 0, psnr = 0, maxAbs = 0, relMse = 0;
  int maxX = 0, maxY = 0, maxC = 0;
  uint64_t values = 0;
  bool sameDataWindow = true;
};
CompareResult CompareImages(const std::string& a, const std::string& b, double relEps = 1e-2);

// Where the OpenImageIO module is looked for: $PBRTFILM_OIIO_MODULE, else
// libpbrtfilm_oiio.so beside the executable, else the loader's search path.
std::string OiioModulePath();

}  // namespace pbrtfilm
