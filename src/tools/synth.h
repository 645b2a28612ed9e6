// Analytic test scenes whose exactly filtered image is known (pbrtfilm synth).
//
// A scene is a grey radiance S(x, y) over the full image plane (pixels, y down).
// The reference image of a scene for a filter f is, per pixel centre c,
//   ref(c) = integral f(p - c) S(p) dp / integral f(p) dp
// over the filter's support, the continuous filter (no table). It is computed
// in double by piecewise Gauss-Legendre quadrature: the support is cut at every
// kink of the filter (0, +-r/2, +-r and the integer offsets) and at every
// crossing of a scene discontinuity (the step edge, the disc boundary, the
// latter through y = yd + R sin(phi) so its chord length is smooth), and each
// smooth piece gets `order` points (default 12). ReferenceError() reports the
// difference to a run with twice the points, i.e. the quadrature's own error.
#pragma once
#include "dump/dump_settings.h"
#include <memory>
#include <cstdint>
#include <string>
#include <vector>

#include "filter/filters.h"
#include "image/image.h"
#include "base/output_file.h"
#include "dump/samples.h"

namespace pbrtfilm {

enum class SceneKind { Constant, ZonePlate, SlantedEdge, HdrDisc };
SceneKind ParseScene(const std::string& name);  // constant, zoneplate, edge, hdrdisc
const char* SceneName(SceneKind k);

struct SceneParams {
  SceneKind kind = SceneKind::ZonePlate;
  Point2i resolution = {128, 128};
};

// Point evaluation (what a sample sees).
double SceneValue(const SceneParams& s, double x, double y);

enum class SampleOrder { Tile, Scanline, Random };
struct SynthOptions {
  SceneParams scene;
  int spp = 16;
  bool stratified = true;  // jittered n x m strata per pixel, else uniform random
  SampleOrder order = SampleOrder::Tile;
  uint32_t seed = 1;
  int pad = 4;  // samples for pixels [-pad, W + pad): enough support for a radius-4 filter
  std::shared_ptr<const RecordedSettings> settings;  // the dump's settings record (null: none)
};

// Writes the dump (binary v1) and returns the number of samples.
uint64_t WriteSyntheticDump(const std::string& path, const SynthOptions& o, const OutputOptions& outOpts = {});

// The reference image for `filter` (RGB, all three channels equal).
Image ReferenceImage(const SceneParams& s, const FilterParams& filter, int order = 12, int threads = 1);
// Max |ref(order) - ref(2 order)| over the image: the quadrature's own error.
double ReferenceError(const SceneParams& s, const FilterParams& filter, int order = 12, int threads = 1);

}  // namespace pbrtfilm
