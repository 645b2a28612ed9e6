// pbrtfilm info: what a dump holds, without reconstructing it.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "filter/filters.h"
#include "base/geometry.h"
#include "dump/sample_reader.h"
#include "dump/samples.h"
#include "dump/validity.h"

namespace pbrtfilm {

// The filter whose sample bounds info's coverage and out-of-reach counts
// use, and where it came from ("dump", "option", "built-in default").
struct InfoFilter {
  FilterParams filter;
  std::string source;
};

struct DumpInfo {
  std::vector<std::string> inputs;
  Header header;
  Bounds2i croppedPixelBounds, sampleBounds;  // sample bounds for `radius`
  Point2f radius;
  uint64_t bytes = 0, blocks = 0, samples = 0, splats = 0, truncatedRecordsLost = 0;
  // over finite values only
  float pMin[2] = {0, 0}, pMax[2] = {0, 0};
  float LMin[3] = {0, 0, 0}, LMax[3] = {0, 0, 0};
  float wMin = 0, wMax = 0;
  bool any = false;
  InvalidStats sampleInvalid, splatInvalid;
  uint64_t allZeroL = 0;
  // coverage: pixels of croppedPixelBounds holding a sample (Floor(pFilm)), and
  // pbrt-v3's 16x16 tiles over the sample bounds holding a sample
  uint64_t coveredPixels = 0, pixels = 0;
  int tilesX = 0, tilesY = 0;
  std::vector<uint64_t> tileCounts;  // row-major tilesY x tilesX
  std::vector<std::string> warnings;
  InfoFilter filter;                   // the filter the counts are for, and its source
  std::vector<std::string> findings;   // what the records show against default settings (settings_resolve.h)
};

// `filterFor` picks the filter once the header (and its settings record) is read.
DumpInfo ComputeInfo(const std::vector<std::string>& inputs, const ReaderOptions& ro,
                     const std::function<InfoFilter(const Header&)>& filterFor);
std::string InfoText(const DumpInfo& d);
std::string InfoJson(const DumpInfo& d);

}  // namespace pbrtfilm
