// A self-test of pbrtfilm_recorder without pbrt: worker threads fill
// TileBuffers and merge them under a "film mutex" in a fixed order that is
// not the order they were built in, splat from every thread, and the dump is
// closed the way pbrt-v3.patch closes it (CloseOrExit). The dump is then read
// back block by block and with pbrtfilm::DumpReader. The film's settings are
// recorded as pbrt-v3.patch records them (SetFilm in CreateFilm, SetRender in
// MakeIntegrator, before any block) and read back as the dump's first block.
//
//   recorder_selftest OUT.bin            record and check; prints a summary
//   recorder_selftest --fsize N OUT.bin  files limited to N bytes: the dump
//                                        cannot be written completely, so
//                                        CloseOrExit must exit 1, leaving no OUT.bin
//   recorder_selftest --unmerged OUT.bin a tile dropped without merge: exit 1
//   recorder_selftest --late OUT.bin     a tile merged after the close: exit 1,
//                                        OUT.bin removed
//   recorder_selftest --late-settings OUT.bin  SetRender after the first block:
//                                        the record can no longer come first: exit 1
//   recorder_selftest --compress N OUT.bin  the same as the first, every block
//                                        written compressed at zstd level N
//                                        (kind 3; "integer sampledumpcompress" N);
//                                        their records are checked as read back
//                                        by pbrtfilm::DumpReader
//
// Exit status: 0 checks passed, 1 the recorder refused (expected in the
// failure modes), 2 usage, 4 a check failed.
#include "pbrtfilm_recorder.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace {

constexpr int kThreads = 4, kTiles = 24, kEmptyTile = 5, kSplatsPerThread = 20000;
constexpr int kWidth = 96, kHeight = 64;

int failures = 0;
void Check(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "recorder_selftest: FAIL: %s\n", what.c_str());
    ++failures;
  }
}

int TileSamples(int tile) { return tile == kEmptyTile ? 0 : 100 + 37 * tile; }

struct Block {
  uint32_t kind;  // a compressed block's: the kind of its records (1, 2)
  std::vector<pbrtfilm::DumpRecord> records;  // a compressed block's: filled by FillPacked
  std::string payload;  // an extension block's (kind 128: the settings record)
  bool packed = false;  // a compressed record block (kind 3)
};

std::vector<Block> ReadBlocks(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<char> data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<Block> blocks;
  if (data.size() < 48 || std::memcmp(data.data(), "PBRTSMP", 8) != 0) {
    Check(false, path + ": no dump header");
    return blocks;
  }
  uint32_t headerBytes;
  std::memcpy(&headerBytes, data.data() + 12, 4);
  size_t pos = headerBytes;
  while (pos + 8 <= data.size()) {
    Block b;
    uint32_t count;
    std::memcpy(&b.kind, data.data() + pos, 4);
    std::memcpy(&count, data.data() + pos + 4, 4);
    pos += 8;
    if (b.kind >= 3) {  // version 2: an extension block, count = payload bytes
      if (pos + count > data.size()) break;
      b.payload.assign(data.data() + pos, count);
      pos += count;
      if (b.kind == 3 && b.payload.size() >= 16) {  // layout, kind, count, reserved, frame
        uint32_t head[4];
        std::memcpy(head, b.payload.data(), 16);
        Check(head[0] == 1 && head[3] == 0, path + ": a compressed block's layout 1, reserved 0");
        b.packed = true;
        b.kind = head[1];
        b.records.resize(head[2]);
        b.payload.clear();
      }
      blocks.push_back(std::move(b));
      continue;
    }
    if (pos + size_t(count) * 24 > data.size()) break;
    b.records.resize(count);
    std::memcpy(b.records.data(), data.data() + pos, size_t(count) * 24);
    pos += size_t(count) * 24;
    blocks.push_back(std::move(b));
  }
  Check(pos == data.size(), path + ": trailing or truncated bytes");
  return blocks;
}

