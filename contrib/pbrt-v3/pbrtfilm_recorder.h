// pbrtfilm_recorder: records what a pbrt-v3 film receives as a pbrtfilm
// sample dump (docs/SAMPLE_FORMAT.md: binary v2 with the film's settings
// record, v1 when none was given), through pbrtfilm's public
// API (<pbrtfilm/dump.h>). It knows nothing of pbrt's types: positions and
// colours are plain floats, so pbrt-v3.patch only passes pbrt's values in.
//
// How pbrt-v3 uses it (see pbrt-v3.patch):
//   Film      owns a Recorder (film parameter "string sampledump"), made by
//             Recorder::OpenOrExit in CreateFilm; nullptr when not recording.
//             "integer sampledumpcompress" N (1 .. 19; 0 or absent: off)
//             writes every block compressed at zstd level N.
//   FilmTile  owns a TileBuffer bound to the film's Recorder; every
//             FilmTile::AddSample goes into it, on the tile's worker thread,
//             without locks.
//   Film::MergeFilmTile flushes the tile's buffer under the film's mutex:
//             one kind-1 block per tile, so the dump's block order is the
//             merge order.
//   Film::AddSplat goes to Recorder::AddSplat, from any thread: per-thread
//             buffers, each written as a kind-2 block when it holds
//             kSplatBufferRecords splats and when the dump is closed.
//   Film::WriteImage ends with Recorder::CloseOrExit.
//
// The settings record (what pbrtfilm reconstructs with by default), filled
// from pbrt's objects, not from the scene text:
//   CreateFilm      SetFilm: Film::filter (its radius, and Filter::Describe,
//                   which pbrt-v3.patch adds: name, alpha/B/C/tau), the
//                   film's scale and maxsampleluminance.
//   RenderOptions::MakeIntegrator  SetRender: the integrator's and sampler's
//                   names, Sampler::samplesPerPixel (after the sampler's
//                   rounding), the splat scale the integrator passes to
//                   Film::WriteImage, the scene file. pbrt makes the sampler
//                   after the film, so this comes later.
//   MLTIntegrator::Render  SetSplatScale: b / mutationsPerPixel, known only
//                   after the bootstrap (before any splat).
// The record is the dump's first block: each call rewrites it, and a call
// after the first block was written makes the dump fail (it would lack the
// settings pbrt rendered with).
//
// Failure policy (no silent partial dump): the dump appears under its name
// only when it was written completely (pbrtfilm::DumpWriter writes a
// temporary file and renames it on a successful close). The first write
// error is reported on stderr when it happens; CloseOrExit then reports the
// dump as not written and ends the process with status 1 (after pbrt wrote
// its image). A dump that cannot be created ends pbrt before it renders.
//
// This header is C++11 (pbrt-v3 compiles with -std=gnu++11).
#ifndef PBRTFILM_RECORDER_H
#define PBRTFILM_RECORDER_H

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <pbrtfilm/dump.h>

namespace pbrtfilm_recorder {

class TileBuffer;

class Recorder {
  public:
    // Splats a thread collects before it writes them as one block.
    static const size_t kSplatBufferRecords = 16384;

    // Creates the dump (its temporary file) for a film of width x height
    // pixels with crop window [x0, x1] x [y0, y1] (NDC, as pbrt's
    // "cropwindow" after its clamping). compress: 0 writes plain blocks;
    // 1 .. 19 writes every block compressed at that zstd level
    // (pbrtfilm::DumpOptions::compress: kind-3 blocks, lossless, made on the
    // flushing thread). Throws pbrtfilm::Error (also for another level).
    Recorder(const std::string &path, int width, int height, float x0,
             float x1, float y0, float y1, int compress = 0);
    // For pbrt: nullptr when path is empty (not recording); when the dump
    // cannot be created, reports it on stderr and ends the process (1).
    // compress: the film parameter "integer sampledumpcompress".
    static std::unique_ptr<Recorder> OpenOrExit(const std::string &path,
                                                int width, int height,
                                                float x0, float x1, float y0,
                                                float y1, int compress = 0);
    // Not closed: the temporary file is removed, no dump appears (reported
    // on stderr when anything was recorded).
    ~Recorder();
    Recorder(const Recorder &) = delete;
    Recorder &operator=(const Recorder &) = delete;

    // Film::AddSplat's arguments as they arrive (p, v as RGB). Thread-safe;
    // lock-free except when a thread's buffer is full or new.
    void AddSplat(float x, float y, float r, float g, float b);

