// compare's verdict (`pbrtfilm compare`, the API's CompareImageFiles): two
// images compared (compare.h) and judged by the threshold options
// (verdict.h), its report as a line of text or as JSON (schema
// pbrtfilm-compare/2, docs/STATS.md), and its difference images with their
// metadata.
#pragma once
#include <string>

#include "image/compare.h"
#include "image/image_writer.h"
#include "image/verdict.h"

namespace pbrtfilm {

struct JudgedComparison {
  CompareResult result;  // default (empty) when the images could not be read
  Verdict verdict;
  bool read = false;     // both images were read (else the verdict is cannot-judge, with the reason)
};

// CompareImages with the verdict's pixel rules, then Judge. An image that
// cannot be judged (CannotJudgeError: unreadable, other sizes, fewer than 3
// channels) is a cannot-judge verdict, not an exception; UsageError (a
// partial film, both "-") still throws.
JudgedComparison CompareAndJudge(const std::string& a, const std::string& b, const VerdictOptions& vo,
                                 double relEps = 1e-2, bool keepPixels = false);

// The report of `pbrtfilm compare --json` (schema pbrtfilm-compare/2), two-space indented, with a final newline.
std::string CompareJson(const std::string& a, const std::string& b, const VerdictOptions& vo, const JudgedComparison& j);
// The one-line report of `pbrtfilm compare` (figures, notes, the verdict and its reasons), with its newline.
std::string CompareLine(const VerdictOptions& vo, const JudgedComparison& j);

// compare's difference images: |A - B|, A - B, or the viridis heat map.
enum class DiffKind { Abs, Signed, Heatmap };
struct DiffImageOptions {
  double scale = 1;        // of Abs and Signed
  double heatmapMax = 0;   // the top of the heat map (<= 0: the largest difference)
  bool heatmapLog = false;
};
// The image of that kind (from a result with keepPixels) and its metadata
// (diff_of "A - B"; the heat map's scale as text in a PNG, as floats elsewhere).
Image DiffOutputImage(const CompareResult& r, DiffKind kind, const DiffImageOptions& o, ImageFormat format,
                      const std::string& a, const std::string& b, Metadata& md);

}  // namespace pbrtfilm
