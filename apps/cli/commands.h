// The subcommands of pbrtfilm, one file each (apps/cli/NAME.cpp): each adds
// its options to the CLI11 app and runs once they are parsed. main.cpp holds
// the table of them, in the order of `pbrtfilm --help` (the man page and the
// completion are generated from it).
#pragma once
#include <CLI/CLI.hpp>

#include <memory>

namespace pbrtfilm::cli {

class Command {
 public:
  virtual ~Command() = default;
  // Adds the subcommand (and its options, bound to this object's members) to `app`.
  virtual void Add(CLI::App& app) = 0;
  // Runs it once `sub` (the subcommand Add made) is parsed; returns the exit code.
  virtual int Run(CLI::App& sub) = 0;
};

// A Command whose arguments are an `Args` and whose steps are two functions
// (each file's AddNAME and RunNAME).
template <typename Args>
class CommandOf : public Command {
 public:
  using AddFn = void (*)(CLI::App& app, Args& args);
  using RunFn = int (*)(Args& args, CLI::App& sub);
  CommandOf(AddFn add, RunFn run) : add_(add), run_(run) {}
  void Add(CLI::App& app) override { add_(app, args_); }
  int Run(CLI::App& sub) override { return run_(args_, sub); }

 private:
  AddFn add_;
  RunFn run_;
  Args args_;
};
template <typename Args>
std::unique_ptr<Command> MakeCommand(void (*add)(CLI::App&, Args&), int (*run)(Args&, CLI::App&)) {
  return std::make_unique<CommandOf<Args>>(add, run);
}

std::unique_ptr<Command> MakeReconstruct();  // reconstruct.cpp
std::unique_ptr<Command> MakeCompare();      // compare.cpp
std::unique_ptr<Command> MakeInfo();         // info.cpp
std::unique_ptr<Command> MakeMerge();        // merge.cpp
std::unique_ptr<Command> MakeDevelop();      // merge.cpp
std::unique_ptr<Command> MakeSplit();        // split.cpp
std::unique_ptr<Command> MakeSynth();        // synth.cpp
std::unique_ptr<Command> MakeExplain();      // explain.cpp
std::unique_ptr<Command> MakeAnnotate();     // annotate.cpp
std::unique_ptr<Command> MakeCompress();     // compress.cpp
std::unique_ptr<Command> MakeBench();        // bench.cpp

}  // namespace pbrtfilm::cli
