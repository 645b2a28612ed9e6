// Bad records: their classes (counted separately), the policies that decide
// what happens to them, and the classification of one camera sample or splat
// (pbrt-v3's float rules).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "base/color.h"
#include "base/errors.h"
#include "base/geometry.h"
#include "dump/samples.h"

namespace pbrtfilm {

// What happens to a bad record. Keep applies to negative L/weight only (pbrt-v3
// adds them like any other sample; they are still counted).
enum class InvalidPolicy { Drop, Zero, Error, Keep };
const char* InvalidPolicyName(InvalidPolicy p);

// Classes of bad records, counted separately.
enum InvalidClass : int {
  kInvalidNaN = 0,      // NaN in pFilm, L or weight
  kInvalidInf = 1,      // +-Inf in pFilm, L or weight
  kInvalidNegative = 2, // a negative L channel or weight (splats: negative luminance)
  kInvalidOutside = 3,  // out of reach, not invalid: its footprint (pbrt-v3's float rule, footprint.h) reaches
                        // no pixel of the chosen filter and crop (a dump padded for a wider filter, a crop, or
                        // 1e30); counted, never warned about, never an --invalid error
  kInvalidClasses = 4
};
const char* InvalidClassName(int c);

struct InvalidStats {
  static constexpr size_t kFirst = 5;  // record indices kept per class
  uint64_t count[kInvalidClasses] = {0, 0, 0, 0};
  std::vector<uint64_t> first[kInvalidClasses];
  void Add(int cls, uint64_t index) {
    ++count[cls];
    if (first[cls].size() < kFirst) first[cls].push_back(index);
  }
  void Merge(const InvalidStats& o);
  // the invalid ones: non-finite, negative (out of reach is not invalid)
  uint64_t Total() const { return count[0] + count[1] + count[2]; }
  uint64_t OutOfReach() const { return count[kInvalidOutside]; }
};

// Classifies one camera sample; returns -1 if it is valid.
int ClassifySample(const Record& r, const Bounds2i& croppedPixelBounds, Point2f radius);
// Classifies one splat (after v = L * weight) as pbrt-v3 Film::AddSplat does.
int ClassifySplat(const Record& r, float v[3], ColorSpace color);

// The policies for bad records (--invalid, --negative).
struct RecordPolicy {
  InvalidPolicy invalid = InvalidPolicy::Drop;
  InvalidPolicy negative = InvalidPolicy::Keep;
};

// What becomes of one classified record: the one place where the policies are
// applied, for every path that reads records (the tile scheduler, the pbrt-v3
// replay, explain; info counts only).
enum class RecordAction : uint8_t {
  Add,   // accumulated as it is (valid, or negative under "keep")
  Zero,  // accumulated with L = 0 and weight 0 (its filter weight still counts)
  Drop,  // contributes nothing (out of reach, "drop", or "zero" of a record with no place)
  Stop   // the policy is "error": the run stops, naming the record
};
// A camera sample of class `cls` (ClassifySample; -1 valid). Under "zero" only a
// placed sample (finite pFilm) is zeroed; one with no place is dropped.
RecordAction SampleAction(int cls, const Record& r, const RecordPolicy& p);
// A splat of class `cls` (ClassifySplat). pbrt-v3 drops every bad splat
// (film.cpp 145-156), "zero" would add nothing either: a bad splat is dropped,
// or stops the run when its class's policy is "error" (negative luminance:
// --negative error; NaN and Inf: --invalid error).
RecordAction SplatAction(int cls, const RecordPolicy& p);

// "camera sample (record index 12, 0-based over all inputs): negative L or
// weight, and --negative error is set"
std::string InvalidMessage(const char* what, int cls, uint64_t index);

// Camera sample and splat counts per class, and the zeroed samples.
struct RecordTally {
  InvalidStats samples, splats;
  uint64_t zeroed = 0;
};

// The record loop of a reader of records: classifies each record of a chunk,
// counts it in `tally`, applies `policy` and hands on what is to be added:
//   onSample(const Record& r, size_t i, int cls): camera sample i of the chunk
//     and its class (r is a copy, zeroed under "zero"; the chunk is left as it is);
//   onSplat(const Record& r, float v[3], size_t i, int cls): splat i, v = L * weight
//     (the callee may scale v).
// A record whose policy is "error" throws PolicyError (the caller names the
// file and offset, SampleChunk::Where). With `countOnly`, every record is
// handed on whatever its class (info: it counts and looks at all of them).
// The tile scheduler classifies clean batches vectorised and runs every other
// record through SampleAction / SplatAction, the same verdicts.
struct RecordRules {
  Bounds2i croppedPixelBounds;
  Point2f radius;
  ColorSpace color = ColorSpace::RGB;
  RecordPolicy policy;
  bool countOnly = false;
};
template <class OnSample, class OnSplat>
void VisitRecords(const SampleChunk& ch, const RecordRules& rules, RecordTally& tally, OnSample&& onSample,
                  OnSplat&& onSplat) {
  for (size_t i = 0; i < ch.samples.size(); ++i) {
    Record r = ch.samples[i];
    const int cls = ClassifySample(r, rules.croppedPixelBounds, rules.radius);
    if (cls >= 0) tally.samples.Add(cls, ch.SampleIndex(i));
    if (!rules.countOnly) {
      const RecordAction a = SampleAction(cls, r, rules.policy);
      if (a == RecordAction::Stop)
        throw PolicyError(InvalidMessage("camera sample", cls, ch.SampleIndex(i)), 1, i);
      if (a == RecordAction::Drop) continue;
      if (a == RecordAction::Zero) {
        r.L[0] = r.L[1] = r.L[2] = 0.f;  // pbrt-v3's integrator: black L, filter weight kept
        r.weight = 0.f;
        ++tally.zeroed;
      }
    }
    onSample(r, i, cls);
  }
  for (size_t i = 0; i < ch.splats.size(); ++i) {
    const Record& r = ch.splats[i];
    float v[3];
    const int cls = ClassifySplat(r, v, rules.color);
    if (cls >= 0) tally.splats.Add(cls, ch.SplatIndex(i));
    if (!rules.countOnly) {
      const RecordAction a = SplatAction(cls, rules.policy);
      if (a == RecordAction::Stop) throw PolicyError(InvalidMessage("splat", cls, ch.SplatIndex(i)), 2, i);
      if (a != RecordAction::Add) continue;
    }
    onSplat(r, v, i, cls);
  }
}

}  // namespace pbrtfilm
