// The public API (include/pbrtfilm/), linked as a renderer links it: the
// shared library only, no internal header.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <thread>
#include <vector>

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

namespace {

// A record's bytes, as a key (every record of the tests below is distinct).
std::string Key(const pbrtfilm::DumpRecord& r) { return std::string(reinterpret_cast<const char*>(&r), sizeof r); }

// An RGB PFM of w x h pixels, `rgb` top row first (PFM stores the bottom row first).
void WritePfm(const std::string& path, int w, int h, const std::vector<float>& rgb) {
  std::ofstream f(path, std::ios::binary);
  f << "PF\n" << w << " " << h << "\n-1.0\n";
  for (int y = h - 1; y >= 0; --y) f.write(reinterpret_cast<const char*>(&rgb[size_t(y) * w * 3]), std::streamsize(w) * 12);
}

// A w x h dump of these blocks, in order: (1 camera samples or 2 splats, the records); its path.
std::string WriteDump(const std::string& name, int w, int h,
                      const std::vector<std::pair<int, std::vector<pbrtfilm::DumpRecord>>>& blocks) {
  pbrtfilm::DumpOptions o;
  o.width = w;
  o.height = h;
  pbrtfilm::DumpWriter out(Temp(name), o);
  for (const auto& [kind, recs] : blocks)
    if (kind == 1)
      out.WriteSamples(recs.data(), recs.size());
    else
      out.WriteSplats(recs.data(), recs.size());
  out.Close();
  return Temp(name);
}

std::string Run(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[4096];
    for (size_t k; (k = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, k);
    pclose(p);
  }
  return out;
}

}  // namespace

TEST_CASE("API: SplitDump deals every record into exactly one of N shards, in contiguous runs", "[api]") {
  std::vector<pbrtfilm::DumpRecord> samples, splats;
  for (int i = 0; i < 1000; ++i)
    samples.push_back({{float(i % 32) + 0.25f, float(i / 32 % 16) + 0.5f}, {float(i), 1.f, 2.f}, 1.f});
  for (int i = 0; i < 10; ++i) splats.push_back({{float(i) + 0.5f, 3.5f}, {0.5f, float(i), 0.25f}, 1.f});
  const std::string path = WriteDump("split-src.bin", 32, 16,
                                     {{1, {samples.begin(), samples.begin() + 600}},
                                      {2, splats},
                                      {1, {samples.begin() + 600, samples.end()}}});
  pbrtfilm::SplitSettings s;
  s.shards = 3;
  const pbrtfilm::SplitReport r = pbrtfilm::SplitDump({path}, Temp("api-shard"), s);
  REQUIRE(r.shards.size() == 3);
  CHECK(r.shards[2] == Temp("api-shard-2.bin"));
  CHECK(r.total == 1010);
  // the total is known (a binary file): shard k holds [ceil(k T / 3), ceil((k+1) T / 3))
  CHECK(r.records == std::vector<uint64_t>{337, 337, 336});
  std::map<std::string, int> seen;  // record -> shard
  std::vector<pbrtfilm::DumpRecord> stream;  // the shards' records, shard after shard
  for (size_t k = 0; k < r.shards.size(); ++k) {
    pbrtfilm::DumpReader in(r.shards[k]);
    CHECK(in.Header().width == 32);
    std::vector<pbrtfilm::DumpRecord> a, b;
    uint64_t n = 0;
    while (in.Next(a, b)) {
      for (const auto* v : {&a, &b})
        for (const pbrtfilm::DumpRecord& rec : *v) {
          CHECK(seen.emplace(Key(rec), int(k)).second);  // in no other shard, nor twice in this one
          ++n;
        }
      stream.insert(stream.end(), a.begin(), a.end());
      stream.insert(stream.end(), b.begin(), b.end());
    }
    CHECK(n == r.records[k]);
  }
  CHECK(seen.size() == 1010);
  for (const auto* v : {&samples, &splats})
    for (const pbrtfilm::DumpRecord& rec : *v) CHECK(seen.count(Key(rec)) == 1);
  // the first 337 records of the dump (its first block's) are shard 0's
  CHECK(seen.at(Key(samples[0])) == 0);
  CHECK(seen.at(Key(samples[336])) == 0);
  CHECK(seen.at(Key(samples[337])) == 1);
  CHECK(seen.at(Key(samples[999])) == 2);
  // the shards read as one stream make the dump's image
  pbrtfilm::ReconstructSettings f;
  f.filter = "gaussian";
  const pbrtfilm::FilmImage whole = pbrtfilm::ReconstructDump({path}, f);
  const pbrtfilm::FilmImage parts = pbrtfilm::ReconstructDump(r.shards, f);
  CHECK(parts.samples == 1000);
  CHECK(parts.splats == 10);
  REQUIRE(parts.rgb.size() == whole.rgb.size());
  CHECK(std::memcmp(parts.rgb.data(), whole.rgb.data(), whole.rgb.size() * 4) == 0);
}

