// The reconstruct command, around the pipeline (reconstruct.h): the outputs
// checked and opened before the work, written atomically, the stats document.
#pragma once
#include <vector>

#include "pipeline/reconstruct.h"

namespace pbrtfilm {

// The whole command: checks the output first, reconstructs, writes atomically.
ReconstructResult RunReconstruct(const ReconstructOptions& opts);
// The same for several films of one pass (ReconstructFilms): every output is
// checked and opened first; --stats-json (films[0]'s) holds one document with
// a "films" array.
std::vector<ReconstructResult> RunReconstructFilms(const std::vector<ReconstructOptions>& films);

}  // namespace pbrtfilm
