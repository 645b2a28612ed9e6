// pbrtfilm_recorder: see pbrtfilm_recorder.h. C++11, like pbrt-v3.
#include "pbrtfilm_recorder.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>

namespace pbrtfilm_recorder {

namespace {

std::atomic<uint64_t> nextRecorderId{1};

// Ends the process at once. Not exit(): pbrt-v3 keeps its worker threads in
// a static std::vector<std::thread> that is joined only by its own cleanup,
// so running static destructors now would std::terminate (SIGABRT).
[[noreturn]] void ExitFailure() {
    std::fflush(nullptr);
    std::_Exit(1);
}

// The double of a float's shortest decimal (0.33333334f: 0.33333334, not
// 0.3333333432674408), so that the record reads as the scene did and still
// parses back to the same float.
double Shortest(double v) {
    const float f = float(v);
    if (!std::isfinite(f)) return v;
    char buf[32];
    for (int p = 1; p <= 9; ++p) {
        std::snprintf(buf, sizeof buf, "%.*g", p, double(f));
        if (std::strtof(buf, nullptr) == f) break;
    }
    return std::strtod(buf, nullptr);
}

std::string BaseName(const std::string &path) {
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

const char *const Recorder::kRenderer = "pbrt-v3";
const char *const Recorder::kRendererVersion = "13d871f";

void Recorder::ApplySettings() {
    if (settings_.renderer.empty()) {
        settings_.renderer = kRenderer;
        settings_.rendererVersion = kRendererVersion;
    }
    try {
        writer_->SetSettings(settings_);
    } catch (const std::exception &e) {
        Fail(std::string("the film's settings: ") + e.what());
    }
}

void Recorder::SetFilm(const std::string &filter, double xwidth,
                       double ywidth,
                       const std::vector<std::pair<std::string, double> > &params,
                       double scale, double maxSampleLuminance) {
    settings_.filter = filter;
    settings_.filterParameters.clear();
    if (!filter.empty()) {
        settings_.filterParameters.push_back(
            std::make_pair(std::string("xwidth"), Shortest(xwidth)));
        settings_.filterParameters.push_back(
            std::make_pair(std::string("ywidth"), Shortest(ywidth)));
        for (size_t i = 0; i < params.size(); ++i)
            settings_.filterParameters.push_back(
                std::make_pair(params[i].first, Shortest(params[i].second)));
    }
    settings_.scale = Shortest(scale);
    settings_.maxSampleLuminance =
        std::isinf(maxSampleLuminance) ? INFINITY : Shortest(maxSampleLuminance);
    ApplySettings();
}

void Recorder::SetRender(const std::string &integrator,
                         const std::string &sampler, long long samplesPerPixel,
                         double splatScale, const std::string &sceneFile) {
    settings_.integrator = integrator;
    settings_.sampler = sampler;
    // mlt and sppm make their own samples: the scene's sampler is unused.
    const bool ownSampler = integrator == "mlt" || integrator == "sppm";
    settings_.samplesPerPixel = ownSampler ? 0 : samplesPerPixel;
    settings_.splatScale = splatScale;
    if (integrator == "bdpt")
        settings_.splatScaleFrom =
            "1 / " + std::to_string(samplesPerPixel) +
            " samples per pixel (bdpt, sampler \"" + sampler + "\")";
    else if (std::isnan(splatScale))
        settings_.splatScaleFrom =
            integrator + ": not known before the render";
    else
        settings_.splatScaleFrom = "1 (integrator \"" + integrator + "\")";
    settings_.sceneFile = sceneFile == "-" ? "" : BaseName(sceneFile);
    ApplySettings();
}

void Recorder::SetSplatScale(double splatScale, long long bootstrapSamples,
                             long long mutationsPerPixel) {
    settings_.splatScale = splatScale;
    settings_.splatScaleFrom =
        "b / " + std::to_string(mutationsPerPixel) +
        " mutations per pixel (mlt, b estimated from " +
        std::to_string(bootstrapSamples) + " bootstrap samples)";
    ApplySettings();
}

struct Recorder::ThreadSplats {
    std::thread::id thread;
    pbrtfilm::DumpWriter::Buffer buffer;
};

Recorder::Recorder(const std::string &path, int width, int height, float x0,
                   float x1, float y0, float y1, int compress)
    : path_(path), id_(nextRecorderId++) {
    pbrtfilm::DumpOptions options;
    options.width = width;
    options.height = height;
    options.cropWindow = {{x0, x1, y0, y1}};
    options.color = pbrtfilm::DumpColor::RGB;
    options.compress = compress;
    writer_.reset(new pbrtfilm::DumpWriter(path, options));
}

std::unique_ptr<Recorder> Recorder::OpenOrExit(const std::string &path,
                                               int width, int height, float x0,
                                               float x1, float y0, float y1,
                                               int compress) {
    if (path.empty()) return nullptr;
    try {
        return std::unique_ptr<Recorder>(
            new Recorder(path, width, height, x0, x1, y0, y1, compress));
    } catch (const std::exception &e) {
        std::fprintf(stderr,
                     "pbrtfilm recorder: cannot create the sample dump "
                     "\"%s\": %s\n",
                     path.c_str(), e.what());
        ExitFailure();
    }
}

Recorder::~Recorder() {
    bool recorded = false;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        std::string message;
        if (!failed_.load() && LateRecordsReport(&message))
            std::fprintf(stderr, "pbrtfilm recorder: %s\n", message.c_str());
        for (const auto &t : threads_)
            if (t->buffer.Size() > 0) recorded = true;
        // The buffers must go before the writer; the writer's destructor
        // removes its temporary file when it was not closed.
        threads_.clear();
    }
    if (!closed_.load() && (recorded || Samples() + Splats() > 0))
        std::fprintf(stderr,
                     "pbrtfilm recorder: the sample dump \"%s\" was not "
                     "written: the film was destroyed before it was closed\n",
                     path_.c_str());
    writer_.reset();
}

// With mutex_ held.
bool Recorder::LateRecordsReport(std::string *message) {
    if (lateRecords_ == 0 || lateReported_) return false;
    lateReported_ = true;
    // The dump is already in place but lacks these records: remove it.
    std::remove(path_.c_str());
    *message = path_ + ": " + std::to_string(lateRecords_) +
               (lateRecords_ == 1 ? " record" : " records") +
               " arrived after the dump was closed; removed the incomplete "
               "dump";
    return true;
}

void Recorder::Fail(const std::string &message) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failed_.exchange(true)) return;
    error_ = message;
    errorShown_ = true;
    std::fprintf(stderr, "pbrtfilm recorder: %s\n", message.c_str());
}

