// pbrtfilm explain: which records make a pixel's value (fireflies explained).
// One streaming pass over the dump in bounded memory (a top-K heap per pixel),
// with the film settings, filter and validity policies of `reconstruct`.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "pipeline/reconstruct.h"

namespace pbrtfilm {

struct ExplainOptions {
  ReconstructOptions rec;       // inputs, filter, table, crop, clamp, scales, policies
  std::vector<Point2i> pixels;  // image coordinates, inside the crop
  int top = 10;
};

// One record's part in a pixel's value.
struct Contribution {
  uint32_t kind = 1;       // 1 camera sample, 2 splat
  uint64_t index = 0;      // record index of its kind, 0-based over all inputs (as reconstruct's messages)
  std::string file;        // the input it is in
  bool json = false;
  uint64_t offset = 0;     // binary: byte offset of the record; JSON: index in "samples"/"splats"
  Record rec;              // as read (L before the luminance clamp)
  double filterWeight = 0; // camera samples: the film's weight at this pixel; splats: 1
  double value[3] = {0, 0, 0};  // its part of the developed pixel (RGB, scale and splat scale applied)
  double share = 0;        // its luminance part / the pixel's luminance
  std::string Where() const;  // "file:offset" or "file: samples[i]"
};

struct PixelExplanation {
  Point2i pixel;
  double value[3] = {0, 0, 0};    // the developed pixel (as reconstruct writes it, before rounding to float)
  double without[3] = {0, 0, 0};  // the same without the top records
  uint64_t samples = 0, splats = 0;  // records reaching it
  double weightSum = 0;
  std::vector<Contribution> top;  // largest |luminance part| first
};

// One pass over the dump, then each pixel's explanation in the order of
// o.pixels, handed to `each` as soon as it is finished (its records are then
// freed): the report streams. Before reading, the memory the pass holds (the
// top records of every pixel, bounded by the records the inputs can hold) is
// checked against what the process may use (memory_budget.h): beyond it,
// InputError before allocating, with both figures.
void ExplainEach(const ExplainOptions& o, const std::function<void(PixelExplanation&&)>& each);
std::vector<PixelExplanation> Explain(const ExplainOptions& o);  // ExplainEach, collected
// The n pixels of largest luminance in the reconstruction (ties: the first in
// row order), for --top-pixels: a full reconstruction in memory, so the
// dump is read twice (refused on stdin).
std::vector<Point2i> BrightestPixels(const ReconstructOptions& o, int n);

std::string ExplainText(const PixelExplanation& e);  // one pixel's lines
std::string ExplainText(const std::vector<PixelExplanation>& e);
// {"pixel": [x, y], "value": [r, g, b], "value_without_top": [...], "top": [...]}, an array of them for several pixels
std::string ExplainJson(const std::vector<PixelExplanation>& e);
// The same streamed: one pixel's object, indented as an element of the array when `inArray`
// (the caller writes "[\n", ",\n" between the elements and "\n]\n").
std::string ExplainJsonPixel(const PixelExplanation& e, bool inArray);

}  // namespace pbrtfilm
