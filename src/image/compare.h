// compare: two images read by pbrtfilm itself (EXR, PFM) or through
// OpenImageIO (any format it reads; a stream, "-" or a pipe such as
// /dev/fd/63, is read into memory first), their
// figures and pixel counts against the verdict's rules (verdict.h), and the
// difference images.
#pragma once
#include <string>
#include <vector>

#include "image/image.h"
#include "image/verdict.h"

namespace pbrtfilm {

// Who reads the two images: Auto, pbrtfilm itself when both are EXR or PFM
// it can vouch for (read_image.h), else OpenImageIO; OpenImageIO, always
// (the tests compare the two readings).
enum class CompareReader { Auto, OpenImageIO };
struct CompareOptions {
  double relEps = 1e-2;   // relMSE = mean((A-B)^2 / (B^2 + eps))
  PixelRules rules;       // the pixels over each are counted
  bool keepPixels = false;  // keep A and B (CompareResult::a, b) for the difference images
  CompareReader reader = CompareReader::Auto;
};
struct CompareResult {
  DiffStats stats;            // over the union of the data windows, R, G, B
  int channelsA = 0, channelsB = 0;
  bool sameDataWindow = true;
  Point2i fullResolution;
  Bounds2i window;            // the union of the data windows
  std::vector<float> a, b;    // R, G, B over `window` (keepPixels); 0 outside an image's data window
  bool readNatively = false;  // read by pbrtfilm itself (CompareReader::Auto), not by OpenImageIO
};
// Throws CannotJudgeError naming the input (unreadable, other display
// windows, fewer than 3 channels), UsageError (a partial film; both "-").
CompareResult CompareImages(const std::string& a, const std::string& b, const CompareOptions& opts = {});
// An input's name in messages: "stdin" for "-".
std::string InputName(const std::string& path);
// The image format a stream's first bytes announce, as an extension ("exr",
// "pfm", "png", "tif", "hdr", "jpg"), or "" when unknown.
std::string SniffImageFormat(const std::string& bytes);

// |A - B| * scale per value (a NaN/Inf of A that B lacks: Inf; the same class in both: 0).
Image AbsDiffImage(const CompareResult& r, double scale);
// (A - B) * scale per value (the same non-finite class in both: 0).
Image SignedDiffImage(const CompareResult& r, double scale);
struct Heatmap {
  Image image;       // linear RGB: viridis of each pixel's largest |A - B|; NaN/Inf of A that B lacks: magenta
  double top = 0;    // the difference at the top of the map (brighter ones clip to it)
  double bottom = 0; // at the bottom: 0, or top / 1e6 on the log scale
  bool log = false;
};
// top <= 0 or NaN: the largest finite pixel difference.
Heatmap HeatmapImage(const CompareResult& r, double top, bool log);
// Viridis at t in [0, 1], linear RGB (its sRGB anchors decoded).
void Viridis(double t, float rgb[3]);

}  // namespace pbrtfilm
