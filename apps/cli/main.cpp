// pbrtfilm: turns a dump of renderer samples into the image pbrt-v3's film
// would have written. main builds the command line from a table of the
// subcommands (commands.h: each fills its arguments and calls the library),
// parses it and runs the one given; every error path returns a documented
// exit code (options.h kExitCodes).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "docgen.h"
#include "base/errors.h"
#include "options.h"
#include "base/output_file.h"
#include "pbrtfilm/version.h"

using namespace pbrtfilm;
using namespace pbrtfilm::cli;

namespace {

// The subcommands, in the order of `pbrtfilm --help`.
struct Row {
  const char* name;
  std::unique_ptr<Command> command;
};

std::vector<Row> CommandTable() {
  std::vector<Row> rows;
  rows.push_back({"reconstruct", MakeReconstruct()});
  rows.push_back({"compare", MakeCompare()});
  rows.push_back({"info", MakeInfo()});
  rows.push_back({"merge", MakeMerge()});
  rows.push_back({"split", MakeSplit()});
  rows.push_back({"synth", MakeSynth()});
  rows.push_back({"explain", MakeExplain()});
  rows.push_back({"annotate", MakeAnnotate()});
  rows.push_back({"compress", MakeCompress()});
  rows.push_back({"bench", MakeBench()});
  rows.push_back({"develop", MakeDevelop()});
  return rows;
}

// Every error starts with "pbrtfilm: error:", CLI11's parse errors too.
std::string FailureMessage(const CLI::App* a, const CLI::Error& e) {
  std::string m = std::string("pbrtfilm: error: ") + e.what() + "\n";
  const CLI::App* sub = nullptr;  // the subcommand being parsed, if any
  if (a)
    for (const CLI::App* c : a->get_subcommands([](const CLI::App*) { return true; }))
      if (c->parsed()) sub = c;
  if (sub) m.insert(m.size() - 1, UnknownOptionHint(*a, *sub));
  m += sub ? "Run 'pbrtfilm help " + sub->get_name() + "' for its options.\n"
           : std::string("Run 'pbrtfilm help' for the subcommands.\n");
  return m;
}

// pbrtfilm help [SUBCOMMAND | --man | --bash-completion | --help].
int RunHelp(CLI::App& app, int argc, char** argv, const std::vector<std::string>& names) {
  // Generated documentation (the build installs both): the same text as --help.
  if (argc == 3 && std::string(argv[2]) == "--man") {
    std::fputs(ManPage(app, kExitCodes).c_str(), stdout);
    FinishStdout();
    return kExitOk;
  }
  if (argc == 3 && std::string(argv[2]) == "--bash-completion") {
    std::fputs(BashCompletion(app).c_str(), stdout);
    FinishStdout();
    return kExitOk;
  }
  if (argc == 2) {
    std::fputs(app.help().c_str(), stdout);
    return kExitOk;
  }
  if (argc == 3 && (std::string(argv[2]) == "--help" || std::string(argv[2]) == "-h")) {
    std::fputs(kHelpUsage, stdout);
    return kExitOk;
  }
  for (const std::string& n : names)
    if (n == argv[2]) {
      std::fputs(app.get_subcommand(n)->help().c_str(), stdout);
      return kExitOk;
    }
  std::fprintf(stderr, "pbrtfilm: error: help: unknown subcommand \"%s\"%s\n", argv[2],
               NearestName(argv[2], names).c_str());
  return kExitUsage;
}

// Parses the command line; a return value is the exit code of --help,
// --version or a parse error (already printed), none: go on and run.
std::optional<int> Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  return std::nullopt;
}

// Runs the parsed subcommand; each kind of failure is its exit code.
int RunParsed(CLI::App& app, std::vector<Row>& rows) {
  try {
    int rc = kExitOk;
    for (Row& row : rows)
      if (CLI::App* sub = app.get_subcommand(row.name); sub->parsed()) rc = row.command->Run(*sub);
    FinishStdout();  // standard output is a file too: exit 0 only if it was written
    return rc;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "pbrtfilm: error: %s\n", e.what());
    return kExitUsage;
  } catch (const CannotJudgeError& e) {
    std::fprintf(stderr, "pbrtfilm: cannot judge: %s\n", e.what());
    return kExitCannotJudge;
  } catch (const InputError& e) {
    std::fprintf(stderr, "pbrtfilm: error: %s\n", e.what());
    return kExitInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "pbrtfilm: error: out of memory (the memory check let through a run it could not hold; "
                         "a crop or shards need less)\n");
    return kExitInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pbrtfilm: error: %s\n", e.what());
    return kExitInput;
  }
}

}  // namespace

int main(int argc, char** argv) {
  GuardStandardDescriptors();
  InstallSignalCleanup();
  CLI::App app{"pbrtfilm " PBRTFILM_VERSION ": reconstructs images from renderer sample dumps, exactly as pbrt-v3's film",
               "pbrtfilm"};
  app.footer(kExitCodes);
  app.set_version_flag("--version", std::string("pbrtfilm ") + PBRTFILM_VERSION);
  app.require_subcommand(1);
  std::vector<Row> rows = CommandTable();
  for (Row& row : rows) row.command->Add(app);
  AddExampleFooters(app);
  app.failure_message(FailureMessage);
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
  // --version anywhere, also after a subcommand
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--version") {
      std::printf("pbrtfilm %s\n", PBRTFILM_VERSION);
      return kExitOk;
    }
  if (argc >= 2 && std::string(argv[1]) == "help") return RunHelp(app, argc, argv, names);
  if (argc >= 2 && argv[1][0] != '-' && std::find(names.begin(), names.end(), argv[1]) == names.end()) {
    std::fprintf(stderr, "pbrtfilm: error: unknown subcommand \"%s\"%s\nRun 'pbrtfilm help' for the subcommands.\n",
                 argv[1], NearestName(argv[1], names).c_str());
    return kExitUsage;
  }
  if (const std::optional<int> rc = Parse(app, argc, argv)) return *rc;
  return RunParsed(app, rows);
}
