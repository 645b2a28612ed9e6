// pbrtfilm's public API, part 1: writing and reading sample dumps
// (docs/SAMPLE_FORMAT.md: binary version 1, and version 2 when the dump
// carries the film's settings) from a renderer.
//
//   pbrtfilm::DumpOptions o;
//   o.width = 640; o.height = 480;
//   pbrtfilm::DumpWriter w("frame.bin", o);      // throws pbrtfilm::Error
//   // on each worker thread:
//   pbrtfilm::DumpWriter::Buffer b = w.NewBuffer();
//   b.AddSample(x, y, r, g, b, weight);           // no lock, no syscall
//   b.Flush();                                    // one block, appended under the writer's lock
//   // when every buffer is flushed or destroyed:
//   w.Close();                                    // throws if any byte could not be written
//
// The file appears under its name only when Close succeeds (it is written to
// a temporary file beside it and renamed); a writer destroyed without Close,
// or one whose write failed, leaves no file and never replaces an old one.
#pragma once
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pbrtfilm/version.h"

#if defined(PBRTFILM_BUILDING_LIBRARY)
#define PBRTFILM_API __attribute__((visibility("default")))
#else
#define PBRTFILM_API
#endif

namespace pbrtfilm {

// Every failure of the public API: the message names the file and, for bad
// data, the byte offset or JSON path ("dump.bin:1048: block 3: unknown kind 7").
class PBRTFILM_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class DumpColor : uint32_t { RGB = 0, XYZ = 1 };  // linear sRGB primaries, or CIE XYZ

// The film settings a dump records, so that pbrtfilm reconstructs it with
// the render's own filter and scales without being told (the settings record
// of format version 2, docs/SAMPLE_FORMAT.md). A record is written when
// `renderer` is set; every other field is optional (NaN, 0 or "" = not
// recorded). Filter parameters take the renderer's names: pbrt-v3's
// (xwidth, ywidth, alpha, B, C, tau), or pbrt-v4's (xradius, yradius, sigma,
// B, C, tau) when `renderer` starts with "pbrt-v4".
struct DumpSettings {
  std::string renderer, rendererVersion;                          // "pbrt-v3", "3.0.0 13d871f"
  std::string filter;                                             // "gaussian"; "" = not recorded
  std::vector<std::pair<std::string, double>> filterParameters;   // {"xwidth", 2}, {"alpha", 2}
  double splatScale = NAN;                                        // what the film's WriteImage scales splats by
  std::string splatScaleFrom;                                     // how: "1 / 16 samples per pixel (bdpt)"
  double scale = NAN;                                             // the film's "scale"
  double maxSampleLuminance = NAN;                                // INFINITY: no clamp
  long long samplesPerPixel = 0;
  std::string sampler, integrator, sceneFile;
};

// The dump header: the film's full resolution, crop window and colour space.
struct DumpOptions {
  int width = 0, height = 0;                           // pbrt xresolution, yresolution (1 .. 2^20)
  std::array<float, 4> cropWindow = {0.f, 1.f, 0.f, 1.f};  // x_min, x_max, y_min, y_max in [0, 1]
  DumpColor color = DumpColor::RGB;
  bool fsync = false;  // Close fsyncs the file and its folder (durable across a power loss)
  DumpSettings settings;  // recorded when settings.renderer is set (DumpWriter::SetSettings: later)
  // 1 .. 19: every block is written compressed at this zstd level (format
  // version 2, kind 3: lossless, 2-4x smaller, made on the flushing thread;
  // docs/SAMPLE_FORMAT.md); 0: plain blocks.
  int compress = 0;
};

// One record, the 24 bytes of the binary format: a camera sample (pFilm, L,
// weight: pbrt's FilmTile::AddSample) or a splat (weight 1: Film::AddSplat).
struct DumpRecord {
  float pFilm[2];
  float L[3];
  float weight;
};
static_assert(sizeof(DumpRecord) == 24, "DumpRecord is the 24-byte record of the format");

class PBRTFILM_API DumpWriter {
  struct Impl;  // the writer's state, shared with its buffers