Recorder::ThreadSplats *Recorder::ThisThreadsSplats() {
    // One cache entry per thread: the Recorder it last served (by id, which
    // is never reused, unlike an address) and that Recorder's buffer for
    // this thread.
    struct Cache {
        uint64_t recorder;
        ThreadSplats *splats;
    };
    static thread_local Cache cache = {0, nullptr};
    if (cache.recorder == id_) return cache.splats;
    std::lock_guard<std::mutex> lock(mutex_);
    const std::thread::id me = std::this_thread::get_id();
    ThreadSplats *mine = nullptr;
    for (const auto &t : threads_)
        if (t->thread == me) mine = t.get();
    if (!mine) {
        threads_.emplace_back(new ThreadSplats{
            me, writer_->NewBuffer(kSplatBufferRecords)});
        mine = threads_.back().get();
    }
    cache.recorder = id_;
    cache.splats = mine;
    return mine;
}

void Recorder::AddSplat(float x, float y, float r, float g, float b) {
    if (closed_.load(std::memory_order_relaxed)) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++lateRecords_;
        return;
    }
    if (failed_.load(std::memory_order_relaxed)) return;  // lost anyway
    try {
        ThisThreadsSplats()->buffer.AddSplat(x, y, r, g, b);
    } catch (const std::exception &e) {
        Fail(e.what());
    }
}

void Recorder::Close() {
    if (closed_.load()) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (failed_.load()) throw pbrtfilm::Error(error_);
        std::string message;
        if (LateRecordsReport(&message)) throw pbrtfilm::Error(message);
        return;
    }
    {
        std::lock_guard<std::mutex> lock(mutex_);
        closed_.store(true);
        for (const auto &t : threads_) {
            if (failed_.load()) break;
            try {
                t->buffer.Flush();
            } catch (const std::exception &e) {
                failed_.store(true);
                error_ = e.what();
            }
        }
        threads_.clear();
        if (failed_.load()) {
            writer_->Abort();
            throw pbrtfilm::Error(error_);
        }
    }
    try {
        writer_->Close();
    } catch (const std::exception &e) {
        std::lock_guard<std::mutex> lock(mutex_);
        failed_.store(true);
        error_ = e.what();
        throw;
    }
}

void Recorder::CloseOrExit() {
    const bool first = !closed_.load();
    try {
        Close();
    } catch (const std::exception &e) {
        bool shown;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            shown = errorShown_ && error_ == e.what();
        }
        if (!shown) std::fprintf(stderr, "pbrtfilm recorder: %s\n", e.what());
        std::fprintf(stderr,
                     "pbrtfilm recorder: the sample dump \"%s\" is incomplete "
                     "and was not written\n",
                     path_.c_str());
        ExitFailure();
    }
    if (first)
        std::fprintf(stderr,
                     "pbrtfilm recorder: wrote \"%s\": %llu camera samples, "
                     "%llu splats\n",
                     path_.c_str(), (unsigned long long)Samples(),
                     (unsigned long long)Splats());
}

uint64_t Recorder::Samples() const { return writer_->Samples(); }
uint64_t Recorder::Splats() const { return writer_->Splats(); }

TileBuffer::~TileBuffer() {
    if (!recorder_ || samples_.empty()) return;
    Recorder &r = *recorder_;
    if (r.closed_.load()) {
        std::lock_guard<std::mutex> lock(r.mutex_);
        r.lateRecords_ += samples_.size();
    } else {
        r.Fail(r.path_ + ": a film tile with " +
               std::to_string(samples_.size()) +
               " camera samples was destroyed without being merged");
    }
}

void TileBuffer::Flush() {
    if (!recorder_ || samples_.empty()) return;
    Recorder &r = *recorder_;
    if (r.closed_.load(std::memory_order_relaxed)) {
        std::lock_guard<std::mutex> lock(r.mutex_);
        r.lateRecords_ += samples_.size();
    } else if (!r.failed_.load(std::memory_order_relaxed)) {
        try {
            r.writer_->WriteSamples(samples_.data(), samples_.size());
        } catch (const std::exception &e) {
            r.Fail(e.what());
        }
    }
    samples_.clear();
}

}  // namespace pbrtfilm_recorder
