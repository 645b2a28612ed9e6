// The man page and the bash completion, generated from the CLI's own
// definitions (the same text as --help), so they cannot drift from it:
//   pbrtfilm help --man > pbrtfilm.1
//   pbrtfilm help --bash-completion > pbrtfilm
#pragma once
#include <string>

#include <CLI/CLI.hpp>

std::string ManPage(CLI::App& app, const std::string& exitCodes);
std::string BashCompletion(CLI::App& app);
