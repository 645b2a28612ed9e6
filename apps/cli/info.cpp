// pbrtfilm info: a report of each dump (or image), or of dumps read as one.
#include <cstdio>
#include <functional>
#include <optional>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "dump/dump_settings.h"
#include "base/errors.h"
#include "image/image_info.h"
#include "tools/info.h"
#include "options.h"
#include "dump/sample_reader.h"

namespace pbrtfilm::cli {

namespace {

struct InfoArgs {
  std::vector<std::string> inputs;
  FilterArgs filter;
  bool json = false, allowTruncated = false, quiet = false, total = false;
};

void AddInfo(CLI::App& app, InfoArgs& a) {
  CLI::App* s = app.add_subcommand(
      "info", "Describe dumps (header, counts, ranges, invalid records, coverage) or images (statistics, as oiiotool --stats)");
  s->footer(kExitCodes);
  s->add_option("inputs", a.inputs,
                "Sample dumps (binary or JSON; - reads stdin) or images (EXR, PFM, PNG, TIFF, HDR...; told apart by "
                "their content): one report each")
      ->required();
  AddFilterOptions(s, a.filter);  // the filter whose sample bounds the coverage and out-of-reach counts use
  s->add_flag("--total", a.total, "One report for all inputs read as one stream (as reconstruct reads them; dumps only)");
  s->add_flag("--json", a.json,
              "Print JSON (schema pbrtfilm-info/1 for a dump, pbrtfilm-image-info/1 for an image; an array of them for "
              "several inputs) instead of text");
  s->add_flag("--allow-truncated", a.allowTruncated, "Accept a dump cut off inside a block");
  s->add_flag("-q,--quiet", a.quiet, "No report on stdout: only check the inputs (exit status); warnings still go to stderr");
}

// One report of info: a dump's (or several dumps' read as one) or an image's.
struct InfoReport {
  std::optional<DumpInfo> dump;
  nlohmann::json image;
  std::string Json() const { return dump ? InfoJson(*dump) : image.dump(2) + "\n"; }
  std::string Text() const { return dump ? InfoText(*dump) : ImageInfoText(image); }
};

// An input's report: an image when its content is not a dump's and
// OpenImageIO reads it; else the dump reader's (and its error).
InfoReport ReportOf(const std::vector<std::string>& inputs, const ReaderOptions& ro,
                    const std::function<InfoFilter(const Header&)>& filterFor) {
  InfoReport r;
  if (inputs.size() == 1 && !LooksLikeDump(inputs[0]))
    if (std::optional<nlohmann::json> img = ReadImageInfo(inputs[0])) {
      r.image = std::move(*img);
      return r;
    }
  r.dump = ComputeInfo(inputs, ro, filterFor);
  return r;
}

int RunInfo(InfoArgs& a, CLI::App& sub) {
  if (CheckFilterOptionsEarly(a.filter, sub).size() != 1)  // the options are checked before any input is read
    throw UsageError("info takes one filter and one radius (lists make several films on reconstruct)");
  // The filter of the dump's settings record unless an option gives one.
  auto filterFor = [&](const Header& h) {
    const FilterParams* base = h.settings && h.settings->filter ? &*h.settings->filter : nullptr;
    InfoFilter f{FinishFilterArgs(a.filter, sub, base), "built-in default"};
    const bool option = !GivenSettingOptions(sub).empty();
    if (base) f.source = std::string("dump") + (option ? " + options" : "");
    else if (option) f.source = "option";
    return f;
  };
  ReaderOptions ro;
  ro.allowTruncated = a.allowTruncated;
  if (a.total && a.inputs.size() > 1)
    for (const std::string& in : a.inputs)
      if (!LooksLikeDump(in)) throw UsageError("info --total reads dumps as one stream; " + in + " is not a dump");
  std::vector<InfoReport> reports;
  if (a.total || a.inputs.size() == 1)
    reports.push_back(ReportOf(a.inputs, ro, filterFor));
  else
    for (const std::string& in : a.inputs) reports.push_back(ReportOf({in}, ro, filterFor));
  if (a.json) {
    if (reports.size() == 1) {
      std::fputs(reports[0].Json().c_str(), stdout);
    } else {
      std::string all = "[\n";
      for (size_t i = 0; i < reports.size(); ++i) {
        std::string one = reports[i].Json();
        one.pop_back();  // the newline
        all += one + (i + 1 < reports.size() ? ",\n" : "\n");
      }
      std::fputs((all + "]\n").c_str(), stdout);
    }
  } else if (!a.quiet) {
    for (size_t i = 0; i < reports.size(); ++i) std::fputs(((i ? "\n" : "") + reports[i].Text()).c_str(), stdout);
  } else {
    for (const InfoReport& r : reports)
      if (r.dump) {
        PrintWarnings(r.dump->warnings);
        PrintWarnings(r.dump->findings);
      }
  }
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeInfo() { return MakeCommand(AddInfo, RunInfo); }

}  // namespace pbrtfilm::cli
