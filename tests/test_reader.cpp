#include <catch2/catch.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <functional>
#include <mutex>
#include <thread>

#include "base/errors.h"
#include "dump/sample_reader.h"
#include "test_util.h"

using namespace pbrtfilm;
using namespace pbrtfilm::test;

namespace {

Header H(int w = 64, int h = 48) {
  Header hd;
  hd.fullResolution = {w, h};
  return hd;
}

std::vector<Record> ReadAll(const std::string& path, size_t chunk, std::vector<Record>* splats = nullptr,
                            bool allowTruncated = false, ReadStats* stats = nullptr) {
  ReaderOptions o;
  o.chunkRecords = chunk;
  o.allowTruncated = allowTruncated;
  auto src = OpenDump(path, o);
  std::vector<Record> out;
  SampleChunk c;
  while (src->Next(c)) {
    REQUIRE(c.Size() <= chunk);
    out.insert(out.end(), c.samples.begin(), c.samples.end());
    if (splats) splats->insert(splats->end(), c.splats.begin(), c.splats.end());
  }
  if (stats) *stats = src->Stats();
  return out;
}

bool Same(const std::vector<Record>& a, const std::vector<Record>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Record)) == 0);
}

// The error message of opening and reading `bytes` as a dump.
std::string ErrorOf(const std::string& name, const std::string& bytes) {
  const std::string p = TempPath(name);
  WriteFile(p, bytes);
  try {
    ReadAll(p, 100);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("binary dumps round-trip in any chunk size", "[reader]") {
  Header h = H();
  h.cropWindow = {0.25f, 0.75f, 0.f, 0.5f};
  h.color = ColorSpace::XYZ;
  auto s = RandomSamples({{0, 0}, {64, 48}}, 2500, 1);
  auto sp = RandomSamples({{0, 0}, {64, 48}}, 300, 2);
  const std::string p = TempPath("rt.bin");
  WriteFile(p, BinaryDump(h, s, sp, 333));
  for (size_t chunk : {size_t(1), size_t(100), size_t(4096)}) {
    std::vector<Record> splats;
    CHECK(Same(ReadAll(p, chunk, &splats), s));
    CHECK(Same(splats, sp));
  }
  auto src = OpenDump(p, {});
  CHECK(src->GetHeader().color == ColorSpace::XYZ);
  CHECK(src->GetHeader().cropWindow[0] == 0.25f);
  CHECK(src->GetHeader().fullResolution.y == 48);
}

TEST_CASE("a grown header is skipped (header_bytes > 48)", "[reader]") {
  auto s = RandomSamples({{0, 0}, {64, 48}}, 10, 1);
  std::string bytes = BinaryHeader(H(), 64) + BinaryBlock(1, s);
  const std::string p = TempPath("grown.bin");
  WriteFile(p, bytes);
  CHECK(Same(ReadAll(p, 100), s));
}

TEST_CASE("JSON and binary encodings read the same records", "[reader][json]") {
  Header h = H(33, 20);
  h.cropWindow = {0.1f, 0.9f, 0.2f, 1.f};
  auto s = RandomSamples({{-2, -2}, {35, 22}}, 700, 5);
  auto sp = RandomSamples({{0, 0}, {33, 20}}, 50, 6);
  WriteFile(TempPath("same.bin"), BinaryDump(h, s, sp));
  WriteFile(TempPath("same.json"), JsonDump(h, s, sp));
  std::vector<Record> spb, spj;
  auto a = ReadAll(TempPath("same.bin"), 64, &spb);
  auto b = ReadAll(TempPath("same.json"), 64, &spj);
  CHECK(Same(a, b));
  CHECK(Same(spb, spj));
  auto src = OpenDump(TempPath("same.json"), {});
  CHECK(src->GetHeader().cropWindow[2] == 0.2f);
}

TEST_CASE("JSON defaults: crop, colour, weight, splats optional", "[reader][json]") {
  WriteFile(TempPath("min.json"),
            R"({"format":"pbrt-samples","version":1,"resolution":[4,3],"samples":[{"pFilm":[1.5,2],"L":[1,2,3]}]})");
  auto src = OpenDump(TempPath("min.json"), {});
  CHECK(src->GetHeader().cropWindow[1] == 1.f);
  CHECK(src->GetHeader().color == ColorSpace::RGB);
  auto r = ReadAll(TempPath("min.json"), 10);
  REQUIRE(r.size() == 1);
  CHECK(r[0].weight == 1.f);
  CHECK(r[0].L[2] == 3.f);
}

TEST_CASE("JSON header keys must come before samples/splats", "[reader][json][errors]") {
  const std::string rec = R"({"pFilm":[1.5,2],"L":[1,2,3]})";
  // Records before a required key: refused where the records start.
  CHECK(ErrorOf("late.json", R"({"samples":[)" + rec + R"(],"format":"pbrt-samples","version":1,"resolution":[4,3]})") ==
        TempPath("late.json") +
            ": samples: records before the header key(s) format, version, resolution: header keys must come "
            "before samples/splats");
  CHECK(ErrorOf("late2.json", R"({"format":"pbrt-samples","version":1,"splats":[],"resolution":[4,3]})") ==
        TempPath("late2.json") +
            ": splats: records before the header key(s) resolution: header keys must come before samples/splats");
  // An optional key after the records: refused naming it, even after an empty array.
  const std::string head = R"({"format":"pbrt-samples","version":1,"resolution":[4,3],)";
  CHECK(ErrorOf("late3.json", head + R"("samples":[)" + rec + R"(],"color":"xyz"})") ==
        TempPath("late3.json") + ": color: header key after the records: header keys must come before samples/splats");
  CHECK(ErrorOf("late4.json", head + R"("samples":[],"crop_window":[0,1,0,1]})") ==
        TempPath("late4.json") +
            ": crop_window: header key after the records: header keys must come before samples/splats");
  // Before the records, the header keys may come in any order.
  WriteFile(TempPath("order.json"),
            R"({"color":"xyz","resolution":[4,3],"version":1,"format":"pbrt-samples","samples":[)" + rec + "]}");
  auto src = OpenDump(TempPath("order.json"), {});
  CHECK(src->GetHeader().color == ColorSpace::XYZ);
  CHECK(ReadAll(TempPath("order.json"), 10).size() == 1);
}

TEST_CASE("bad binary dumps are refused naming the file and offset", "[reader][errors]") {
  const std::string ok = BinaryHeader(H());
  auto s = RandomSamples({{0, 0}, {64, 48}}, 4, 1);
  auto with = [&](size_t off, uint32_t v) {
    std::string b = ok;
    std::memcpy(&b[off], &v, 4);
    return b;
  };
  auto withF = [&](size_t off, float v) {
    std::string b = ok;
    std::memcpy(&b[off], &v, 4);
    return b;
  };
  CHECK_THAT(ErrorOf("empty.bin", ""), Catch::Contains("empty.bin:0: empty file"));
  CHECK_THAT(ErrorOf("magic.bin", "PBRTSMQ" + ok.substr(7)), Catch::Contains("magic.bin:0: wrong magic"));
  CHECK_THAT(ErrorOf("short.bin", ok.substr(0, 20)), Catch::Contains("short.bin:20: header cut off"));
  CHECK_THAT(ErrorOf("ver.bin", with(8, 3)), Catch::Contains("ver.bin:8: unknown version 3, expected 1 or 2"));
  CHECK_THAT(ErrorOf("hb.bin", with(12, 40)), Catch::Contains("hb.bin:12: header_bytes 40"));
  CHECK_THAT(ErrorOf("hb2.bin", with(12, 4000)), Catch::Contains("hb2.bin:12: header_bytes 4000 runs past"));
  CHECK_THAT(ErrorOf("res0.bin", with(16, 0)), Catch::Contains("res0.bin:16: resolution 0 x 48"));
  CHECK_THAT(ErrorOf("resneg.bin", with(20, uint32_t(-5))), Catch::Contains("resneg.bin:16: resolution 64 x -5"));
  {
    std::string b = with(16, 1000000000);
    std::memcpy(&b[20], &b[16], 4);
    CHECK_THAT(ErrorOf("absurd.bin", b), Catch::Contains("absurd.bin:16: resolution 1000000000 x 1000000000 is absurd") &&
                                             Catch::Contains("EiB"));
  }
  CHECK_THAT(ErrorOf("crop1.bin", withF(28, 1.5f)), Catch::Contains("crop1.bin:24: crop window") && Catch::Contains("outside [0, 1]"));
  std::string inv = withF(24, 0.9f);
  std::memcpy(&inv[28], &ok[24], 4);  // x_max = 0 < x_min
  CHECK_THAT(ErrorOf("crop2.bin", inv), Catch::Contains("crop2.bin:24:") && Catch::Contains("inverted or empty"));
  CHECK_THAT(ErrorOf("crop3.bin", withF(24, NAN)), Catch::Contains("crop3.bin:24:"));
  {
    std::string b = withF(24, 0.501f);
    float v = 0.51f;  // 64 * x: ceil(32.06) == ceil(32.64)
    std::memcpy(&b[28], &v, 4);
    CHECK_THAT(ErrorOf("crop4.bin", b), Catch::Contains("covers no pixel"));
  }
  CHECK_THAT(ErrorOf("color.bin", with(40, 7)), Catch::Contains("color.bin:40: unknown colour code 7"));
  {
    std::string b = ok + BinaryBlock(1, s);
    std::string blk = BinaryBlock(1, s);
    uint32_t k = 7;
    std::memcpy(&blk[0], &k, 4);
    b += blk;
    const size_t at = ok.size() + 8 + 4 * 24;
    CHECK_THAT(ErrorOf("kind.bin", b),
               Catch::Contains("kind.bin:" + std::to_string(at) + ": block 2: unknown kind 7"));
  }
  {
    std::string b = ok + BinaryBlock(1, s);
    b.resize(b.size() - 10);
    CHECK_THAT(ErrorOf("trunc.bin", b), Catch::Contains("trunc.bin:48: block 1: count 4 needs 96 bytes but only 86 remain"));
  }
  CHECK_THAT(ErrorOf("trail.bin", ok + BinaryBlock(1, s) + "xyz"),
             Catch::Contains("trail.bin:" + std::to_string(48 + 8 + 96) + ": trailing garbage: 3 bytes"));
}

TEST_CASE("reader: --allow-truncated keeps the complete records and counts the lost ones", "[reader][errors]") {
  auto s = RandomSamples({{0, 0}, {64, 48}}, 10, 1);
  std::string b = BinaryHeader(H()) + BinaryBlock(1, s);
  b.resize(b.size() - 30);  // cuts record 8 (and all of record 9)
  WriteFile(TempPath("cut.bin"), b);
  ReadStats st;
  auto got = ReadAll(TempPath("cut.bin"), 3, nullptr, true, &st);
  CHECK(got.size() == 8);
  CHECK(Same(got, std::vector<Record>(s.begin(), s.begin() + 8)));
  CHECK(st.truncatedRecordsLost == 2);
  REQUIRE(st.warnings.size() == 1);
  CHECK_THAT(st.warnings[0], Catch::Contains("2 records lost"));
}

TEST_CASE("bad JSON dumps are refused naming the JSON path or offset", "[reader][json][errors]") {
  const std::string head = R"({"format":"pbrt-samples","version":1,"resolution":[4,3],)";
  auto err = [&](const char* name, const std::string& body) { return ErrorOf(name, body); };
  CHECK_THAT(err("m.json", head + R"("samples":[{"pFilm":[1,2],"L":[1,2,3]},)"), Catch::Contains("m.json:") && Catch::Contains("malformed JSON"));
  CHECK_THAT(err("t.json", head + R"("samples":[{"pFilm":[1,2],"L":"red"}]})"),
             Catch::Contains("t.json: samples[0].L: expected an array of numbers, found string"));
  CHECK_THAT(err("n.json", head + R"("samples":[{"pFilm":[1,2],"L":[1,2,3]},{"pFilm":[1,2,3],"L":[1,2,3]}]})"),
             Catch::Contains("n.json: samples[1].pFilm: expected 2 numbers, found 3"));
  CHECK_THAT(err("k.json", head + R"("samples":[{"pFilm":[1,2]}]})"), Catch::Contains("k.json: samples[0]: missing key L"));
  CHECK_THAT(err("x.json", head + R"("samples":[],"extra":1})"), Catch::Contains("x.json: extra: unknown key"));
  CHECK_THAT(err("y.json", head + R"("samples":[{"pFilm":[1,2],"L":[1,2,3],"w":1}]})"),
             Catch::Contains("y.json: samples[0].w: unknown key"));
  CHECK_THAT(err("f.json", R"({"format":"pbrt","version":1,"resolution":[4,3]})"), Catch::Contains("f.json: format: expected \"pbrt-samples\""));
  CHECK_THAT(err("v.json", R"({"format":"pbrt-samples","version":3,"resolution":[4,3]})"), Catch::Contains("v.json: version: unknown version 3, expected 1 or 2"));
  CHECK_THAT(err("r.json", R"({"format":"pbrt-samples","version":1,"resolution":[4.5,3]})"), Catch::Contains("r.json: resolution: expected an array of 2 integers"));
  CHECK_THAT(err("r2.json", R"({"format":"pbrt-samples","version":1})"), Catch::Contains("r2.json: (top level): missing key \"resolution\""));
  CHECK_THAT(err("c.json", head + R"("color":"srgb"})"), Catch::Contains("c.json: color: unknown colour \"srgb\""));
  CHECK_THAT(err("cw.json", head + R"("crop_window":[0,1,1,0]})"), Catch::Contains("cw.json: crop_window: crop window"));
  CHECK_THAT(err("a.json", "[1,2]"), Catch::Contains("a.json:"));
  CHECK_THAT(err("d.json", head + R"("samples":[],"samples":[]})"), Catch::Contains("d.json: samples: duplicate key"));
}

TEST_CASE("missing files and directories are input errors", "[reader][errors]") {
  CHECK_THROWS_WITH(OpenDump("/nonexistent/x.bin", {}), Catch::Contains("/nonexistent/x.bin: cannot open"));
  CHECK_THROWS_WITH(OpenDump("/tmp", {}), Catch::Contains("/tmp: is a directory"));
}

TEST_CASE("several inputs are one stream, and their headers must agree", "[reader]") {
  auto s1 = RandomSamples({{0, 0}, {64, 48}}, 20, 1), s2 = RandomSamples({{0, 0}, {64, 48}}, 30, 2);
  WriteFile(TempPath("p1.bin"), BinaryDump(H(), s1));
  WriteFile(TempPath("p2.json"), JsonDump(H(), s2));
  WriteFile(TempPath("p3.bin"), BinaryDump(H(65, 48), s2));
  auto src = OpenDumps({TempPath("p1.bin"), TempPath("p2.json")}, {});
  std::vector<Record> all;
  SampleChunk c;
  while (src->Next(c)) all.insert(all.end(), c.samples.begin(), c.samples.end());
  std::vector<Record> want = s1;
  want.insert(want.end(), s2.begin(), s2.end());
  CHECK(Same(all, want));
  CHECK_THROWS_WITH(OpenDumps({TempPath("p1.bin"), TempPath("p3.bin")}, {}),
                    Catch::Contains("p3.bin: header does not agree with the first input: resolution 65 x 48"));
}

namespace {

// A JSON dump with only the required header keys (no crop_window, no color).
std::string MinimalJson(const std::vector<Record>& samples) {
  std::string o = "{\"format\": \"pbrt-samples\", \"version\": 1, \"resolution\": [64, 48],\n \"samples\": [";
  for (size_t i = 0; i < samples.size(); ++i) {
    const Record& r = samples[i];
    o += (i ? ",\n" : "");
    o += "{\"pFilm\": [" + Num(r.px) + ", " + Num(r.py) + "], \"L\": [" + Num(r.L[0]) + ", " + Num(r.L[1]) + ", " +
         Num(r.L[2]) + "], \"weight\": " + Num(r.weight) + "}";
  }
  return o + "]}\n";
}

void WriteAllTo(int fd, const char* p, size_t n) {
  while (n > 0) {
    ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return;  // the reader went away (a failed test)
    p += w;
    n -= size_t(w);
  }
}

}  // namespace

TEST_CASE("a JSON dump without crop_window and color streams: header and chunks before the end", "[reader][json]") {
  const size_t N = 200000, chunk = 1000;
  const auto s = RandomSamples({{0, 0}, {64, 48}}, N, 11);
  const std::string doc = MinimalJson(s);

  SECTION("from a file: the parser stays a few chunks ahead of the consumer") {
    WriteFile(TempPath("stream.json"), doc);
    ReaderOptions o;
    o.chunkRecords = chunk;
    auto src = OpenDump(TempPath("stream.json"), o);
    CHECK(src->GetHeader().cropWindow[1] == 1.f);
    CHECK(src->GetHeader().color == ColorSpace::RGB);
    SampleChunk c;
    REQUIRE(src->Next(c));
    CHECK(c.Size() == chunk);
    // The queue holds two chunks and the parser fills a third: nowhere near
    // the end (which the old reader reached before it knew the header).
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    CHECK(src->Stats().bytes < doc.size() / 20);
    size_t chunks = 1;
    std::vector<Record> all(c.samples.begin(), c.samples.end());
    while (src->Next(c)) {
      REQUIRE(c.Size() <= chunk);
      ++chunks;
      all.insert(all.end(), c.samples.begin(), c.samples.end());
    }
    CHECK(chunks == N / chunk);
    CHECK(Same(all, s));
  }

  SECTION("from a pipe: the first chunk arrives while the writer still holds the rest") {
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    struct sigaction ignore {}, old {};
    ignore.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &ignore, &old);
    std::mutex m;
    std::condition_variable cv;
    bool gotFirst = false, restSent = false;
    const size_t firstPart = doc.size() / 10;
    std::thread writer([&] {
      WriteAllTo(fds[1], doc.data(), firstPart);
      {
        std::unique_lock<std::mutex> lk(m);
        // bounded, for a reader that waits for the end of input
        cv.wait_for(lk, std::chrono::seconds(10), [&] { return gotFirst; });
        restSent = true;
      }
      WriteAllTo(fds[1], doc.data() + firstPart, doc.size() - firstPart);
      ::close(fds[1]);
    });
    struct Cleanup {  // also after a failed REQUIRE: unblock and join the writer
      std::function<void()> f;
      ~Cleanup() { f(); }
    } cleanup{[&] {
      {
        std::lock_guard<std::mutex> lk(m);
        gotFirst = true;
      }
      cv.notify_all();
      ::close(fds[0]);
      writer.join();
      sigaction(SIGPIPE, &old, nullptr);
    }};
    std::vector<Record> all;
    size_t chunks = 0;
    {
      ReaderOptions o;
      o.chunkRecords = chunk;
      auto src = OpenDump("/dev/fd/" + std::to_string(fds[0]), o);
      SampleChunk c;
      REQUIRE(src->Next(c));
      bool early;
      {
        std::lock_guard<std::mutex> lk(m);
        early = !restSent;
        gotFirst = true;
      }
      cv.notify_all();
      CHECK(early);
      CHECK(c.Size() == chunk);
      do {
        REQUIRE(c.Size() <= chunk);
        ++chunks;
        all.insert(all.end(), c.samples.begin(), c.samples.end());
      } while (src->Next(c));
    }
    CHECK(chunks == N / chunk);
    CHECK(Same(all, s));
  }
}

TEST_CASE("JSON: a byte order mark and blanks before the document are fine", "[reader][json]") {
  const std::string body =
      R"({"format":"pbrt-samples","version":1,"resolution":[4,3],"color":"xyz","samples":[{"pFilm":[1.5,2],"L":[1,2,3]}]})";
  for (const std::string& lead : {std::string("\xEF\xBB\xBF"), std::string(" \t\r\n\n  "),
                                  std::string("\xEF\xBB\xBF\n  "), std::string(5000, ' ')}) {
    WriteFile(TempPath("bom.json"), lead + body + " \n\t\r\n");
    auto src = OpenDump(TempPath("bom.json"), {});
    CHECK(src->GetHeader().color == ColorSpace::XYZ);
    auto r = ReadAll(TempPath("bom.json"), 10);
    REQUIRE(r.size() == 1);
    CHECK(r[0].L[2] == 3.f);
  }
  // Offsets still count the mark: the error is at the byte that is wrong.
  CHECK_THAT(ErrorOf("bomerr.json", "\xEF\xBB\xBF{\"format\":x}"),
             Catch::StartsWith(TempPath("bomerr.json") + ":13: malformed JSON"));
}

TEST_CASE("JSON: anything after the document is an error at its offset", "[reader][json][errors]") {
  const std::string doc =
      R"({"format":"pbrt-samples","version":1,"resolution":[4,3],"samples":[{"pFilm":[1.5,2],"L":[1,2,3]}]})";
  auto msg = [](const std::string& name, size_t off) {
    return TempPath(name) + ":" + std::to_string(off) + ": trailing data after the JSON document";
  };
  CHECK(ErrorOf("nul.json", doc + std::string(1, '\0')) == msg("nul.json", doc.size()));
  CHECK(ErrorOf("nul2.json", doc + "\n" + std::string(1, '\0') + "more") == msg("nul2.json", doc.size() + 1));
  CHECK(ErrorOf("two.json", doc + "\n" + doc) == msg("two.json", doc.size() + 1));
  CHECK(ErrorOf("junk.json", doc + "  x") == msg("junk.json", doc.size() + 2));
  // Far behind the document, in a later read of the input.
  CHECK(ErrorOf("far.json", doc + std::string(3 << 20, ' ') + "}") == msg("far.json", doc.size() + (3 << 20)));
  CHECK(ErrorOf("ok.json", doc + " \n\r\t\n") == "no error");
}

TEST_CASE("JSON: a string or number longer than 1 MiB is refused at its start", "[reader][json][errors]") {
  const std::string head = R"({"format":"pbrt-samples","version":1,"resolution":[4,3],)";
  const std::string big(2 << 20, 'k');
  auto msg = [](const std::string& name, size_t off, const char* what) {
    return TempPath(name) + ":" + std::to_string(off) + ": " + what + " longer than 1 MiB";
  };
  CHECK(ErrorOf("bigkey.json", head + "\"" + big + "\":1}") == msg("bigkey.json", head.size(), "string"));
  CHECK(ErrorOf("bigstr.json", R"({"format":")" + big + "\"}") == msg("bigstr.json", 10, "string"));
  // Escapes are part of the string; an escaped quote does not end it.
  std::string esc;
  for (size_t i = 0; i < (1 << 19) + 10; ++i) esc += "\\\"";
  CHECK(ErrorOf("bigesc.json", R"({"color":")" + esc + "\"}") == msg("bigesc.json", 9, "string"));
  // Number tokens: the digits run on over several reads of the input.
  CHECK(ErrorOf("bignum.json", R"({"version":)" + std::string(3 << 20, '1') + "}") == msg("bignum.json", 11, "number"));
  const std::string crop = head + R"("crop_window":[0,)";
  CHECK(ErrorOf("bignum2.json", crop + "0." + std::string(2 << 20, '5') + "]}") ==
        msg("bignum2.json", crop.size(), "number"));
  // 1 MiB exactly is allowed (and then refused for what it is, in one short line).
  const std::string e = ErrorOf("mib.json", R"({"format":")" + std::string(1 << 20, 'k') + "\"}");
  CHECK_THAT(e, Catch::StartsWith(TempPath("mib.json") + ": format: expected \"pbrt-samples\", found \"kkkk"));
  CHECK(e.size() < 300);
  CHECK(e.find('\n') == std::string::npos);
  // Long runs of blanks between tokens are no token.
  WriteFile(TempPath("blanks.json"), head + R"("color": "rgb", "samples": [)" + std::string(3 << 20, ' ') + "]}");
  CHECK(ReadAll(TempPath("blanks.json"), 10).empty());
}

