// Pieces of the CLI shared by several subcommands: the display options
// (--exposure, --tonemap) and each subcommand's examples (its --help footer).
#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "display_transform.h"

namespace pbrtfilm {

struct DisplayArgs {
  float exposure = 0;
  std::string tonemap = "clamp";
};

// --exposure STOPS and --tonemap clamp|reinhard|aces on a subcommand that develops an image.
void AddDisplayOptions(CLI::App* s, DisplayArgs& a);
// The transform the options ask for (whether each was given, for the metadata).
DisplayTransform FinishDisplayOptions(const DisplayArgs& a, const CLI::App& sub);

// "\nExamples:\n  pbrtfilm ...\n" for a subcommand: two or three command lines
// that run as they are from the repository's root (they use data/ and write
// into the current folder; tests/help_examples.sh runs each footer's lines in
// order in a fresh folder). Empty for an unknown name.
std::string ExamplesFooter(const std::string& subcommand);

}  // namespace pbrtfilm
