// libFuzzer targets for the dump readers (fuzz_binary, fuzz_json: this file
// built with and without PBRTFILM_FUZZ_JSON) and, for small films, the whole
// accumulation pipeline behind them. Every input must either be read or be refused
// with an InputError; anything else (a crash, a sanitizer report, another
// exception type, a hang) is a finding.
//   build: CXX=clang++ cmake -B build-fuzz -DPBRTFILM_FUZZ=ON && cmake --build build-fuzz
//   run:   scripts/fuzz.sh [seconds]
#include <cstdint>
#include <cstring>

#include "image/develop.h"
#include "base/errors.h"
#include "film/film.h"
#include "dump/sample_reader.h"
#include "film/tile_scheduler.h"

using namespace pbrtfilm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    ReaderOptions ro;
    ro.chunkRecords = 7;  // many chunk boundaries
    ro.allowTruncated = size > 0 && (data[size - 1] & 1);
#if defined(PBRTFILM_FUZZ_JSON)
    auto src = OpenJsonDump(ByteInput::FromMemory("fuzz.json", data, size), ro);
#else
    // gzip and zstd streams go through OpenDump's detection (the stream
    // decoders); everything else straight to the binary reader (kind-3
    // compressed record blocks included).
    const bool stream = size >= 2 && ((data[0] == 0x1f && data[1] == 0x8b) ||
                                      (size >= 4 && data[0] == 0x28 && data[1] == 0xb5 && data[2] == 0x2f && data[3] == 0xfd));
    auto src = stream ? OpenDump(ByteInput::FromMemory("fuzz.bin.z", data, size), ro)
                      : OpenBinaryDump(ByteInput::FromMemory("fuzz.bin", data, size), ro);
#endif
    const Header& h = src->GetHeader();
    const bool small = int64_t(h.fullResolution.x) * h.fullResolution.y <= 4096;
    FilmSettings fs;
    fs.header = h;
    fs.crop = h.cropWindow;
    fs.filter = DefaultFilterParams(size % 2 ? FilterKind::Mitchell : FilterKind::Gaussian);
    fs.lobes = size % 3 ? LobePolicy::Pbrt : LobePolicy::Positive;
    std::unique_ptr<Film> film;
    std::unique_ptr<TileScheduler> sched;
    if (small) {
      film = std::make_unique<Film>(fs);
      sched = std::make_unique<TileScheduler>(*film, 1);
    }
    SampleChunk c;
    uint64_t n = 0;
    while (src->Next(c)) {
      c.firstSample = n;
      n += c.samples.size();
      if (sched) sched->AddChunk(c);
    }
    if (film) Develop(*film, {});
  } catch (const InputError&) {
  } catch (const UsageError&) {
  }
  return 0;
}