TEST_CASE("JSON: messages quoting the input stay on one short line", "[reader][json][errors]") {
  const std::string head = R"({"format":"pbrt-samples","version":1,"resolution":[4,3],)";
  const std::string e1 = ErrorOf("nl.json", head + R"("color":"a\nb\u0000c"})");
  CHECK(e1 == TempPath("nl.json") + ": color: unknown colour \"a\\x0ab\\x00c\", expected \"rgb\" or \"xyz\"");
  const std::string e2 = ErrorOf("key.json", "{\"" + std::string(5000, 'q') + "\\n\":1}");
  CHECK_THAT(e2, Catch::StartsWith(TempPath("key.json") + ": qqqq") && Catch::Contains("...: unknown key"));
  CHECK(e2.size() < 300);
  const std::string e3 = ErrorOf("ctl.json", head + "\"color\":\"" + std::string(100000, 'z') + "\n\"}");
  CHECK_THAT(e3, Catch::Contains("ctl.json:") && Catch::Contains("malformed JSON"));
  CHECK(e3.size() < 400);
  CHECK(e3.find('\n') == std::string::npos);
}

TEST_CASE("compressed input is recognised and named", "[reader][errors]") {
  // gzip and zstd are decoded (tests/test_compress.cpp): these are cut off.
  CHECK(ErrorOf("d.bin.gz", std::string("\x1f\x8b\x08\x00", 4)) ==
        TempPath("d.bin.gz") + ":0 (compressed 4): gzip: the input ends inside a compressed frame (truncated "
                               "compressed stream)");
  CHECK_THAT(ErrorOf("d.bin.zst", std::string("\x28\xb5\x2f\xfd\x04\x58", 6) + std::string(40, 'x')),
             Catch::StartsWith(TempPath("d.bin.zst") + ":0 (compressed ") && Catch::Contains("): zstd: "));
  CHECK(ErrorOf("d.bin.xz", std::string("\xfd" "7zXZ\0\0\x04", 8) + std::string(40, 'x')) ==
        TempPath("d.bin.xz") + ":0: compressed input (xz): decompress with xzcat and read from -");
  CHECK(ErrorOf("d.bin.bz2", "BZh91AY&SY" + std::string(40, 'x')) ==
        TempPath("d.bin.bz2") + ":0: compressed input (bzip2): decompress with bzcat and read from -");
  // A short prefix of a magic is just not a dump.
  CHECK_THAT(ErrorOf("gz1.bin", "\x1f"), Catch::Contains("gz1.bin:0: wrong magic"));
  CHECK_THAT(ErrorOf("zs.bin", std::string("\x28\xb5\x2f", 3)), Catch::Contains("zs.bin:0: wrong magic"));
  CHECK_THAT(ErrorOf("bz.bin", "BZhx"), Catch::Contains("bz.bin:0: wrong magic"));
  // From memory (stdin and pipes take the same path through ByteInput).
  const std::string gz = std::string("\x1f\x8b", 2) + "rest";
  CHECK_THROWS_WITH(OpenDump(ByteInput::FromMemory("mem", gz.data(), gz.size()), {}),
                    Catch::StartsWith("mem:0 (compressed ") && Catch::Contains("): gzip: "));
}

