// The public API (include/pbrtfilm/), linked as a renderer links it: the
// shared library only, no internal header.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <thread>

#include "pbrtfilm/pbrtfilm.h"

namespace {

std::string Temp(const std::string& name) {
  static const std::string dir = [] {
    char t[] = "/tmp/pbrtfilm-api-XXXXXX";
    return std::string(mkdtemp(t));
  }();
  return dir + "/" + name;
}

bool Exists(const std::string& p) {
  struct stat st {};
  return stat(p.c_str(), &st) == 0;
}

std::string Slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST_CASE("API: version macros", "[api]") {
  CHECK(PBRTFILM_API_VERSION >= 1);
  CHECK(std::string(PBRTFILM_VERSION) ==
        std::to_string(PBRTFILM_VERSION_MAJOR) + "." + std::to_string(PBRTFILM_VERSION_MINOR) + "." +
            std::to_string(PBRTFILM_VERSION_PATCH));
}

TEST_CASE("API: threads write through per-thread buffers; blocks land whole, in flush order", "[api]") {
  pbrtfilm::DumpOptions o;
  o.width = 64;
  o.height = 32;
  const std::string path = Temp("threads.bin");
  pbrtfilm::DumpWriter w(path, o);
  CHECK_FALSE(Exists(path));  // only a temporary file until Close
  const int kThreads = 4, kTiles = 8, kPerTile = 1000;
  std::vector<std::thread> ts;
  for (int t = 0; t < kThreads; ++t)
    ts.emplace_back([&, t] {
      pbrtfilm::DumpWriter::Buffer b = w.NewBuffer();
      for (int tile = 0; tile < kTiles; ++tile) {
        for (int i = 0; i < kPerTile; ++i)
          b.AddSample(float(tile * 8 + (i % 8)) + 0.5f, float(t * 8 + (i / 8) % 8) + 0.5f, float(t), float(tile),
                      float(i), 1.f);
        b.AddSplat(1.5f, 2.5f, 0.25f, 0.5f, 0.75f);
        b.Flush();  // one block per "tile"
      }
    });
  for (auto& t : ts) t.join();
  CHECK(w.Samples() == uint64_t(kThreads * kTiles * kPerTile));
  CHECK(w.Splats() == uint64_t(kThreads * kTiles));
  w.Close();
  REQUIRE(Exists(path));
  // Each camera-sample block is one flush: kPerTile records of one thread and tile.
  pbrtfilm::DumpReader r(path, 1 << 20);
  CHECK(r.Header().width == 64);
  std::vector<pbrtfilm::DumpRecord> s, p;
  size_t samples = 0, splats = 0;
  while (r.Next(s, p)) {
    samples += s.size();
    splats += p.size();
  }
  CHECK(samples == size_t(kThreads * kTiles * kPerTile));
  CHECK(splats == size_t(kThreads * kTiles));
  // The raw blocks: (kind 1, kPerTile records of one (thread, tile)), then (kind 2, 1).
  const std::string bytes = Slurp(path);
  size_t off = 48, blocks = 0;
  while (off < bytes.size()) {
    uint32_t kind, count;
    std::memcpy(&kind, &bytes[off], 4);
    std::memcpy(&count, &bytes[off + 4], 4);
    const size_t recs = off + 8;
    if (kind == 1) {
      REQUIRE(count == uint32_t(kPerTile));
      float first[6], last[6];
      std::memcpy(first, &bytes[recs], 24);
      std::memcpy(last, &bytes[recs + 24 * (count - 1)], 24);
      CHECK(first[2] == last[2]);  // the same thread
      CHECK(first[3] == last[3]);  // the same tile
      CHECK(first[4] == 0.f);
      CHECK(last[4] == float(kPerTile - 1));
    } else {
      CHECK(kind == 2);
      CHECK(count == 1);
    }
    off = recs + 24 * size_t(count);
    ++blocks;
  }
  CHECK(off == bytes.size());
  CHECK(blocks == size_t(2 * kThreads * kTiles));
}

TEST_CASE("API: compressed blocks (DumpOptions::compress) read back bit for bit, block for block", "[api]") {
  pbrtfilm::DumpOptions o;
  o.width = 64;
  o.height = 32;
  const std::string plain = Temp("plain.bin"), packed = Temp("packed.bin");
  for (int level : {0, 3}) {
    o.compress = level;
    pbrtfilm::DumpWriter w(level ? packed : plain, o);
    std::vector<std::thread> ts;
    for (int t = 0; t < 3; ++t)
      ts.emplace_back([&, t] {
        pbrtfilm::DumpWriter::Buffer b = w.NewBuffer();
        for (int i = 0; i < 3000; ++i) {
          b.AddSample(float(i % 64) + 0.25f, float(t * 8) + 0.5f, float(i) * 0.001f, float(t), 1.f / float(i + 1), 1.f);
          if (i % 1000 == 999) b.Flush();
        }
      });
    for (auto& t : ts) t.join();
    w.Close();
  }
  const std::string a = Slurp(plain), b = Slurp(packed);
  CHECK(b.size() * 2 < a.size());
  uint32_t version, kind;
  std::memcpy(&version, &b[8], 4);
  std::memcpy(&kind, &b[48], 4);
  CHECK(version == 2);
  CHECK(kind == 3);
  // The same records in the same blocks: the threads' flush order may differ
  // between the two runs, so compare the set of blocks.
  auto blocks = [](const std::string& path) {
    pbrtfilm::DumpReader r(path, 1000);
    std::vector<std::string> v;
    std::vector<pbrtfilm::DumpRecord> s, p;
    while (r.Next(s, p)) v.emplace_back(reinterpret_cast<const char*>(s.data()), s.size() * sizeof(s[0]));
    std::sort(v.begin(), v.end());
    return v;
  };
  const auto pa = blocks(plain), pb = blocks(packed);
  CHECK(pa.size() == 9);
  CHECK(pa == pb);
  o.compress = 20;
  CHECK_THROWS_WITH(pbrtfilm::DumpWriter(Temp("bad.bin"), o), Catch::Contains("DumpOptions::compress 20"));
}

TEST_CASE("API: errors are pbrtfilm::Error naming the file; nothing is left behind", "[api]") {
  pbrtfilm::DumpOptions o;
  o.width = 0;
  o.height = 10;
  CHECK_THROWS_AS(pbrtfilm::DumpWriter(Temp("bad.bin"), o), pbrtfilm::Error);
  o.width = 10;
  CHECK_THROWS_WITH(pbrtfilm::DumpWriter("/nonexistent-dir/x.bin", o), Catch::Contains("/nonexistent-dir"));
  {
    // Destroyed without Close: no file, and an old file is untouched.
    std::ofstream(Temp("old.bin")) << "old";
    pbrtfilm::DumpWriter w(Temp("old.bin"), o);
    auto b = w.NewBuffer();
    b.AddSample(1, 1, 1, 1, 1, 1);
  }
  CHECK(Slurp(Temp("old.bin")) == "old");
  // A full device: the error comes at the latest from Close.
  if (Exists("/dev/full")) {
    pbrtfilm::DumpWriter w("/dev/full", o);
    std::vector<pbrtfilm::DumpRecord> many(100000, pbrtfilm::DumpRecord{{1, 1}, {1, 1, 1}, 1});
    bool failed = false;
    try {
      w.WriteSamples(many.data(), many.size());
      w.Close();
    } catch (const pbrtfilm::Error& e) {
      failed = true;
      CHECK(std::string(e.what()).find("No space left on device") != std::string::npos);
    }
    CHECK(failed);
  }
  std::ofstream(Temp("junk.bin")) << "PBRTSMX\0 and more bytes than a header holds, surely enough of them here";
  CHECK_THROWS_WITH(pbrtfilm::DumpReader(Temp("junk.bin")), Catch::Contains("junk.bin:0: "));
  pbrtfilm::ReconstructSettings s;
  s.alpha = 3;  // box has no alpha
  CHECK_THROWS_WITH(pbrtfilm::ReconstructRecords(o, {}, {}, s), Catch::Contains("alpha applies to the gaussian filter"));
}

TEST_CASE("API: in-process reconstruction equals the command line's bits", "[api]") {
  pbrtfilm::DumpOptions o;
  o.width = 48;
  o.height = 40;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<pbrtfilm::DumpRecord> samples, splats;
  for (int i = 0; i < 30000; ++i)
    samples.push_back({{u(rng) * 52 - 2, u(rng) * 44 - 2}, {u(rng), u(rng) * 2, u(rng) * 4}, 0.5f + u(rng)});
  for (int i = 0; i < 500; ++i) splats.push_back({{u(rng) * 48, u(rng) * 40}, {u(rng), u(rng), u(rng)}, 1.f});
  const std::string path = Temp("inproc.bin");
  {
    pbrtfilm::DumpWriter w(path, o);
    w.WriteSamples(samples.data(), samples.size());
    w.WriteSplats(splats.data(), splats.size());
    w.Close();
  }
  pbrtfilm::ReconstructSettings s;
  s.filter = "mitchell";
  s.xradius = 1.5f;
  s.yradius = 1.5f;
  s.B = 0.5f;
  s.splatScale = 0.25f;
  s.threads = 3;
  const pbrtfilm::FilmImage a = pbrtfilm::ReconstructRecords(o, samples, splats, s);
  s.threads = 1;
  const pbrtfilm::FilmImage b = pbrtfilm::ReconstructDump({path}, s);
  REQUIRE(a.rgb.size() == size_t(48 * 40 * 3));
  CHECK(a.samples == 30000);
  CHECK(a.splats == 500);
  CHECK(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * 4) == 0);
  // The command line on the same dump, written as PFM (bottom row first).
  const char* bin = std::getenv("PBRTFILM");
  if (!bin) return;
  const std::string out = Temp("inproc.pfm");
  const std::string cmd = std::string(bin) + " reconstruct " + path + " -o " + out +
                          " --filter mitchell --radius 1.5 --B 0.5 --splat-scale 0.25 -q";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const std::string pfm = Slurp(out);
  const std::string head = "PF\n48 40\n-1.000000\n";
  REQUIRE(pfm.size() == head.size() + a.rgb.size() * 4);
  size_t differ = 0;
  for (int y = 0; y < 40; ++y)
    differ += std::memcmp(&pfm[head.size() + size_t(39 - y) * 48 * 12], &a.rgb[size_t(y) * 48 * 3], 48 * 12) != 0;
  CHECK(differ == 0);
}

