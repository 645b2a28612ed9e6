// What a reconstruction gives back: the developed image (or the film kept
// for the writer), the counts, timings and findings of the run. Its own
// header, so that the reports (report.h) and the bench read results without
// the pipeline's interface (reconstruct.h).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "image/develop.h"
#include "film/film.h"
#include "image/image_writer.h"
#include "base/memory_budget.h"
#include "image/reference_error.h"
#include "dump/sample_reader.h"
#include "pipeline/sample_select.h"
#include "pipeline/settings_resolve.h"
#include "film/tile_scheduler.h"

namespace pbrtfilm {

struct Timings {
  double setup = 0;    // open inputs, read headers, allocate the film
  double read = 0;     // seconds spent reading (by a worker, overlapping the accumulate phase)
  double accumulate = 0;  // the pass over the records: binning, accumulating, adding splats
  double develop = 0;
  double write = 0;
  double total = 0;
};

struct ReconstructResult {
  Header header;
  FilmSettings settings;
  Bounds2i croppedPixelBounds, sampleBounds;
  Image image;
  std::shared_ptr<const Image> reference;  // --reference, read before the work
  ErrorStats error;                        // the image's error against it
  SchedulerStats stats;
  DevelopStats develop;
  ReadStats read;
  WriteStats write;
  Timings timings;
  int threads = 1;
  size_t chunkRecords = 0;
  uint64_t peakRssBytes = 0;
  uint64_t filmBytes = 0;
  std::string kernel;
  std::vector<std::pair<std::string, std::vector<float>>> aovs;
  std::shared_ptr<Film> film;  // the accumulators, kept for --partial
  NonfiniteStats nonfinite;
  MemoryEstimate estimate;     // --dry-run
  std::vector<InputInfo> inputs;                     // --partial: provenance
  std::vector<uint64_t> inputHashes, inputRecords;   // per input: RecordsHash and count of its records
  Evidence evidence;                                 // ReportSettings::GatherEvidence(): what the records show
  bool dryRun = false;
  // --spp K (FilmOptions::sppLimit): what the selection left out.
  struct Spp {
    uint32_t limit = 0;                 // 0: off
    uint64_t dumpSpp = 0;               // N used for the splats' share (0: unknown)
    uint64_t samplesLeftOut = 0, splatsLeftOut = 0;
    uint64_t unindexed = 0;             // camera samples that took no index (reach no pixel)
    uint32_t maxSamplesPerPixel = 0;    // the most camera samples one pixel had in the dump
    double splatScaleFactor = 1;        // N / K on the splat scale (1: all kept)
  } spp;
  float developSplatScale = 1.f;        // the splat scale developed with (DevelopSettings::splatScale x the factor)
  // Half buffers (FilmOptions::WantsHalves): the two half images, developed,
  // and their weight sums; the estimate of the image's error from them.
  std::vector<Image> halves;
  std::vector<std::vector<float>> halfWeights;
  ErrorEstimate errorEstimate;
};

}  // namespace pbrtfilm