TEST_CASE("a pipe is judged on its first bytes while the writer holds it open", "[reader][errors]") {
  // The writer end stays open: the reader must not wait for more bytes (or
  // for the end of input) once the bytes that arrived settle it.
  struct Case {
    std::string bytes, error;
  };
  const std::vector<Case> cases = {
      {"GARBAGE!", ":0: wrong magic"},
      {"GA", ":0: wrong magic"},
      {"PBRX", ":0: wrong magic"},
      // "GARBAGE!", gzip and zstd: decoded as they arrive
      {std::string("\x1f\x8b\x08\x00\x00\x00\x00\x00\x02\x03\x73\x77\x0c\x72\x72\x74\x77\x55\x04\x00\x86\xc7\x69"
                   "\x50\x08\x00\x00\x00",
                   28),
       ":0: wrong magic"},
      {std::string("\x28\xb5\x2f\xfd\x04\x58\x41\x00\x00\x47\x41\x52\x42\x41\x47\x45\x21\x15\x1e\x93\x5d", 21),
       ":0: wrong magic"},
      {"  \n{x", ":4: malformed JSON"},
      {R"({"format":"pbrt-samples","version":1,"resolution":[4,3],"samples":[{"pFilm":[1,1],"L":[1,2]})",
       ": samples[0].L: expected 3 numbers, found 2"},
  };
  for (const Case& c : cases) {
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    WriteAllTo(fds[1], c.bytes.data(), c.bytes.size());
    std::string err = "no error";
    std::atomic<bool> done{false};
    // A regression blocks in read(): a watchdog closes the writer end after
    // 20 s, so the test fails (too slow) instead of hanging.
    std::thread watchdog([&] {
      for (int i = 0; i < 2000 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (!done) {
        ::close(fds[1]);
        fds[1] = -1;
      }
    });
    const auto t0 = std::chrono::steady_clock::now();
    try {
      auto src = OpenDump("/dev/fd/" + std::to_string(fds[0]), {});
      SampleChunk chunk;
      while (src->Next(chunk)) {
      }
    } catch (const InputError& e) {
      err = e.what();
    }
    done = true;
    watchdog.join();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK_THAT(err, Catch::Contains(c.error));
    CHECK(secs < 10);
    if (fds[1] >= 0) ::close(fds[1]);
    ::close(fds[0]);
  }
}
