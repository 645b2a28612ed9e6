// JSON forms shared by --stats-json and info --json.
#pragma once
#include <nlohmann/json.hpp>

#include "base/geometry.h"
#include "dump/validity.h"

namespace pbrtfilm {

// {"x": [min, max), "y": [min, max)}
inline nlohmann::json BoundsJson(const Bounds2i& b) {
  return nlohmann::json{{"x", {b.pMin.x, b.pMax.x}}, {"y", {b.pMin.y, b.pMax.y}}};
}

// {"nan": {"count": N, "first": [indices]}, ...}; "outside" is kept (the
// schema only grows) and equals the out-of-reach count, which is not invalid.
inline nlohmann::json InvalidJson(const InvalidStats& s) {
  nlohmann::json j = nlohmann::json::object();
  for (int c = 0; c < kInvalidClasses; ++c) j[InvalidClassName(c)] = {{"count", s.count[c]}, {"first", s.first[c]}};
  return j;
}

}  // namespace pbrtfilm
