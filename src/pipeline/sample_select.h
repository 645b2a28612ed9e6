// Camera samples by their index within their pixel (--spp K, half buffers).
//
// Each camera sample takes an index: how many camera samples of the same
// pixel came before it in dump order, over the whole run (all inputs, in
// order). Its pixel is Floor(pFilm) in the full-resolution raster. One
// counter per pixel over the widest film's sample bounds (plus a margin of
// two pixels) holds them: memory independent of the dump's size. A camera
// sample whose pFilm is not finite, or whose pixel lies outside that area,
// reaches no pixel of any film: it takes no index and passes as it is (it is
// counted, invalid or out of reach, as without these options). An invalid
// sample with a finite pFilm (NaN L, negative weight...) takes its index like
// any other: the renderer spent that sample slot, and the validity policy
// then decides about it if it is kept.
//
//   --spp K (FilmOptions::sppLimit): a camera sample is kept iff its index
//   < K. Splats carry no pixel of origin; they keep a K/N share (N the
//   dump's samples per pixel), spread evenly in dump order: splat j (0-based
//   over the run) is kept iff floor((j + 1) K / N) > floor(j K / N), and the
//   kept splats are developed with the splat scale times N / K (the scale a
//   K-spp render writes them with: 1/K where the render's was 1/N). K >= N
//   (N known) keeps every record: the image is the dump's own, bit for bit,
//   although a pixel may hold a few more than N samples (a pFilm of x + u,
//   u just below 1, rounds to x + 1 in float: the next pixel's).
//   Half buffers: a kept camera sample with an even index goes to half 0,
//   one with an odd index to half 1 (SampleChunk::half); the kept splats
//   alternate the same way by their index among the kept splats.
//
// The pass is serial, in dump order (the indices are the same for every
// thread count and chunk size), and runs in the read, which the scheduler
// overlaps with the accumulation of the previous chunk.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "base/geometry.h"
#include "image/image.h"
#include "dump/sample_reader.h"

namespace pbrtfilm {

struct SelectOptions {
  uint32_t sppLimit = 0;      // 0: every camera sample
  bool halves = false;        // fill SampleChunk::half
  Bounds2i pixels;            // the pixels whose samples take an index
  uint64_t dumpSpp = 0;       // N, for the splats' share; 0: unknown (splats are then an error under sppLimit)
  bool oneInput = true;       // K >= N keeps every sample only when N is the stream's (one input)
};

struct SelectStats {
  uint64_t samplesLeftOut = 0;  // camera samples with an index >= K
  uint64_t splatsLeftOut = 0;
  uint64_t unindexed = 0;       // camera samples that took no index (pFilm not finite, or outside `pixels`)
  uint32_t maxIndex = 0;        // the largest index seen + 1: the most samples of one pixel
};

// Wraps a source: its chunks come out with the records left out removed
// (their spans split so that messages still name each record's place) and,
// with halves, SampleChunk::half filled.
class SampleSelector : public SampleSource {
 public:
  SampleSelector(std::unique_ptr<SampleSource> inner, const SelectOptions& o);
  const Header& GetHeader() const override { return inner_->GetHeader(); }
  bool Next(SampleChunk& chunk) override;
  const ReadStats& Stats() const override { return inner_->Stats(); }
  std::string Name() const override { return inner_->Name(); }
  uint64_t TotalBytes() const override { return inner_->TotalBytes(); }
  uint64_t BytesRead() const override { return inner_->BytesRead(); }
  std::vector<InputInfo> Inputs() const override { return inner_->Inputs(); }
  void SetChunking(const ReaderOptions& o) override { inner_->SetChunking(o); }
  const SelectStats& Selection() const { return stats_; }
  // The factor on the splat scale (N / K, or 1).
  double SplatScaleFactor() const;

 private:
  std::unique_ptr<SampleSource> inner_;
  SelectOptions o_;
  std::vector<uint32_t> counter_;
  uint64_t splatRemainder_ = 0, keptSplats_ = 0;
  bool keepAll_ = false;  // K >= N
  uint64_t seenSamples_ = 0, seenSplats_ = 0;  // records read so far (SampleChunk::sampleIndex)
  SelectStats stats_;
  std::vector<uint8_t> keep_;
  std::vector<RecordSpan> spans_;
};

// The error of an image estimated from its two half buffers, with no
// reference (docs/ERROR_ESTIMATE.md): over the pixels and the R, G, B values
// finite in the image and both halves,
//   MSE ~= mean( a (1 - a) (H0 - H1)^2 ),  a = W0 / (W0 + W1)
// (W the halves' filter weight sums at the pixel, a = 1/2 where they are not
// both positive; a pixel where one of them is 0, no sample of that half
// reaching it, is left out). For independent halves E[(H0 - H1)^2] = V0 + V1 and the
// variance of the full pixel mean is a(1 - a)(V0 + V1), so this is an
// unbiased estimate of the variance part of the MSE; the bias of the
// weighted mean (O(1/n)) is not in it.
struct ErrorEstimate {
  bool have = false;
  double mse = 0, rmse = 0;
  double relMse = 0;           // mean( a(1-a)(H0-H1)^2 / (I^2 + 1e-2) ), the --reference relMSE's form
  uint64_t values = 0;         // values estimated (pixels x 3)
  uint64_t nonfinite = 0;      // values left out (not finite in the image or a half)
  uint64_t pixelsHalfEmpty = 0;  // pixels left out: no sample of one of the halves reaches them
  std::string unavailable;     // why not, when !have
};
// `w0`, `w1`: the halves' weight sums per pixel (row-major over the image's
// data window), or empty for a = 1/2.
ErrorEstimate EstimateError(const Image& full, const Image& h0, const Image& h1, const std::vector<float>& w0,
                            const std::vector<float>& w1);

}  // namespace pbrtfilm