// The records of the compressed blocks, from DumpReader: each kind's records
// come in file order, so the blocks of a kind take them one after the other.
void FillPacked(const std::string& path, std::vector<Block>& blocks) {
  std::vector<pbrtfilm::DumpRecord> all[2], s, p;
  pbrtfilm::DumpReader reader(path);
  while (reader.Next(s, p)) {
    all[0].insert(all[0].end(), s.begin(), s.end());
    all[1].insert(all[1].end(), p.begin(), p.end());
  }
  size_t used[2] = {0, 0};
  for (Block& b : blocks) {
    if (b.kind != 1 && b.kind != 2) continue;
    const int k = int(b.kind) - 1;
    if (used[k] + b.records.size() > all[k].size()) {
      Check(false, path + ": DumpReader reads fewer records than the blocks hold");
      return;
    }
    if (b.packed)
      std::copy(all[k].begin() + used[k], all[k].begin() + used[k] + b.records.size(), b.records.begin());
    else
      Check(std::equal(b.records.begin(), b.records.end(), all[k].begin() + used[k],
                       [](const pbrtfilm::DumpRecord& x, const pbrtfilm::DumpRecord& y) {
                         return std::memcmp(&x, &y, sizeof x) == 0;
                       }),
            path + ": DumpReader reads a plain block's records");
    used[k] += b.records.size();
  }
  Check(used[0] == all[0].size() && used[1] == all[1].size(), path + ": DumpReader reads more records than the blocks hold");
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode, path;
  long long fsize = 0;
  int compress = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--fsize" && i + 1 < argc) mode = a, fsize = std::atoll(argv[++i]);
    else if (a == "--compress" && i + 1 < argc) compress = std::atoi(argv[++i]);
    else if (a == "--unmerged" || a == "--late" || a == "--late-settings") mode = a;
    else if (path.empty() && a[0] != '-') path = a;
    else path.clear(), i = argc;
  }
  if (path.empty()) {
    std::fprintf(stderr, "usage: recorder_selftest [--compress N] [--fsize N | --unmerged | --late | --late-settings] OUT.bin\n");
    return 2;
  }
  if (mode == "--fsize") {
    std::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails with EFBIG instead
    rlimit lim{rlim_t(fsize), rlim_t(fsize)};
    if (setrlimit(RLIMIT_FSIZE, &lim) != 0) return 2;
  }

  // What pbrt does: CreateFilm opens the dump (the full resolution, the crop window).
  std::unique_ptr<pbrtfilm_recorder::Recorder> dump =
      pbrtfilm_recorder::Recorder::OpenOrExit(path, kWidth, kHeight, 0.f, 1.f, 0.25f, 1.f, compress);
  // CreateFilm: the film's filter (Filter::Describe and its radius), scale,
  // maxsampleluminance, in pbrt's Float; MakeIntegrator: the sampler's count
  // and the splat scale as BDPTIntegrator::Render computes it.
  const std::vector<std::pair<std::string, float>> mitchell = {{"B", 1.f / 3.f}, {"C", 0.25f}};
  dump->SetFilm(std::string("mitchell"), 2.f, 1.5f, mitchell, 1.f, std::numeric_limits<float>::infinity());
  const long long spp = 16;
  const float bdptSplatScale = 1.0f / spp;
  if (mode != "--late-settings") dump->SetRender("bdpt", "halton", spp, bdptSplatScale, "/some/where/scene.pbrt");

  // The merge order: a fixed permutation of the tiles.
  std::vector<int> order(kTiles);
  for (int i = 0; i < kTiles; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  std::vector<int> position(kTiles);
  for (int i = 0; i < kTiles; ++i) position[order[i]] = i;

  std::mutex filmMutex;  // pbrt's Film::mutex
  std::mutex turnMutex;
  std::condition_variable turnCv;
  int turn = 0;  // the merge position whose tile merges next
  std::vector<std::thread> workers;
  for (int t = 0; t < kThreads; ++t)
    workers.emplace_back([&, t] {
      std::vector<int> mine;  // tiles t, t + kThreads, ... in merge order
      for (int tile = t; tile < kTiles; tile += kThreads) mine.push_back(tile);
      std::sort(mine.begin(), mine.end(), [&](int a, int b) { return position[a] < position[b]; });
      int splats = 0;
      for (size_t k = 0; k < mine.size(); ++k) {
        const int tile = mine[k];
        // GetFilmTile: a tile bound to the film's recorder; AddSample on this thread.
        std::unique_ptr<pbrtfilm_recorder::TileBuffer> ft(new pbrtfilm_recorder::TileBuffer(dump.get()));
        for (int i = 0; i < TileSamples(tile); ++i)
          ft->AddSample(float(tile % 6) * 16 + float(i % 16) + 0.5f, float(tile / 6) * 16 + float(i / 16 % 16) + 0.5f,
                        float(t), float(i), 1.f, float(tile));
        // Film::AddSplat from this thread, spread over its tiles.
        const int until = int(kSplatsPerThread * (k + 1) / mine.size());
        for (; splats < until; ++splats)
          dump->AddSplat(float(splats % kWidth) + 0.25f, float(splats / kWidth % kHeight) + 0.75f, float(t),
                         float(splats), 0.5f);
        if (mode == "--unmerged" && tile == order[0]) ft.reset();  // dropped, never merged
        std::unique_lock<std::mutex> lk(turnMutex);
        turnCv.wait(lk, [&] { return turn == position[tile]; });
        {
          // MergeFilmTile: the flush under the film's mutex.
          std::lock_guard<std::mutex> film(filmMutex);
          if (ft) ft->Flush();
        }
        ++turn;
        turnCv.notify_all();
      }
    });
  for (auto& w : workers) w.join();
  // Too late: the blocks are written, the record cannot come first any more.
  if (mode == "--late-settings") dump->SetRender("bdpt", "halton", spp, bdptSplatScale, "scene.pbrt");
  dump->CloseOrExit();  // Film::WriteImage; exits 1 if the dump is incomplete
  if (mode == "--late") {
    pbrtfilm_recorder::TileBuffer late(dump.get());
    late.AddSample(1.5f, 1.5f, 1.f, 1.f, 1.f, 1.f);
    late.Flush();
    dump->CloseOrExit();  // must exit 1 and remove the dump
    std::fprintf(stderr, "recorder_selftest: FAIL: records after the close were accepted\n");
    return 4;
  }
  if (!mode.empty()) {
    std::fprintf(stderr, "recorder_selftest: FAIL: %s: the recorder did not refuse\n", mode.c_str());
    return 4;
  }
  const uint64_t samplesWritten = dump->Samples(), splatsWritten = dump->Splats();
  dump.reset();

  // The block structure: the tiles' blocks in merge order (none for the empty
  // tile), each thread's splats in 16384-record blocks plus its remainder.
  uint64_t expectSamples = 0;
  for (int tile = 0; tile < kTiles; ++tile) expectSamples += TileSamples(tile);
  Check(samplesWritten == expectSamples, "Samples() counts every sample");
  Check(splatsWritten == uint64_t(kThreads) * kSplatsPerThread, "Splats() counts every splat");
  std::vector<Block> blocks = ReadBlocks(path);
  FillPacked(path, blocks);
  size_t packed = 0;
  for (const Block& b : blocks) packed += b.packed;
  // Every record block compressed, or none.
  Check(packed == (compress ? blocks.size() - 1 : 0), "every record block compressed when asked, none otherwise");
  std::vector<int> merged;
  std::vector<int> splatBlocks(kThreads, 0);
  std::vector<float> nextSplat(kThreads, 0.f);
  // The settings record is the first block, and the only extension block.
  Check(!blocks.empty() && blocks[0].kind == 128, "the first block is the settings record (kind 128)");
  const std::string record = blocks.empty() ? "" : blocks[0].payload;
  for (const char* part : {"\"renderer\":{\"name\":\"pbrt-v3\",\"version\":\"13d871f\"}",
                           "\"filter\":{\"name\":\"mitchell\",\"xwidth\":2.0,\"ywidth\":1.5,\"B\":0.33333334,\"C\":0.25}",
                           "\"splat_scale\":0.0625", "\"max_sample_luminance\":null", "\"samples_per_pixel\":16",
                           "\"splat_scale_from\":\"1 / 16 samples per pixel (bdpt, sampler \\\"halton\\\")\"",
                           "\"sampler\":\"halton\"", "\"integrator\":\"bdpt\"", "\"scene_file\":\"scene.pbrt\""})
    Check(record.find(part) != std::string::npos, "the settings record holds " + std::string(part) + ": " + record);
  for (const Block& b : blocks) {
    if (b.kind >= 3) {
      Check(&b == &blocks[0], "no extension block but the settings record");
      continue;
    }
    Check(!b.records.empty(), "no empty block");
    if (b.records.empty()) continue;
    if (b.kind == 1) {
      const int tile = int(b.records[0].weight);
      merged.push_back(tile);
      Check(int(b.records.size()) == TileSamples(tile), "a tile's block holds exactly its samples");
      for (size_t i = 0; i < b.records.size(); ++i)
        Check(b.records[i].weight == float(tile) && b.records[i].L[1] == float(i), "a tile's samples, in order");
    } else {
      Check(b.kind == 2, "block kinds 1 and 2 only");
      const int t = int(b.records[0].L[0]);
      Check(t >= 0 && t < kThreads, "a splat's thread");
      if (t < 0 || t >= kThreads) continue;
      ++splatBlocks[t];
      Check(b.records.size() == pbrtfilm_recorder::Recorder::kSplatBufferRecords ||
                b.records.size() == kSplatsPerThread % pbrtfilm_recorder::Recorder::kSplatBufferRecords,
            "a splat block is a full buffer or a thread's remainder");
      for (const auto& r : b.records) {
        Check(r.L[0] == float(t) && r.L[1] == nextSplat[t] && r.weight == 1.f, "one thread's splats, in order");
        nextSplat[t] = r.L[1] + 1;
      }
    }
  }
  std::vector<int> expectMerged;
  for (int tile : order)
    if (TileSamples(tile) > 0) expectMerged.push_back(tile);
  Check(merged == expectMerged, "sample blocks are in merge order");
  for (int t = 0; t < kThreads; ++t) {
    Check(splatBlocks[t] == 2, "two splat blocks per thread");
    Check(nextSplat[t] == float(kSplatsPerThread), "every splat of every thread");
  }

  // The same dump through the public reader.
  pbrtfilm::DumpReader reader(path);
  Check(reader.Header().width == kWidth && reader.Header().height == kHeight, "DumpReader: resolution");
  Check(reader.Header().cropWindow[2] == 0.25f, "DumpReader: crop window");
  const pbrtfilm::DumpSettings& st = reader.Header().settings;
  Check(st.renderer == "pbrt-v3" && st.rendererVersion == pbrtfilm_recorder::Recorder::kRendererVersion,
        "DumpReader: renderer");
  Check(st.filter == "mitchell" && st.filterParameters.size() == 4, "DumpReader: the filter");
  for (const auto& kv : st.filterParameters)
    Check(float(kv.second) == (kv.first == "xwidth" ? 2.f : kv.first == "ywidth" ? 1.5f
                               : kv.first == "B"    ? 1.f / 3.f : 0.25f),
          "DumpReader: filter parameter " + kv.first + " as pbrt's Float");
  Check(float(st.splatScale) == bdptSplatScale && st.scale == 1 && std::isinf(st.maxSampleLuminance),
        "DumpReader: splat scale, scale, maxsampleluminance");
  Check(st.samplesPerPixel == 16 && st.sampler == "halton" && st.integrator == "bdpt" &&
            st.sceneFile == "scene.pbrt",
        "DumpReader: sampler, integrator, scene file");
  std::vector<pbrtfilm::DumpRecord> s, p;
  uint64_t ns = 0, np = 0;
  while (reader.Next(s, p)) ns += s.size(), np += p.size();
  Check(ns == expectSamples && np == splatsWritten, "DumpReader reads every record");

  const std::string how = compress ? ", " + std::to_string(packed) + " compressed at zstd level " + std::to_string(compress) : "";
  std::printf("recorder_selftest: settings record, %llu camera samples in %zu blocks, %llu splats in %d blocks, "
              "%zu blocks%s: %s\n",
              (unsigned long long)expectSamples, merged.size(), (unsigned long long)splatsWritten,
              kThreads * 2, blocks.size(), how.c_str(), failures ? "FAIL" : "ok");
  return failures ? 4 : 0;
}
