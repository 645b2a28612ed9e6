// ReconstructOptions: the checks that need no dump, and what the options
// mean for the writer.
#include "pipeline/reconstruct_options.h"

#include <cmath>

#include "base/errors.h"
#include "filter/filter_table.h"
#include "image/reference_error.h"

namespace pbrtfilm {

void ReconstructOptions::Validate() const {
  const ReconstructOptions& o = *this;
  if (o.read.inputs.empty() && !o.read.source) throw UsageError("no input dump given");
  if (o.film.tableSize < 0 || o.film.tableSize > 65536) throw UsageError("--filter-table: expected 1..65536 or 'exact'");
  ValidateFilterTable(o.film.filter, o.film.tableSize);
  if (o.film.crop) {
    const auto& c = *o.film.crop;
    for (float v : c)
      if (!(v >= 0.f && v <= 1.f)) throw UsageError("--crop: crop window values must be in [0, 1]");
    if (!(c[0] < c[1]) || !(c[2] < c[3]))
      throw UsageError("--crop: crop window is inverted or empty, expected x0 < x1 and y0 < y1");
  }
  if (!(o.film.maxSampleLuminance > 0)) throw UsageError("--max-sample-luminance must be > 0 (inf: no clamp)");
  if (!std::isfinite(o.develop.splatScale)) throw UsageError("--splat-scale must be finite");
  if (!std::isfinite(o.develop.scale)) throw UsageError("--scale must be finite");
  if (!(o.film.lobeThreshold >= 0 && o.film.lobeThreshold < 1)) throw UsageError("--lobe-threshold must be in [0, 1)");
  if (o.film.invalid == InvalidPolicy::Keep) throw UsageError("--invalid keep is not a policy; NaN/Inf cannot be kept");
  if (o.read.memoryBytes < (1u << 20)) throw UsageError("--memory must be at least 1 MiB");
  if (o.read.threads < 0) throw UsageError("--threads must be >= 1");
  bool stats = o.write.partial;
  for (const std::string& a : o.develop.aovs) {
    if (a != "weight" && a != "count" && a != "variance" && a != "half")
      throw UsageError("--aov: unknown channel \"" + a + "\", expected weight, count, variance or half");
    stats |= a == "count" || a == "variance";
  }
  if (o.film.floatAccumulation && stats)
    throw UsageError("--precision float is for comparisons with pbrt-v3; it does not combine with --partial or --aov count/variance");
  if (o.film.pbrtReplay) {
    if (o.film.floatAccumulation) throw UsageError("--precision is either float or pbrt-v3");
    if (o.write.partial || !o.develop.aovs.empty())
      throw UsageError("--precision pbrt-v3 replays pbrt-v3's float film, which has no partial films or AOVs");
    if (o.film.tableSize != 16) throw UsageError("--precision pbrt-v3 uses pbrt-v3's 16-bin filter table (--filter-table 16)");
    if (o.film.lobes == LobePolicy::Positive)
      throw UsageError("--precision pbrt-v3 keeps pbrt-v3's values; --negative-lobes positive does not apply");
  }
  if (o.film.sppLimit && o.write.partial)
    throw UsageError("--spp: a partial film (--partial) keeps every sample for merge; reconstruct --spp without --partial");
  if (o.film.halfBuffers && o.write.partial)
    throw UsageError("--estimate-error: a partial film (--partial) is no image to estimate; merge it first");
  if (o.film.halfBuffers && o.film.pbrtReplay)
    throw UsageError("--estimate-error: --precision pbrt-v3 replays pbrt-v3's float film, which has no half buffers");
  if (!o.report.reference.empty()) CheckReferenceName(o.report.reference);
  if (!o.report.reference.empty() && o.write.partial)
    throw UsageError("--reference measures an image's error; a partial film (--partial) is not one (merge it first)");
  if (!o.write.output.empty()) {
    const ImageFormat fmt = OutputFormat(o.write.output, o.write.format);
    if (o.write.partial) {
      if (fmt != ImageFormat::EXR) throw UsageError("--partial writes an EXR, not " + o.write.output);
      if (o.write.half || !o.develop.aovs.empty())
        throw UsageError("--partial keeps every accumulator in full precision; --half and --aov do not apply");
      if (o.write.display.Given())
        throw UsageError("--exposure and --tonemap apply to a developed image; a partial film (--partial) keeps the "
                         "raw accumulators (give them to merge or develop)");
    }
    ValidateWriteOptions(fmt, WriteOptionsFor(o, 1), o.develop.aovs.size());
  }
}

WriteOptions WriteOptionsFor(const ReconstructOptions& o, int threads) {
  WriteOptions wo;
  wo.half = o.write.half;
  wo.threads = threads;
  wo.exrCompression = o.write.exrCompression;
  wo.output.fsync = o.write.fsync;
  wo.display = o.write.display;
  return wo;
}

const char* NonfinitePolicyName(NonfinitePolicy p) {
  return p == NonfinitePolicy::Zero ? "zero" : p == NonfinitePolicy::Error ? "error" : "keep";
}

}  // namespace pbrtfilm
