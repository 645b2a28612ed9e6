// pbrtfilm split: dumps dealt into N shards for merge (src/tools/shard_split.h).
#include <sys/stat.h>

#include <cstdio>

#include "commands.h"
#include "base/errors.h"
#include "options.h"
#include "tools/shard_split.h"

namespace pbrtfilm::cli {

namespace {

struct SplitArgs {
  std::vector<std::string> inputs;
  std::string prefix;
  int n = 2;
  size_t chunk = 4096;
  bool quiet = false, fsync = false, compress = false;
  int level = kDefaultPackLevel;
};

void AddSplit(CLI::App& app, SplitArgs& a) {
  CLI::App* s = app.add_subcommand("split", "Split dumps into N binary shards of equal record counts, for merge");
  s->footer(kExitCodes);
  s->add_option("inputs", a.inputs, "Sample dumps (binary or JSON; - reads stdin)")->required();
  s->add_option("-n,--shards", a.n, "Number of shards (default 2)")->check(CLI::Range(1, 100000));
  s->add_option("-o,--output", a.prefix, "Shards are written as PREFIX-0.bin, PREFIX-1.bin, ...")->required();
  s->add_option("--chunk-records", a.chunk,
                "Records per piece dealt round-robin when the total is not known in advance (stdin, JSON; default "
                "4096); binary files are cut into N contiguous runs of equal size")
      ->check(CLI::Range(1, 1 << 30));
  s->add_flag("--fsync", a.fsync, "fsync every shard and its folder before exiting 0");
  AddCompressOptions(s, a.compress, a.level,
                     "Write the shards' records as compressed record blocks (format version 2, kind 3: byte planes "
                     "and zstd, lossless; docs/SAMPLE_FORMAT.md)");
  s->add_flag("-q,--quiet", a.quiet, "No summary on stderr (warnings are still printed)");
}

int RunSplit(SplitArgs& a, CLI::App&) {
  // PREFIX names files: PREFIX-0.bin ... (not stdout, a device or a folder)
  struct stat ps {};
  if (a.prefix == "-" || a.prefix.empty() || a.prefix.back() == '/')
    throw UsageError("split: -o \"" + a.prefix + "\": the shards are files PREFIX-0.bin, PREFIX-1.bin, ...: give a "
                     "prefix such as shard or out/shard");
  if (::stat(a.prefix.c_str(), &ps) == 0 && !S_ISREG(ps.st_mode))
    throw UsageError("split: -o " + a.prefix + ": is " + (S_ISDIR(ps.st_mode) ? "a folder" : "a device or a FIFO") +
                     "; the shards are files " + a.prefix + "-0.bin ...: give a prefix such as " +
                     (S_ISDIR(ps.st_mode) ? a.prefix + "/shard" : std::string("shard")));
  ShardSplitOptions o;
  o.inputs = a.inputs;
  o.prefix = a.prefix;
  o.shards = a.n;
  o.chunkRecords = a.chunk;
  o.fsync = a.fsync;
  o.compress = a.compress ? a.level : 0;
  const ShardSplitResult r = SplitIntoShards(o);
  PrintWarnings(r.warnings);
  if (!a.quiet)
    std::fprintf(stderr, "pbrtfilm: %llu records -> %d shards %s-*.bin\n", (unsigned long long)r.total, a.n,
                 a.prefix.c_str());
  return kExitOk;
}

}  // namespace

std::unique_ptr<Command> MakeSplit() { return MakeCommand(AddSplit, RunSplit); }

}  // namespace pbrtfilm::cli
