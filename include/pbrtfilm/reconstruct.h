// pbrtfilm's public API, part 2: the film in process. Samples in, an image in
// memory out, the same bits as `pbrtfilm reconstruct` with the same settings.
//
//   pbrtfilm::ReconstructSettings f;
//   f.filter = "gaussian";
//   pbrtfilm::FilmImage img = pbrtfilm::ReconstructDump({"frame.bin"}, f);
//   // img.rgb: img.width * img.height * 3 floats, the data window's pixels
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "pbrtfilm/dump.h"

namespace pbrtfilm {

// The settings of `pbrtfilm reconstruct` (its options of the same names).
// A radius or parameter left empty takes pbrt-v3's default for the filter;
// one the filter does not have is an error.
struct ReconstructSettings {
  std::string filter = "box";      // box, triangle, gaussian, mitchell, sinc (lanczos)
  std::optional<float> xradius, yradius;   // pbrt xwidth / ywidth
  std::optional<float> alpha, sigma;       // gaussian (sigma: pbrt-v4's, alpha = 1 / (2 sigma^2))
  std::optional<float> B, C;               // mitchell
  std::optional<float> tau;                // sinc
  int filterTable = 16;            // bins per axis; 0 = exact evaluation
  bool overrideCrop = false;       // use cropWindow instead of the dump's
  std::array<float, 4> cropWindow = {0.f, 1.f, 0.f, 1.f};
  float maxSampleLuminance = std::numeric_limits<float>::infinity();
  float splatScale = 1.f, scale = 1.f;
  int threads = 0;                 // 0: all cores; the pixels are the same for any count
};

struct FilmImage {
  int fullWidth = 0, fullHeight = 0;  // the film's resolution
  int x = 0, y = 0, width = 0, height = 0;  // the data window (croppedPixelBounds)
  std::vector<float> rgb;             // width * height RGB triples, top row first
  uint64_t samples = 0, splats = 0;   // records the film received
};

// Reconstructs dumps (several are one stream, as on the command line).
PBRTFILM_API FilmImage ReconstructDump(const std::vector<std::string>& inputs, const ReconstructSettings& settings);
// The same from records in memory, in this order (a dump with one block of
// samples and one of splats).
PBRTFILM_API FilmImage ReconstructRecords(const DumpOptions& header, const std::vector<DumpRecord>& samples,
                                          const std::vector<DumpRecord>& splats, const ReconstructSettings& settings);

}  // namespace pbrtfilm
