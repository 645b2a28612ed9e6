// pbrtfilm compress: a copy of a dump with every block compressed (or plain).
#include <sys/stat.h>

#include <cstdio>

#include "commands.h"
#include "tools/annotate.h"
#include "dump/compress.h"
#include "base/errors.h"
#include "options.h"
#include "base/output_file.h"

namespace pbrtfilm::cli {

namespace {

struct CompressArgs {
  CompressOptions o;
  bool quiet = false, plain = false;
};

void AddCompress(CLI::App& app, CompressArgs& a) {
  CLI::App* s = app.add_subcommand("compress", "Copy a dump with every block compressed (lossless, 2-4x smaller)");
  s->footer(std::string("\nThe copy is binary format version 2 whose blocks are compressed record blocks (kind 3, "
                        "docs/SAMPLE_FORMAT.md): each block's records as 24 byte planes, compressed with zstd. The "
                        "records come back bit for bit, block for block, with the settings record and the shard "
                        "extension, so every image made from the copy is the input's. The input may be any dump, "
                        "gzip or zstd streams included; --plain writes plain blocks (for readers that do not know "
                        "kind 3). Every command reads the copy (and gzip and zstd streams) directly.\n\n"
                        "Examples:\n  pbrtfilm compress data/example.bin -o example-z.bin\n"
                        "  pbrtfilm compress example-z.bin --plain -o example-plain.bin\n") +
            kExitCodes);
  s->add_option("input", a.o.input, "The dump (binary or JSON, gzip or zstd streams too; - reads stdin)")->required();
  s->add_option("-o,--output", a.o.output, "The compressed dump (binary)")->required();
  s->add_option("--level", a.o.level, "zstd level (1 .. 19; default 3, bench/COMPRESSION.md)")->check(CLI::Range(1, 19));
  s->add_flag("--plain", a.plain, "Write plain blocks instead (decompress a compressed dump)");
  s->add_flag("--fsync", a.o.fsync, "fsync the output and its folder before exiting 0");
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr (warnings are still printed)");
}

int RunCompress(CompressArgs& a, CLI::App&) {
  if (a.o.output == "-") throw UsageError("compress: -o - is not supported: give a file name");
  CheckOutputPaths({a.o.input}, {{"output", a.o.output}});
  CompressOptions o = a.o;
  if (a.plain) o.level = 0;
  const CompressResult r = CompressDump(o);
  PrintWarnings(r.warnings);
  if (!a.quiet) {
    struct stat st {};
    const uint64_t out = ::stat(a.o.output.c_str(), &st) == 0 ? uint64_t(st.st_size) : 0;
    std::fprintf(stderr, "pbrtfilm: %llu camera samples, %llu splats in %llu blocks, %llu bytes -> %s, %llu bytes (%.2fx)\n",
                 (unsigned long long)r.samples, (unsigned long long)r.splats, (unsigned long long)r.blocks,
                 (unsigned long long)r.bytesIn, a.o.output.c_str(), (unsigned long long)out,
                 out ? double(r.bytesIn) / double(out) : 0.0);
  }
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeCompress() { return MakeCommand(AddCompress, RunCompress); }

}  // namespace pbrtfilm::cli
