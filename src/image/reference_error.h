// --reference: a film's error against a reference image (a high-spp render of
// the same scene), computed while the film is developed, so that one run over
// a dump gives a time/error table across filters and radii.
#pragma once
#include <cstdint>
#include <string>

#include "image/image.h"
#include "image/verdict.h"

namespace pbrtfilm {

// The reference, read whole: EXR (R, G, B as float, through OpenEXR) or PFM.
// Its size is checked against the film's full resolution before its pixels
// are read. Throws CannotJudgeError naming the file (UsageError: not EXR/PFM).
// A PFM (no windows) of the size of `crop` (the film's cropped pixel bounds),
// when given, is taken as the crop: pbrt-v3 writes a cropped render so.
Image ReadReferenceImage(const std::string& path, Point2i fullResolution, const Bounds2i* crop = nullptr);
// Throws UsageError unless the name ends in .exr or .pfm.
void CheckReferenceName(const std::string& path);

struct ErrorStats {
  bool have = false;
  std::string reference;          // its path
  double rmse = 0;                // sqrt(mean((A - R)^2)) over the finite values
  double relMse = 0;              // mean((A - R)^2 / (R^2 + 1e-2)), as compare
  double maxAbs = 0;              // max |A - R|
  int maxX = 0, maxY = 0;         // where
  uint64_t values = 0;            // values compared (pixels x 3)
  uint64_t nonfinite = 0;         // values non-finite in A or R (not in the metrics)
  DiffStats diff;                 // the same figures, and the pixels over the verdict's rules (verdict.h)
  bool Comparable() const { return have && values > 0; }
};

// The error of a whole developed image.
// `rules`: the pixels over each are counted (DiffStats::failing...).
ErrorStats ImageError(const Image& img, const Image& reference, const std::string& path, const PixelRules& rules = {});

// Accumulates the error of rows of a developed image against the reference,
// in row order (the sums are the same whatever the banding).
class ErrorAccumulator {
 public:
  // Throws CannotJudgeError when the reference's display window differs from
  // the film's full resolution or its data window does not cover `dataWindow`.
  ErrorAccumulator(const Image& reference, const std::string& path, Point2i fullResolution, const Bounds2i& dataWindow,
                   const PixelRules& rules = {});
  // Rows [y0, y1) of the data window, width * 3 floats each.
  void AddRows(int y0, int y1, const float* rgb);
  ErrorStats Finish() const;

 private:
  const Image& ref_;
  std::string path_;
  Bounds2i dw_;
  DiffAccumulator acc_;
};

}  // namespace pbrtfilm
