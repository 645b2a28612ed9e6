// What a reconstruction says about itself: the summary and warning lines on
// stderr, the --stats-json document (docs/STATS.md) and the image metadata.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "image/image_writer.h"
#include "pipeline/reconstruct_options.h"
#include "pipeline/reconstruct_result.h"

namespace pbrtfilm {

// Human-readable report lines (counts, invalid samples) for stderr.
std::vector<std::string> ReportLines(const ReconstructResult& r, const ReconstructOptions& o);
// The --stats-json document (schema "pbrtfilm-stats/1", documented in docs/STATS.md).
std::string StatsJson(const ReconstructResult& r, const ReconstructOptions& o);
// The --stats-json document of a run: the film's own, or for several films
// {"schema", "version", "inputs", "films": [one per film]}.
std::string StatsDocument(const std::vector<ReconstructResult>& rs, const std::vector<ReconstructOptions>& films);
// {"filter": {"source": "dump", "from": "a.bin"}, ...}: where each film setting came from.
nlohmann::json SettingsSourcesJson(const ReconstructOptions& o);
// The run's findings (settings_resolve.h Findings) from its evidence.
std::vector<std::string> SettingsFindings(const ReconstructResult& r, const ReconstructOptions& o);
// --reference: the film judged by the thresholds of o.report.verdict (pass
// without a reference; without thresholds, only "cannot judge" is possible).
Verdict FilmVerdict(const ReconstructResult& r, const ReconstructOptions& o);
// The metadata stored in the output image.
Metadata MakeMetadata(const ReconstructResult& r, const ReconstructOptions& o);

// The metadata keys and the warning line for non-finite output pixels.
void AddNonfiniteMetadata(Metadata& md, const NonfiniteStats& st);
std::string NonfiniteWarning(const NonfiniteStats& st, const std::string& policy);

}  // namespace pbrtfilm