 public:
  // Creates the temporary file now, so an unwritable place fails before the render.
  DumpWriter(const std::string& path, const DumpOptions& options);
  ~DumpWriter();  // without Close: removes the temporary file
  DumpWriter(const DumpWriter&) = delete;
  DumpWriter& operator=(const DumpWriter&) = delete;

  // A per-thread buffer. Add* only append to memory; Flush writes the camera
  // samples as one block and then the splats as one block, under the writer's
  // lock, so the file's block order is the order of the flushes (a renderer
  // that flushes each tile's buffer when it merges the tile gets one block
  // per tile in merge order, as pbrt-v3's recordings have). A buffer flushes
  // itself when it holds `capacity` records and when it is destroyed. One
  // buffer is used by one thread at a time. No misuse loses records
  // silently: Close throws (and closes nothing) while a buffer still holds
  // records; adding to a buffer of a closed writer, or to a moved-from
  // buffer, throws; a buffer that outlives its writer shares its state (no
  // dangling pointer) and its records go where the writer's went (a writer
  // destroyed without Close writes no file).
  class PBRTFILM_API Buffer {
   public:
    Buffer(Buffer&&) noexcept;
    Buffer& operator=(Buffer&&) noexcept;
    ~Buffer();  // flushes; a write error is kept for Close
    void AddSample(float x, float y, float r, float g, float b, float weight) {
      if (samples_.empty() && splats_.empty()) Hold();
      samples_.push_back(DumpRecord{{x, y}, {r, g, b}, weight});
      if (samples_.size() + splats_.size() >= capacity_) Flush();
    }
    void AddSplat(float x, float y, float r, float g, float b) {
      if (samples_.empty() && splats_.empty()) Hold();
      splats_.push_back(DumpRecord{{x, y}, {r, g, b}, 1.f});
      if (samples_.size() + splats_.size() >= capacity_) Flush();
    }
    void Flush();  // throws Error when the writer has failed
    size_t Size() const { return samples_.size() + splats_.size(); }

   private:
    friend class DumpWriter;
    Buffer(std::shared_ptr<Impl> w, size_t capacity);
    // The buffer starts to hold records: counted by the writer, so that Close
    // cannot succeed while they are here. Throws on a closed writer or a
    // moved-from buffer.
    void Hold();
    std::shared_ptr<Impl> impl_;
    bool held_ = false;
    size_t capacity_;
    std::vector<DumpRecord> samples_, splats_;
  };
  Buffer NewBuffer(size_t capacity = 1 << 16);
  // Records the film's settings when they are known only after the writer
  // was made (pbrt-v3 creates its sampler after its film): allowed until the
  // first block is written, since the record is the dump's first block.
  // Throws Error after that, or when a setting is invalid.
  void SetSettings(const DumpSettings& settings);

  // Thread-safe: one block of records (kind 1 samples, 2 splats), appended now.
  void WriteSamples(const DumpRecord* records, size_t n);
  void WriteSplats(const DumpRecord* records, size_t n);

  // Flushes, closes and renames into place; throws Error naming the file on
  // any write failure (also one that happened in a buffer's flush). Buffers
  // still holding records must be flushed or destroyed before.
  void Close();
  // Removes the temporary file; the target is left as it was.
  void Abort() noexcept;
  uint64_t Samples() const;  // records written so far
  uint64_t Splats() const;

 private:
  std::shared_ptr<Impl> impl_;
};

// Reads a dump (binary or JSON, detected from the content; "-" is stdin) one
// bounded chunk at a time, with the same checks and messages as pbrtfilm.
class PBRTFILM_API DumpReader {
 public:
  explicit DumpReader(const std::string& path, size_t chunkRecords = 1 << 18);
  ~DumpReader();
  DumpReader(const DumpReader&) = delete;
  DumpReader& operator=(const DumpReader&) = delete;
  const DumpOptions& Header() const;  // fsync unused
  // The next records, in file order within each kind; false at the end.
  // Throws Error naming the file and the byte offset on bad data.
  bool Next(std::vector<DumpRecord>& samples, std::vector<DumpRecord>& splats);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbrtfilm
