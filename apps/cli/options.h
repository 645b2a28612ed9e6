// Pieces of the CLI shared by several subcommands: option groups (filter,
// nonfinite, thresholds, display, develop), the lists they take, the help
// texts (exit codes, examples) and the "did you mean" hints.
//   options.cpp: the option groups;  help.cpp: the texts and the hints.
#pragma once
#include <CLI/CLI.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "image/display_transform.h"
#include "filter/filters.h"
#include "pipeline/reconstruct_options.h"
#include "image/verdict.h"

namespace pbrtfilm::cli {

// The exit codes, the footer of every --help and of the man page.
extern const char* const kExitCodes;
// `pbrtfilm help --help`.
extern const char* const kHelpUsage;

// "pbrtfilm: warning: W" on stderr for each.
void PrintWarnings(const std::vector<std::string>& warnings);

// ---- filters (reconstruct, synth, info, explain, bench) ----

struct FilterArgs {
  std::string filter = "box";            // a comma list on reconstruct (several films)
  std::string radius, xradius, yradius;  // comma lists of numbers
  std::map<std::string, float> params;   // --NAME for each filter parameter (filters.h AllFilters), and --sigma
};

// "box | triangle | ... | sinc (lanczos)", from the filter table.
std::string FilterNames();
// ".exr, .pfm, .png, .tif/.tiff, .hdr", from the format table.
std::string FormatExtensions();
// "exr | pfm | png | tif | hdr", from the format table.
std::string FormatNames();

void AddFilterOptions(CLI::App* r, FilterArgs& a);
// "a,b,c" -> {"a", "b", "c"} (empty items kept).
std::vector<std::string> SplitList(const std::string& s);
// A comma list of floats; UsageError naming `opt`.
std::vector<float> FloatList(const std::string& opt, const std::string& text);
// The filters from the options: the combinations of the --filter and radius
// lists (one without lists); without --filter, `base` (a scene's). A
// parameter (--B) applies to the listed filters that have it.
std::vector<FilterParams> FinishFilterList(const FilterArgs& a, CLI::App& sub, const FilterParams* base = nullptr);
// One filter (synth, info).
FilterParams FinishFilterArgs(const FilterArgs& a, CLI::App& sub, const FilterParams* base = nullptr);
// The filter options checked before any input is read. Without --filter the
// dump's filter is the base (--alpha is fine if it is a gaussian): an error
// now only if no filter could take these options.
std::vector<FilterParams> CheckFilterOptionsEarly(const FilterArgs& a, CLI::App& sub);
// The options given on the command line that state a film setting.
std::vector<std::string> GivenSettingOptions(CLI::App& sub);

// ---- --nonfinite keep|zero|error ----

void AddNonfiniteOption(CLI::App* s, std::string& v);
NonfinitePolicy ParseNonfinite(const std::string& v);

// ---- --compress (`help`) and --compress-level (split, annotate) ----

void AddCompressOptions(CLI::App* s, bool& compress, int& level, const std::string& help);

// ---- thresholds (compare, reconstruct --reference): one group, one meaning (src/image/verdict.h) ----

struct VerdictArgs {
  std::map<std::string, double> numbers;  // by option name
  std::string allowFailures, allowWarnings;
};
void AddVerdictOptions(CLI::App* s, VerdictArgs& v);
// The options given, checked (UsageError naming the option).
VerdictOptions VerdictFromArgs(const VerdictArgs& v, const CLI::App& sub, bool defaultPixelTest);
// Prints a verdict's reasons on stderr (also under -q): warnings, failures,
// what could not be judged, each prefixed with `what`.
void PrintVerdict(const Verdict& v, const std::string& what);

// ---- display: --exposure, --tonemap ----

struct DisplayArgs {
  float exposure = 0;
  std::string tonemap = "clamp";
};
// --exposure STOPS and --tonemap clamp|reinhard|aces on a subcommand that develops an image.
void AddDisplayOptions(CLI::App* s, DisplayArgs& a);
// The transform the options ask for (whether each was given, for the metadata).
DisplayTransform FinishDisplayOptions(const DisplayArgs& a, const CLI::App& sub);

// ---- develop: the options merge and develop share (the output and how it is developed) ----

struct DevelopArgs {
  std::string format;
  std::vector<std::string> aovs;
  bool half = false, fsync = false, quiet = false;
  int threads = 0;
  std::string exrCompression, nonfinite = "keep";
  DisplayArgs display;
};
void AddDevelopOptions(CLI::App* s, DevelopArgs& d);

// ---- help texts and hints (help.cpp) ----

// "\nExamples:\n  pbrtfilm ...\n" for a subcommand: two or three command lines
// that run as they are from the repository's root (they use data/ and write
// into the current folder; tests/help_examples.sh runs each footer's lines in
// order in a fresh folder). Empty for an unknown name.
std::string ExamplesFooter(const std::string& subcommand);
// Each subcommand's --help ends with its examples, before the exit codes.
void AddExampleFooters(CLI::App& app);
// The nearest of `names` to `w`: one it starts, else the smallest edit
// distance (at most half the word); empty when none is that near.
std::string NearestWord(const std::string& w, const std::vector<std::string>& names);
// "; did you mean \"reconstruct\"?" for the nearest name (NearestWord), or "".
std::string NearestName(const std::string& w, const std::vector<std::string>& names);
// "; did you mean \"--threads\"?" for the unknown options CLI11 left over
// (its ExtrasError), the nearest among the subcommand's own option names.
std::string UnknownOptionHint(const CLI::App& app, const CLI::App& sub);

}  // namespace pbrtfilm::cli