TEST_CASE("API: misuse of the writer never loses records silently nor hangs", "[api]") {
  pbrtfilm::DumpOptions o;
  o.width = 8;
  o.height = 8;
  auto count = [](const std::string& path) {
    pbrtfilm::DumpReader r(path);
    std::vector<pbrtfilm::DumpRecord> s, p;
    size_t n = 0;
    while (r.Next(s, p)) n += s.size() + p.size();
    return n;
  };
  SECTION("Close while a buffer holds records throws and closes nothing; after a flush it succeeds") {
    pbrtfilm::DumpWriter w(Temp("held.bin"), o);
    auto b = w.NewBuffer();
    b.AddSample(1, 1, 1, 1, 1, 1);
    b.AddSplat(2, 2, 1, 1, 1);
    CHECK_THROWS_WITH(w.Close(), Catch::Contains("held.bin: Close with 1 buffer still holding records"));
    CHECK_FALSE(Exists(Temp("held.bin")));
    b.Flush();
    w.Close();
    CHECK(count(Temp("held.bin")) == 2);
    // a record after the close has nowhere to go: an error, not a silent drop
    CHECK_THROWS_WITH(b.AddSample(1, 1, 1, 1, 1, 1), Catch::Contains("after the dump writer was closed"));
  }
  SECTION("a moved-from buffer refuses records") {
    pbrtfilm::DumpWriter w(Temp("moved.bin"), o);
    auto a = w.NewBuffer();
    a.AddSample(1, 1, 1, 1, 1, 1);
    auto b = std::move(a);
    CHECK_THROWS_WITH(a.AddSample(2, 2, 1, 1, 1, 1), Catch::Contains("moved-from dump buffer"));
    CHECK(a.Size() == 0);
    b.Flush();
    w.Close();
    CHECK(count(Temp("moved.bin")) == 1);
  }
  SECTION("a buffer that outlives its writer neither hangs nor writes a file") {
    std::unique_ptr<pbrtfilm::DumpWriter::Buffer> b;
    {
      pbrtfilm::DumpWriter w(Temp("outlived.bin"), o);
      b.reset(new pbrtfilm::DumpWriter::Buffer(w.NewBuffer()));
      b->AddSample(1, 1, 1, 1, 1, 1);
    }  // destroyed without Close: no file
    CHECK_THROWS_WITH(b->Flush(), Catch::Contains("closed"));
    b.reset();
    CHECK_FALSE(Exists(Temp("outlived.bin")));
  }
  SECTION("a colour code that is neither RGB nor XYZ is refused, naming the file") {
    o.color = static_cast<pbrtfilm::DumpColor>(7);
    CHECK_THROWS_WITH(pbrtfilm::DumpWriter(Temp("c7.bin"), o), Catch::Contains("c7.bin: DumpOptions::color 7"));
    CHECK_FALSE(Exists(Temp("c7.bin")));
  }
}