    // Writes every thread's splat buffer and closes the dump. No AddSplat or
    // TileBuffer::Flush may run concurrently (pbrt: after the render's
    // threads are done). Throws pbrtfilm::Error if any record could not be
    // written (also an earlier failure, or records that arrived after a
    // close); the dump is then not written. A second Close is a no-op when
    // nothing was recorded since the first.
    void Close();
    // Close for pbrt: on success one line on stderr (path, counts); on
    // failure the error on stderr and the process ends with status 1.
    void CloseOrExit();

    // What records the dump: renderer {"name": kRenderer, "version":
    // kRendererVersion}.
    static const char *const kRenderer;         // "pbrt-v3"
    static const char *const kRendererVersion;  // the commit pbrt-v3.patch is for

    // The film's part of the settings (CreateFilm): the filter's name
    // ("" = not known: no filter recorded), radius (pbrt-v3's xwidth,
    // ywidth) and other parameters by pbrt-v3's names ({"alpha", 2}); the
    // film's scale and maxSampleLuminance (infinity: no clamp).
    void SetFilm(const std::string &filter, double xwidth, double ywidth,
                 const std::vector<std::pair<std::string, double> > &params,
                 double scale, double maxSampleLuminance);
    template <typename F>  // pbrt's Float
    void SetFilm(const std::string &filter, F xwidth, F ywidth,
                 const std::vector<std::pair<std::string, F> > &params,
                 F scale, F maxSampleLuminance) {
        std::vector<std::pair<std::string, double> > p;
        for (size_t i = 0; i < params.size(); ++i)
            p.push_back(std::make_pair(params[i].first, double(params[i].second)));
        SetFilm(filter, double(xwidth), double(ywidth), p, double(scale),
                double(maxSampleLuminance));
    }
    // The render's part (RenderOptions::MakeIntegrator): integrator and
    // sampler names as in the scene, the sampler's samplesPerPixel (not
    // recorded for mlt and sppm, which do not use that sampler), the splat
    // scale (NaN: not known yet, mlt) and the scene file (its last path
    // component is recorded; "" or "-": none).
    void SetRender(const std::string &integrator, const std::string &sampler,
                   long long samplesPerPixel, double splatScale,
                   const std::string &sceneFile);
    // mlt: b / mutationsPerPixel once the bootstrap has estimated b.
    void SetSplatScale(double splatScale, long long bootstrapSamples,
                       long long mutationsPerPixel);
    const pbrtfilm::DumpSettings &Settings() const { return settings_; }

    const std::string &Path() const { return path_; }
    bool Failed() const { return failed_.load(); }
    uint64_t Samples() const;  // records written so far
    uint64_t Splats() const;

  private:
    friend class TileBuffer;
    struct ThreadSplats;
    void Fail(const std::string &message);  // keeps the first, reports it
    ThreadSplats *ThisThreadsSplats();
    void ApplySettings();  // writer_->SetSettings(settings_), or Fail

    pbrtfilm::DumpSettings settings_;

    const std::string path_;
    const uint64_t id_;  // unique per Recorder, for the per-thread cache
    std::unique_ptr<pbrtfilm::DumpWriter> writer_;
    std::atomic<bool> closed_{false}, failed_{false};
    std::mutex mutex_;  // threads_, error_, lateRecords_
    std::vector<std::unique_ptr<ThreadSplats>> threads_;
    std::string error_;
    uint64_t lateRecords_ = 0;  // records that arrived after Close
    bool lateReported_ = false;
    bool errorShown_ = false;  // error_ is on stderr already
    bool LateRecordsReport(std::string *message);  // once; removes the dump
};

// The camera samples of one pbrt FilmTile, written as one block by Flush
// (pbrt: in Film::MergeFilmTile, under the film's mutex). Used by one thread
// at a time; default-constructed or bound to nullptr it records nothing.
class TileBuffer {
  public:
    explicit TileBuffer(Recorder *recorder = nullptr) : recorder_(recorder) {}
    TileBuffer(const TileBuffer &) = delete;
    TileBuffer &operator=(const TileBuffer &) = delete;
    // A tile destroyed with unflushed samples (never merged into the film)
    // makes the dump fail: it would no longer be what the film received.
    ~TileBuffer();

    // FilmTile::AddSample's arguments as they arrive (pFilm, L as RGB,
    // sampleWeight).
    void AddSample(float x, float y, float r, float g, float b, float weight) {
        if (!recorder_) return;
        pbrtfilm::DumpRecord rec = {{x, y}, {r, g, b}, weight};
        samples_.push_back(rec);
    }
    // Appends the samples as one kind-1 block (none when empty). Errors are
    // kept by the Recorder (reported now on stderr, and by Close).
    void Flush();
    size_t Size() const { return samples_.size(); }

  private:
    Recorder *recorder_;
    std::vector<pbrtfilm::DumpRecord> samples_;
};

}  // namespace pbrtfilm_recorder

#endif  // PBRTFILM_RECORDER_H