TEST_CASE("API: SplitDump refuses more shards than records and writes nothing", "[api]") {
  const std::string path = WriteDump("split-few.bin", 4, 4, {{1, {{{0.5f, 0.5f}, {1, 1, 1}, 1}, {{1.5f, 0.5f}, {1, 1, 1}, 1}}}});
  pbrtfilm::SplitSettings s;
  s.shards = 3;
  CHECK_THROWS_WITH(pbrtfilm::SplitDump({path}, Temp("few"), s), Catch::Contains("2 records cannot make 3 non-empty shards"));
  CHECK_FALSE(Exists(Temp("few-0.bin")));
  s.shards = 0;
  CHECK_THROWS_AS(pbrtfilm::SplitDump({path}, Temp("none"), s), pbrtfilm::Error);
  // an input among the outputs
  s.shards = 1;
  CHECK_THROWS_AS(pbrtfilm::SplitDump({Temp("self-0.bin")}, Temp("self"), s), pbrtfilm::Error);
}

TEST_CASE("API: CompareImageFiles judges an image against a reference, as pbrtfilm compare", "[api]") {
  const int w = 8, h = 4;
  std::vector<float> ref(size_t(w) * h * 3);
  for (size_t i = 0; i < ref.size(); ++i) ref[i] = float(i % 7) * 0.125f;
  std::vector<float> img = ref;
  img[(size_t(1) * w + 5) * 3 + 2] += 0.01f;  // pixel (5, 1), blue
  WritePfm(Temp("ref.pfm"), w, h, ref);
  WritePfm(Temp("img.pfm"), w, h, img);
  pbrtfilm::CompareSettings pass;
  pass.failThreshold = 0.1;
  const pbrtfilm::ImageComparison p = pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm"), pass);
  CHECK(p.verdict == "pass");
  CHECK(p.pass);
  CHECK(p.exitCode == 0);
  CHECK(p.reasons.empty());
  CHECK(p.comparable);
  CHECK(p.pixels == 32);
  CHECK(p.values == 96);
  CHECK(p.pixelsFailing == 0);
  CHECK(p.maxAbs == Approx(0.01).epsilon(1e-4));
  CHECK(p.maxX == 5);
  CHECK(p.maxY == 1);
  CHECK(p.maxChannel == 2);
  CHECK(p.rmse == Approx(std::sqrt(double(p.maxAbs) * p.maxAbs / 96)).epsilon(1e-6));

  pbrtfilm::CompareSettings fail;
  fail.failThreshold = 0.001;
  const pbrtfilm::ImageComparison f = pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm"), fail);
  CHECK(f.verdict == "fail");
  CHECK_FALSE(f.pass);
  CHECK(f.exitCode == 3);
  CHECK(f.pixelsFailing == 1);
  REQUIRE(f.reasons.size() == 1);
  CHECK(f.json.find("\"schema\": \"pbrtfilm-compare/2\"") != std::string::npos);
  CHECK(f.json.find("\"verdict\": \"fail\"") != std::string::npos);
  // one failing pixel allowed: a pass; a metric limit alone judges alone
  fail.allowFailures = "1";
  CHECK(pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm"), fail).verdict == "pass");
  pbrtfilm::CompareSettings rmse;
  rmse.failRmse = 1e-4;
  CHECK(pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm"), rmse).verdict == "fail");
  rmse.failRmse = 1e-2;
  CHECK(pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm"), rmse).verdict == "pass");
  // the default (no threshold): idiff's 1e-6 fails the changed pixel; the same image passes
  CHECK(pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm")).verdict == "fail");
  CHECK(pbrtfilm::CompareImageFiles(Temp("ref.pfm"), Temp("ref.pfm")).verdict == "pass");

  // what cannot be judged is a verdict, not an exception; a bad threshold is an error naming it
  const pbrtfilm::ImageComparison u = pbrtfilm::CompareImageFiles(Temp("missing.pfm"), Temp("ref.pfm"));
  CHECK(u.verdict == "cannot-judge");
  CHECK(u.exitCode == 4);
  CHECK_FALSE(u.comparable);
  CHECK(std::isnan(u.rmse));
  REQUIRE(u.reasons.size() == 1);
  CHECK(u.reasons[0].find("missing.pfm") != std::string::npos);
  pbrtfilm::CompareSettings bad;
  bad.allowFailures = "lots";
  CHECK_THROWS_WITH(pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm"), bad), Catch::Contains("--allow-failures"));

  // the report is the command line's, byte for byte
  const char* bin = std::getenv("PBRTFILM");
  if (!bin) return;
  fail.allowFailures.clear();
  const pbrtfilm::ImageComparison again = pbrtfilm::CompareImageFiles(Temp("img.pfm"), Temp("ref.pfm"), fail);
  CHECK(Run(std::string(bin) + " compare " + Temp("img.pfm") + " " + Temp("ref.pfm") +
            " --fail-threshold 0.001 --json 2>/dev/null") == again.json);
}
