// pbrtfilm annotate: a copy of a dump with its scene's settings record.
#include <cstdio>

#include "tools/annotate.h"
#include "dump/compress.h"
#include "commands.h"
#include "dump/dump_settings.h"
#include "base/errors.h"
#include "options.h"
#include "base/output_file.h"

namespace pbrtfilm::cli {

namespace {

struct AnnotateArgs {
  AnnotateOptions o;
  bool quiet = false, compress = false;
  int level = kDefaultPackLevel;
};

void AddAnnotate(CLI::App& app, AnnotateArgs& a) {
  CLI::App* s = app.add_subcommand(
      "annotate", "Copy a dump with the settings of the scene it was rendered from (a self-describing dump)");
  s->footer(std::string("\nThe copy is format version 2 with a settings record (docs/SAMPLE_FORMAT.md) read from the "
                        "scene's Film, PixelFilter, Sampler and Integrator; its records are the input's, byte for byte "
                        "and block for block (with --compress: in compressed blocks). reconstruct, explain, info and merge then need no filter options.\n\n"
                        "Examples:\n  pbrtfilm annotate data/example.bin --pbrt-scene data/example.pbrt -o example-v2.bin\n"
                        "  pbrtfilm reconstruct example-v2.bin -o example.exr\n") +
            kExitCodes);
  s->add_option("input", a.o.input, "The dump (binary or JSON; - reads stdin)")->required();
  s->add_option("--pbrt-scene", a.o.scene, "The pbrt-v3 or pbrt-v4 scene file the dump was rendered from")->required();
  s->add_option("-o,--output", a.o.output, "The annotated dump (binary)")->required();
  s->add_flag("--replace", a.o.replace,
              "The input already records settings that differ from the scene's: write the scene's (else an error)");
  s->add_flag("--fsync", a.o.fsync, "fsync the output and its folder before exiting 0");
  AddCompressOptions(s, a.compress, a.level,
                     "Write the records as compressed record blocks (kind 3: byte planes and zstd, lossless; the same "
                     "records in the same blocks)");
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr (warnings are still printed)");
}

int RunAnnotate(AnnotateArgs& a, CLI::App&) {
  if (a.o.output == "-") throw UsageError("annotate: -o - is not supported: give a file name");
  CheckOutputPaths({a.o.input, a.o.scene}, {{"output", a.o.output}});
  AnnotateOptions o = a.o;
  if (a.compress) o.compress = a.level;
  const AnnotateResult r = Annotate(o);
  PrintWarnings(r.warnings);
  if (!r.replaced.empty()) std::fprintf(stderr, "pbrtfilm: warning: replaced the dump's settings: %s\n", r.replaced.c_str());
  if (!a.quiet) {
    std::string l;
    for (const auto& [k, v] : SettingsLines(r.settings)) l += (l.empty() ? "" : "; ") + k + " " + v;
    std::fprintf(stderr, "pbrtfilm: %llu camera samples, %llu splats in %llu blocks -> %s (settings: %s)\n",
                 (unsigned long long)r.samples, (unsigned long long)r.splats, (unsigned long long)r.blocks,
                 a.o.output.c_str(), l.c_str());
  }
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeAnnotate() { return MakeCommand(AddAnnotate, RunAnnotate); }

}  // namespace pbrtfilm::cli
