// pbrtfilm annotate: a copy of a dump with a settings record read from the
// scene file it was rendered from (docs/SAMPLE_FORMAT.md, version 2). The
// records are copied byte for byte and block for block (a binary input's
// block structure is kept: pbrt-v3's replay merges tiles in block order);
// the input is read once, as a stream, checked as every reader checks it,
// and the output appears only when it is complete.
#pragma once
#include <cstdint>
#include <string>

#include "dump/dump_settings.h"

namespace pbrtfilm {

struct AnnotateOptions {
  std::string input, scene, output;
  bool replace = false;  // an input whose own record differs from the scene's: replace it (else an error)
  bool fsync = false;
  int compress = 0;  // > 0: write compressed record blocks (kind 3) at this zstd level
};

struct AnnotateResult {
  uint64_t samples = 0, splats = 0, blocks = 0;
  RecordedSettings settings;
  std::string replaced;  // the first difference from the record the input had, when one was replaced
  std::vector<std::string> warnings;
};

AnnotateResult Annotate(const AnnotateOptions& o);

// pbrtfilm compress: the same copy (records, blocks, settings record, shard
// extension) with every block compressed (kind 3 at zstd `level`), or with
// `level` 0 every block plain (a dump for readers that do not know kind 3).
// The input may be any dump, gzip/zstd streams included.
struct CompressOptions {
  std::string input, output;
  int level = 3;
  bool fsync = false;
};
struct CompressResult {
  uint64_t samples = 0, splats = 0, blocks = 0, bytesIn = 0, bytesOut = 0;
  std::vector<std::string> warnings;
};
CompressResult CompressDump(const CompressOptions& o);

}  // namespace pbrtfilm
