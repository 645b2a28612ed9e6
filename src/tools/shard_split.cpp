#include "tools/shard_split.h"

#include <algorithm>
#include <memory>
#include <utility>

#include "dump/dump_writer.h"
#include "base/errors.h"
#include "base/output_file.h"
#include "pipeline/reconstruct.h"
#include "dump/sample_reader.h"

namespace pbrtfilm {

namespace {

// Which shard each record goes to: contiguous runs when the total is known,
// else round-robin pieces that double each round up to `chunk`.
class Dealer {
 public:
  Dealer(uint64_t shards, uint64_t total, size_t chunk) : n_(shards), total_(total), chunk_(chunk) {}
  // The shard of the record `index` and how many records from there stay in it.
  std::pair<size_t, uint64_t> NextRun(uint64_t index) {
    if (total_) {
      const uint64_t s = std::min<uint64_t>(n_ - 1, index * n_ / total_);
      return {size_t(s), ((s + 1) * total_ + n_ - 1) / n_ - index};
    }
    if (left_ == 0) {
      if (++shard_ == n_) {
        shard_ = 0;
        piece_ = std::min<uint64_t>(piece_ * 2, chunk_);
      }
      left_ = piece_;
    }
    return {size_t(shard_), left_};
  }
  // `n` records of the run NextRun gave were written.
  void Took(uint64_t n) {
    if (!total_) left_ -= n;
  }

 private:
  uint64_t n_, total_, chunk_;
  uint64_t shard_ = 0, piece_ = 1, left_ = 1;  // round-robin state
};

void CheckShardOptions(const ShardSplitOptions& o) {
  if (o.inputs.empty()) throw UsageError("split: no input");
  if (o.prefix.empty()) throw UsageError("split: an empty shard prefix");
  if (o.shards < 1 || o.shards > 100000) throw UsageError("split: " + std::to_string(o.shards) + " shards: expected 1 .. 100000");
  if (o.chunkRecords < 1 || o.chunkRecords > (size_t(1) << 30))
    throw UsageError("split: chunk records " + std::to_string(o.chunkRecords) + ": expected 1 .. 1073741824");
  if (o.compress < 0 || o.compress > 19)
    throw UsageError("split: compression level " + std::to_string(o.compress) + ": expected 0 (plain) or 1 .. 19");
}

}  // namespace

std::vector<std::string> ShardPaths(const std::string& prefix, int n) {
  std::vector<std::string> paths;
  for (int i = 0; i < n; ++i) paths.push_back(prefix + "-" + std::to_string(i) + ".bin");
  return paths;
}

ShardSplitResult SplitIntoShards(const ShardSplitOptions& o) {
  CheckShardOptions(o);
  ShardSplitResult r;
  r.paths = ShardPaths(o.prefix, o.shards);
  std::vector<NamedPath> named;
  for (const std::string& p : r.paths) named.push_back({"shard", p});
  CheckOutputPaths(o.inputs, named);
  ReaderOptions ro;
  ro.chunkRecords = o.chunkRecords;
  auto src = OpenDumps(o.inputs, ro);
  // the hash and count of the whole input are filled in at the end
  Header h = src->GetHeader();
  h.split = SplitInfo{true, 0, uint32_t(o.shards), 0, 0};
  std::vector<std::unique_ptr<BinaryDumpWriter>> out;
  for (const std::string& p : r.paths) {
    out.push_back(std::make_unique<BinaryDumpWriter>(p, h, OutputOptions{o.fsync}));
    if (o.compress) out.back()->SetCompression(o.compress);
  }
  const DumpCounts known = ScanCounts(o.inputs);
  const uint64_t total = known.known ? known.samples + known.splats : 0;
  if (known.known && total < uint64_t(o.shards))
    throw UsageError("split: " + std::to_string(total) + " record" + (total == 1 ? "" : "s") + " cannot make " +
                     std::to_string(o.shards) + " non-empty shards");
  Dealer deal(uint64_t(o.shards), total, o.chunkRecords);
  r.records.assign(out.size(), 0);
  SampleChunk c;
  uint64_t hash = 0;
  while (src->Next(c)) {
    // the chunk's records in order: its samples, then its splats
    for (uint32_t kind = 1; kind <= 2; ++kind) {
      const RecordVector& v = kind == 1 ? c.samples : c.splats;
      for (size_t i = 0; i < v.size();) {
        const auto run = deal.NextRun(r.total + i);
        const size_t n = size_t(std::min<uint64_t>(v.size() - i, run.second));
        out[run.first]->WriteBlock(kind, v.data() + i, n);
        r.records[run.first] += n;
        deal.Took(n);
        i += n;
      }
      r.total += v.size();
    }
    hash += ChunkHash(c);
  }
  for (size_t i = 0; i < out.size(); ++i)
    if (r.records[i] == 0)
      throw InputError("split: shard " + std::to_string(i) + " would be empty (" + std::to_string(r.total) +
                       " records for " + std::to_string(o.shards) + " shards); nothing written");
  for (size_t i = 0; i < out.size(); ++i) {
    out[i]->SetSplit(SplitInfo{true, uint32_t(i), uint32_t(o.shards), hash, r.total});
    out[i]->Close();
  }
  r.warnings = src->Stats().warnings;
  return r;
}

}  // namespace pbrtfilm
