// The develop-and-write tail shared by reconstruct and merge: a film's
// accumulators or its developed image, into an output opened before the work.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "image/develop.h"
#include "film/film.h"
#include "image/image_writer.h"
#include "pipeline/reconstruct_options.h"
#include "image/reference_error.h"
#include "pipeline/sample_select.h"

namespace pbrtfilm {

struct FilmOutputJob {
  ImageFormat format = ImageFormat::EXR;
  WriteOptions write;
  DevelopOptions develop;              // splat scale, scale, threads
  NonfinitePolicy nonfinite = NonfinitePolicy::Keep;
  std::vector<std::string> aovs;
  bool partial = false;                // the accumulators (docs/MERGING.md), not an image
  const Image* reference = nullptr;    // --reference: the error of the written image against it
  std::string referencePath;
  PixelRules rules;                    // the pixels over each are counted (ErrorStats::diff)
  // Half buffers (sample_select.h): the two half images and their weight
  // sums, for the "half" and per-channel "variance" channels and the error
  // estimate (FilmOutputResult::estimate); null without them.
  const std::vector<Image>* halves = nullptr;
  const std::vector<std::vector<float>>* halfWeights = nullptr;
};

struct FilmOutputResult {
  DevelopStats develop;
  NonfiniteStats nonfinite;
  WriteStats write;
  ErrorStats error;                    // against job.reference
  double developSeconds = 0, writeSeconds = 0;
  ErrorEstimate estimate;              // from job.halves
};

// The channels of AOV `name` of `film`: "weight", "count", "variance" (the
// luminance variance, and with half buffers also variance.R, variance.G,
// variance.B: a(1-a)(H0 - H1)^2 per channel, sample_select.h), "half"
// (half0.R ... half1.B, from `halves`).
void AppendAovChannels(const Film& film, const std::string& name, const std::vector<Image>* halves,
                       const std::vector<std::vector<float>>* halfWeights,
                       std::vector<std::pair<std::string, std::vector<float>>>& out);
// The estimate from the half buffers, or an unavailable one.
ErrorEstimate EstimateFromHalves(const Image& img, const std::vector<Image>* halves,
                                 const std::vector<std::vector<float>>* halfWeights);

// The image's metadata, from the develop and non-finite counts (known before
// the first byte is written).
using MetadataFn = std::function<Metadata(const DevelopStats&, const NonfiniteStats&)>;

// Writes `film` to `out` (not committed): its accumulators (partial); band by
// band for a banded format without AOVs (the counts come from a first pass
// over the film, so the whole image is never held); else the whole image and
// its AOVs. The non-finite policy applies to the image (an error throws
// before anything is written).
// The film is released (the caller's reference moved in) once a whole image
// and its AOVs are developed, so that it and the write buffers are not held
// together.
FilmOutputResult WriteFilm(OutputFile& out, std::shared_ptr<Film> film, const FilmOutputJob& job,
                           const MetadataFn& metadata);

// Counts (and with Zero clears, with Error refuses) non-finite pixels.
NonfiniteStats ApplyNonfinitePolicy(Image& img, NonfinitePolicy policy, const std::string& output);

}  // namespace pbrtfilm
