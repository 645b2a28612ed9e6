// Dealing dumps into shards (`pbrtfilm split`, the API's SplitDump): the
// records of one or more dumps, read as one stream, written to N binary dumps
// PREFIX-0.bin ... PREFIX-(N-1).bin of equal record counts, each marked with
// which shard of how many it is and the hash and count of the whole input
// (samples.h SplitInfo), so that merge can tell a complete set from an
// incomplete one and a shard from the dump it was cut from.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dump/compress.h"

namespace pbrtfilm {

struct ShardSplitOptions {
  std::vector<std::string> inputs;  // dumps (binary or JSON; "-" is stdin), read as one stream
  std::string prefix;               // the shards are PREFIX-0.bin, PREFIX-1.bin, ...
  int shards = 2;                   // 1 .. 100000
  // Records per piece dealt round-robin when the total is not known in
  // advance (stdin, JSON); binary files are cut into contiguous runs.
  size_t chunkRecords = 4096;
  bool fsync = false;  // every shard and its folder
  int compress = 0;    // 0: plain blocks; 1 .. 19: compressed record blocks at this zstd level
};

struct ShardSplitResult {
  std::vector<std::string> paths;      // the shards, in order
  std::vector<uint64_t> records;       // records in each shard
  uint64_t total = 0;                  // records read (the sum of `records`)
  std::vector<std::string> warnings;   // the reader's
};

// PREFIX-0.bin ... PREFIX-(n-1).bin.
std::vector<std::string> ShardPaths(const std::string& prefix, int n);

// Deals the records: with the total T known (binary files, from their block
// headers) shard s gets the records [ceil(s T / N), ceil((s+1) T / N)) in
// dump order; otherwise pieces go round-robin, one record per shard in the
// first round and twice as many each round up to chunkRecords, so every shard
// is within one piece of T / N and none is empty when there are at least N
// records. Throws UsageError (a known total below N, bad options, an output
// that is an input) or InputError (a shard would be empty: nothing is
// written; unreadable or bad input; a write failure).
ShardSplitResult SplitIntoShards(const ShardSplitOptions& o);

}  // namespace pbrtfilm
