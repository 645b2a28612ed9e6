#include "dump/validity.h"

#include <cmath>

#include "base/color.h"
#include "filter/footprint.h"

namespace pbrtfilm {

const char* InvalidPolicyName(InvalidPolicy p) {
  switch (p) {
    case InvalidPolicy::Drop: return "drop";
    case InvalidPolicy::Zero: return "zero";
    case InvalidPolicy::Error: return "error";
    case InvalidPolicy::Keep: return "keep";
  }
  return "?";
}

const char* InvalidClassName(int c) {
  static const char* n[] = {"nan", "inf", "negative", "outside"};  // "outside": out of reach
  return c >= 0 && c < kInvalidClasses ? n[c] : "?";
}

void InvalidStats::Merge(const InvalidStats& o) {
  for (int c = 0; c < kInvalidClasses; ++c) {
    count[c] += o.count[c];
    for (uint64_t i : o.first[c])
      if (first[c].size() < kFirst) first[c].push_back(i);
  }
}

int ClassifySample(const Record& r, const Bounds2i& cpb, Point2f radius) {
  const float v[6] = {r.px, r.py, r.L[0], r.L[1], r.L[2], r.weight};
  bool nan = false, inf = false, neg = false;
  for (float x : v) {
    nan |= std::isnan(x);
    inf |= std::isinf(x);
  }
  if (nan) return kInvalidNaN;
  if (inf) return kInvalidInf;
  // Out of reach: pbrt-v3's float footprint (footprint.h) reaches no pixel.
  if (SampleFootprint(r.px, r.py, radius, cpb).Empty()) return kInvalidOutside;
  for (int c = 0; c < 3; ++c) neg |= r.L[c] < 0.f;
  neg |= r.weight < 0.f;
  return neg ? kInvalidNegative : -1;
}

int ClassifySplat(const Record& r, float v[3], ColorSpace color) {
  for (int c = 0; c < 3; ++c) v[c] = r.L[c] * r.weight;
  if (std::isnan(r.px) || std::isnan(r.py) || std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2]))
    return kInvalidNaN;
  if (std::isinf(r.px) || std::isinf(r.py)) return kInvalidInf;
  const float y = Luminance(v, color);
  if (std::isnan(y)) return kInvalidNaN;
  if (std::isinf(y) || std::isinf(v[0]) || std::isinf(v[1]) || std::isinf(v[2])) return kInvalidInf;
  if (y < 0.f) return kInvalidNegative;  // pbrt-v3 film.cpp 149-152
  return -1;
}

RecordAction SampleAction(int cls, const Record& r, const RecordPolicy& p) {
  if (cls < 0) return RecordAction::Add;
  if (cls == kInvalidOutside) return RecordAction::Drop;  // out of reach: adds nothing, whatever the policy
  switch (cls == kInvalidNegative ? p.negative : p.invalid) {
    case InvalidPolicy::Error: return RecordAction::Stop;
    case InvalidPolicy::Keep: return RecordAction::Add;
    case InvalidPolicy::Drop: return RecordAction::Drop;
    case InvalidPolicy::Zero:
      // Only a placed sample can be zeroed: a negative one, or one whose pFilm is finite.
      return cls == kInvalidNegative || (std::isfinite(r.px) && std::isfinite(r.py)) ? RecordAction::Zero
                                                                                      : RecordAction::Drop;
  }
  return RecordAction::Drop;
}

RecordAction SplatAction(int cls, const RecordPolicy& p) {
  if (cls < 0) return RecordAction::Add;
  const InvalidPolicy policy = cls == kInvalidNegative ? p.negative : p.invalid;
  return policy == InvalidPolicy::Error ? RecordAction::Stop : RecordAction::Drop;
}

std::string InvalidMessage(const char* what, int cls, uint64_t index) {
  const bool splat = std::string(what) == "splat";
  const char* why = cls == kInvalidNaN ? "NaN in pFilm, L or weight"
                    : cls == kInvalidInf ? "infinite pFilm, L or weight"
                                         : (splat ? "negative luminance" : "negative L or weight");
  return std::string(what) + " (record index " + std::to_string(index) + ", 0-based over all inputs): " + why +
         ", and " + (cls == kInvalidNegative ? "--negative" : "--invalid") + " error is set";
}

}  // namespace pbrtfilm
