#include "pipeline/film_output.h"
#include "base/clock.h"

#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "base/errors.h"
#include "image/partial.h"

namespace pbrtfilm {


// Counts the non-finite pixels of rows starting at image row y0 (and zeroes
// them when `zero`), in row order, so the first one is the first in the image.
static void ScanNonfinite(float* rgb, size_t pixels, const Bounds2i& dw, int y0, bool zero, NonfiniteStats& st) {
  const int w = std::max(1, dw.Width());
  for (size_t p = 0; p < pixels; ++p) {
    float* v = rgb + p * 3;
    const bool nan = std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2]);
    const bool inf = !nan && (std::isinf(v[0]) || std::isinf(v[1]) || std::isinf(v[2]));
    if (!nan && !inf) continue;
    if (st.nan + st.inf == 0) st.first = {dw.pMin.x + int(p % size_t(w)), y0 + int(p / size_t(w))};
    (nan ? st.nan : st.inf) += 1;
    if (zero) v[0] = v[1] = v[2] = 0.f;
  }
}

static void CheckNonfinite(NonfiniteStats& st, NonfinitePolicy policy, const std::string& output) {
  if (policy == NonfinitePolicy::Error && st.nan + st.inf)
    throw InputError("output " + output + ": " + std::to_string(st.nan + st.inf) + " pixel" +
                     (st.nan + st.inf == 1 ? "" : "s") + " would be non-finite (NaN " + std::to_string(st.nan) +
                     ", Inf " + std::to_string(st.inf) + "; first at (" + std::to_string(st.first.x) + ", " +
                     std::to_string(st.first.y) + ")) and --nonfinite error is set; --nonfinite keep writes them, zero writes 0");
  st.zeroed = policy == NonfinitePolicy::Zero;
}

NonfiniteStats ApplyNonfinitePolicy(Image& img, NonfinitePolicy policy, const std::string& output) {
  NonfiniteStats st;
  ScanNonfinite(img.rgb.data(), img.rgb.size() / 3, img.dataWindow, img.dataWindow.pMin.y,
                policy == NonfinitePolicy::Zero, st);
  CheckNonfinite(st, policy, output);
  return st;
}

FilmOutputResult WriteFilm(OutputFile& out, std::shared_ptr<Film> filmPtr, const FilmOutputJob& job,
                           const MetadataFn& metadata) {
  const Film& film = *filmPtr;
  FilmOutputResult r;
  const auto t0 = Clock::now();
  if (job.partial) {
    const Metadata md = metadata(r.develop, r.nonfinite);
    WritePartial(out, film, md, job.write);
    r.writeSeconds = Seconds(t0, Clock::now());
    return r;
  }
  const Bounds2i dw = film.GetCroppedPixelBounds();
  if (SpecOf(job.format).banded() && job.aovs.empty() && !job.halves) {
    // the counts the metadata needs, from a first pass in bands; the writer
    // develops the bands again as it writes them
    const int bandRows = BandRows(dw.Width(), dw.Height());
    std::vector<float> band(size_t(dw.Width()) * 3 * size_t(bandRows));
    std::optional<ErrorAccumulator> err;
    if (job.reference) err.emplace(*job.reference, job.referencePath, film.FullResolution(), dw, job.rules);
    for (int y0 = dw.pMin.y; y0 < dw.pMax.y; y0 += bandRows) {
      const int y1 = std::min(dw.pMax.y, y0 + bandRows);
      DevelopRows(film, job.develop, y0, y1, band.data(), &r.develop);
      // counted, then zeroed as they will be written (the error is the written image's)
      ScanNonfinite(band.data(), size_t(y1 - y0) * size_t(dw.Width()), dw, y0, job.nonfinite == NonfinitePolicy::Zero,
                    r.nonfinite);
      if (err) err->AddRows(y0, y1, band.data());
    }
    if (err) r.error = err->Finish();
    CheckNonfinite(r.nonfinite, job.nonfinite, out.Target());
    const Metadata md = metadata(r.develop, r.nonfinite);
    const auto t1 = Clock::now();
    r.developSeconds = Seconds(t0, t1);
    const bool zero = job.nonfinite == NonfinitePolicy::Zero;
    NonfiniteStats again;
    r.write = WriteImageRows(
        out, job.format, film.FullResolution(), dw,
        [&](int y0, int y1, float* rgb) {
          DevelopRows(film, job.develop, y0, y1, rgb, nullptr);
          ScanNonfinite(rgb, size_t(y1 - y0) * size_t(dw.Width()), dw, y0, zero, again);
        },
        job.write, md);
    r.writeSeconds = Seconds(t1, Clock::now());
    return r;
  }
  Image img = Develop(film, job.develop, &r.develop);
  r.nonfinite = ApplyNonfinitePolicy(img, job.nonfinite, out.Target());
  if (job.reference) r.error = ImageError(img, *job.reference, job.referencePath, job.rules);
  if (job.halves) r.estimate = EstimateFromHalves(img, job.halves, job.halfWeights);
  std::vector<std::pair<std::string, std::vector<float>>> aovs;
  for (const std::string& a : job.aovs) AppendAovChannels(film, a, job.halves, job.halfWeights, aovs);
  filmPtr.reset();  // the image and its AOVs hold it all
  const Metadata md = metadata(r.develop, r.nonfinite);
  const auto t1 = Clock::now();
  r.developSeconds = Seconds(t0, t1);
  r.write = WriteImage(out, job.format, img, job.write, md, aovs);
  r.writeSeconds = Seconds(t1, Clock::now());
  return r;
}

void AppendAovChannels(const Film& film, const std::string& name, const std::vector<Image>* halves,
                       const std::vector<std::vector<float>>* halfWeights,
                       std::vector<std::pair<std::string, std::vector<float>>>& out) {
  static const char* const kRgb[3] = {"R", "G", "B"};
  if (name == "half") {
    if (!halves || halves->size() != 2) throw std::logic_error("--aov half without half buffers");
    for (int h = 0; h < 2; ++h)
      for (int c = 0; c < 3; ++c) {
        const Image& img = (*halves)[size_t(h)];
        std::vector<float> ch(img.rgb.size() / 3);
        for (size_t p = 0; p < ch.size(); ++p) ch[p] = img.rgb[p * 3 + size_t(c)];
        out.push_back({"half" + std::to_string(h) + "." + kRgb[c], std::move(ch)});
      }
    return;
  }
  out.push_back({name, AovChannel(film, name)});
  if (name != "variance" || !halves || halves->size() != 2) return;
  const Image &h0 = (*halves)[0], &h1 = (*halves)[1];
  const size_t px = h0.rgb.size() / 3;
  const bool weighted = halfWeights && halfWeights->size() == 2 && (*halfWeights)[0].size() == px &&
                        (*halfWeights)[1].size() == px;
  for (int c = 0; c < 3; ++c) {
    std::vector<float> ch(px);
    for (size_t p = 0; p < px; ++p) {
      double a = 0.5;
      if (weighted && ((*halfWeights)[0][p] == 0 || (*halfWeights)[1][p] == 0)) {
        ch[p] = 0.f;  // no sample of one half reaches it (a = 0 or 1): nothing to estimate from
        continue;
      }
      if (weighted && (*halfWeights)[0][p] > 0 && (*halfWeights)[1][p] > 0)
        a = double((*halfWeights)[0][p]) / (double((*halfWeights)[0][p]) + double((*halfWeights)[1][p]));
      const double d = double(h0.rgb[p * 3 + size_t(c)]) - double(h1.rgb[p * 3 + size_t(c)]);
      ch[p] = float(a * (1 - a) * d * d);
    }
    out.push_back({std::string("variance.") + kRgb[c], std::move(ch)});
  }
}

ErrorEstimate EstimateFromHalves(const Image& img, const std::vector<Image>* halves,
                                 const std::vector<std::vector<float>>* halfWeights) {
  if (!halves || halves->size() != 2) return ErrorEstimate{};
  static const std::vector<float> none;
  const bool w = halfWeights && halfWeights->size() == 2;
  return EstimateError(img, (*halves)[0], (*halves)[1], w ? (*halfWeights)[0] : none, w ? (*halfWeights)[1] : none);
}

}  // namespace pbrtfilm
