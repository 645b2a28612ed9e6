// The public API (include/pbrtfilm/): thin wrappers over the tool's own
// writer, reader and pipeline, so a renderer gets the same checks, messages
// and bits as the command line. Internal errors become pbrtfilm::Error.
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "pbrtfilm/dump.h"
#include "pbrtfilm/reconstruct.h"
#include "pbrtfilm/tools.h"

#include "image/compare_verdict.h"
#include "dump/compress.h"
#include "dump/dump_settings.h"
#include "dump/dump_writer.h"
#include "film/engine_options.h"
#include "base/errors.h"
#include "pipeline/reconstruct.h"
#include "dump/sample_reader.h"
#include "tools/shard_split.h"

namespace pbrtfilm {

namespace {

template <typename F>
auto Translated(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error("out of memory");
  } catch (const std::exception& e) {
    throw Error(e.what());
  }
}

// The public settings as a record (checked: an invalid value throws InputError).
SettingsPtr ToRecord(const DumpSettings& d, const DumpOptions& film) {
  if (d.renderer.empty()) return nullptr;
  SettingsValues v;
  if (film.width > 0 && film.height > 0) v.fullResolution = Point2i{film.width, film.height};  // the film it describes
  v.cropWindow = film.cropWindow;
  v.renderer = d.renderer;
  v.rendererVersion = d.rendererVersion;
  v.filterName = d.filter;
  v.filterParameters = d.filterParameters;
  auto given = [](double x) { return std::isnan(x) ? std::optional<float>() : std::optional<float>(float(x)); };
  v.splatScale = given(d.splatScale);
  v.splatScaleFrom = d.splatScaleFrom;
  v.scale = given(d.scale);
  v.maxSampleLuminance = given(d.maxSampleLuminance);
  if (d.samplesPerPixel) v.samplesPerPixel = d.samplesPerPixel;
  v.sampler = d.sampler;
  v.integrator = d.integrator;
  v.sceneFile = d.sceneFile;
  return std::make_shared<const RecordedSettings>(MakeSettings(v));
}

// A record as the public settings (what a reader of the API sees).
DumpSettings FromRecord(const RecordedSettings& r) {
  DumpSettings d;
  d.renderer = r.renderer;
  d.rendererVersion = r.rendererVersion;
  if (r.filter) {
    d.filter = r.filterName;
    const nlohmann::json f = nlohmann::json::parse(r.text).at("filter");
    for (const auto& [k, v] : f.items())
      if (v.is_number()) d.filterParameters.push_back({k, v.get<double>()});
  }
  if (r.splatScale) d.splatScale = *r.splatScale;
  d.splatScaleFrom = r.splatScaleFrom;
  if (r.scale) d.scale = *r.scale;
  if (r.maxSampleLuminance) d.maxSampleLuminance = *r.maxSampleLuminance;
  d.samplesPerPixel = r.samplesPerPixel.value_or(0);
  d.sampler = r.sampler;
  d.integrator = r.integrator;
  d.sceneFile = r.sceneFile;
  return d;
}

Header ToHeader(const DumpOptions& o) {
  if (o.color != DumpColor::RGB && o.color != DumpColor::XYZ)
    throw Error("DumpOptions::color " + std::to_string(uint32_t(o.color)) + " is neither DumpColor::RGB (0) nor XYZ (1)");
  Header h;
  h.fullResolution = {o.width, o.height};
  h.cropWindow = o.cropWindow;
  h.color = o.color == DumpColor::XYZ ? ColorSpace::XYZ : ColorSpace::RGB;
  h.settings = ToRecord(o.settings, o);
  if (h.settings) h.version = 2;
  return h;
}

static_assert(sizeof(DumpRecord) == sizeof(Record), "the public record is the internal one");

}  // namespace

struct DumpWriter::Impl {
  std::mutex m;
  int holding = 0;      // buffers holding records: Close refuses while there are any
  DumpOptions options;  // the film the dump is for (SetSettings' record names it)
  std::unique_ptr<BinaryDumpWriter> w;
  std::string path, error;  // the first failure, for Close
  uint64_t samples = 0, splats = 0;
  bool closed = false;

  void Write(uint32_t kind, const DumpRecord* r, size_t n) {
    if (n == 0) return;
    // Compressed blocks are made on the calling thread, before the lock:
    // threads flushing at once compress in parallel.
    std::vector<std::vector<unsigned char>> packed;
    if (options.compress) {
      try {
        const Record* recs = reinterpret_cast<const Record*>(r);
        for (size_t i = 0; i < n; i += kMaxPackedRecords)
          packed.push_back(PackRecords(kind, recs + i, std::min<size_t>(kMaxPackedRecords, n - i), options.compress));
      } catch (const std::exception& e) {
        throw Error(path + ": " + e.what());
      }
    }
    std::lock_guard<std::mutex> lk(m);
    if (closed) throw Error(path + ": the dump writer is closed");
    if (!error.empty()) throw Error(error);
    try {
      if (options.compress)
        for (const auto& p : packed) w->WritePacked(p);
      else
        w->WriteBlock(kind, reinterpret_cast<const Record*>(r), n);
      (kind == 1 ? samples : splats) += n;
    } catch (const std::exception& e) {
      error = e.what();
      throw Error(error);
    }
  }
};

DumpWriter::DumpWriter(const std::string& path, const DumpOptions& options) : impl_(std::make_shared<Impl>()) {
  impl_->path = path;
  impl_->options = options;
  if (options.color != DumpColor::RGB && options.color != DumpColor::XYZ)
    throw Error(path + ": DumpOptions::color " + std::to_string(uint32_t(options.color)) +
                " is neither DumpColor::RGB (0) nor XYZ (1)");
  if (options.compress < 0 || options.compress > 19)
    throw Error(path + ": DumpOptions::compress " + std::to_string(options.compress) +
                " is not 0 (plain blocks) nor a zstd level 1 .. 19");
  Translated([&] {
    const Header h = ToHeader(options);
    ValidateHeader(h, path, false);
    OutputOptions oo;
    oo.fsync = options.fsync;
    impl_->w = std::make_unique<BinaryDumpWriter>(path, h, oo);
    if (options.compress) impl_->w->SetCompression(options.compress);
    return 0;
  });
}

DumpWriter::~DumpWriter() { Abort(); }

void DumpWriter::SetSettings(const DumpSettings& settings) {
  std::lock_guard<std::mutex> lk(impl_->m);
  if (impl_->closed) throw Error(impl_->path + ": the dump writer is closed");
  if (impl_->samples + impl_->splats)
    throw Error(impl_->path + ": SetSettings after records were written: the settings record is the first block");
  Translated([&] {
    impl_->w->SetSettings(ToRecord(settings, impl_->options));
    return 0;
  });
}

void DumpWriter::WriteSamples(const DumpRecord* r, size_t n) { impl_->Write(1, r, n); }
void DumpWriter::WriteSplats(const DumpRecord* r, size_t n) { impl_->Write(2, r, n); }

void DumpWriter::Close() {
  std::lock_guard<std::mutex> lk(impl_->m);
  if (impl_->closed) throw Error(impl_->path + ": the dump writer is closed");
  if (impl_->holding)
    throw Error(impl_->path + ": Close with " + std::to_string(impl_->holding) + " buffer" +
                (impl_->holding == 1 ? "" : "s") + " still holding records: flush or destroy them first (nothing "
                "was closed)");
  impl_->closed = true;
  if (!impl_->error.empty()) {
    impl_->w.reset();  // removes the temporary file
    throw Error(impl_->error);
  }
  Translated([&] {
    impl_->w->Close();
    return 0;
  });
}

void DumpWriter::Abort() noexcept {
  if (!impl_) return;
  std::lock_guard<std::mutex> lk(impl_->m);
  impl_->closed = true;
  impl_->w.reset();  // an uncommitted OutputFile removes its temporary file
}

uint64_t DumpWriter::Samples() const {
  std::lock_guard<std::mutex> lk(impl_->m);
  return impl_->samples;
}
uint64_t DumpWriter::Splats() const {
  std::lock_guard<std::mutex> lk(impl_->m);
  return impl_->splats;
}

DumpWriter::Buffer DumpWriter::NewBuffer(size_t capacity) { return Buffer(impl_, capacity); }

DumpWriter::Buffer::Buffer(std::shared_ptr<Impl> w, size_t capacity) : impl_(std::move(w)), capacity_(capacity ? capacity : 1) {
  samples_.reserve(std::min<size_t>(capacity_, 1 << 16));
}
DumpWriter::Buffer::Buffer(Buffer&& o) noexcept
    : impl_(std::move(o.impl_)), held_(o.held_), capacity_(o.capacity_), samples_(std::move(o.samples_)),
      splats_(std::move(o.splats_)) {
  o.impl_.reset();
  o.held_ = false;
  o.samples_.clear();
  o.splats_.clear();
}
DumpWriter::Buffer& DumpWriter::Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    try {
      if (impl_) Flush();
    } catch (...) {
    }
    impl_ = std::move(o.impl_);
    held_ = o.held_;
    capacity_ = o.capacity_;
    samples_ = std::move(o.samples_);
    splats_ = std::move(o.splats_);
    o.impl_.reset();
    o.held_ = false;
    o.samples_.clear();
    o.splats_.clear();
  }
  return *this;
}
DumpWriter::Buffer::~Buffer() {
  try {
    if (impl_) Flush();
  } catch (...) {
    // kept by the writer: Close reports it
  }
  if (impl_ && held_) {  // a flush that failed: the writer no longer waits for these records
    std::lock_guard<std::mutex> lk(impl_->m);
    --impl_->holding;
  }
}
void DumpWriter::Buffer::Hold() {
  if (!impl_) throw Error("a record added to a moved-from dump buffer (it has no writer)");
  std::lock_guard<std::mutex> lk(impl_->m);
  if (impl_->closed) throw Error(impl_->path + ": a record added after the dump writer was closed");
  if (!held_) ++impl_->holding;
  held_ = true;
}
void DumpWriter::Buffer::Flush() {
  if (!impl_) throw Error("flush of a moved-from dump buffer");
  // Both blocks under one lock, so another thread's flush cannot land between them.
  Impl& im = *impl_;
  if (samples_.empty() && splats_.empty()) return;
  {
    std::lock_guard<std::mutex> lk(im.m);
    if (im.closed) throw Error(im.path + ": the dump writer is closed");
    if (held_) --im.holding;  // these records are the writer's now (written, or its error kept)
    held_ = false;
    if (!im.error.empty()) throw Error(im.error);
    try {
      im.w->WriteBlock(1, reinterpret_cast<const Record*>(samples_.data()), samples_.size());
      im.w->WriteBlock(2, reinterpret_cast<const Record*>(splats_.data()), splats_.size());
      im.samples += samples_.size();
      im.splats += splats_.size();
    } catch (const std::exception& e) {
      im.error = e.what();
      samples_.clear();
      splats_.clear();
      throw Error(im.error);
    }
  }
  samples_.clear();
  splats_.clear();
}

struct DumpReader::Impl {
  std::unique_ptr<SampleSource> src;
  DumpOptions header;
  SampleChunk chunk;
};

DumpReader::DumpReader(const std::string& path, size_t chunkRecords) : impl_(new Impl) {
  Translated([&] {
    ReaderOptions ro;
    ro.chunkRecords = chunkRecords ? chunkRecords : 1;
    impl_->src = OpenDump(path, ro);
    const pbrtfilm::Header& h = impl_->src->GetHeader();
    impl_->header.width = h.fullResolution.x;
    impl_->header.height = h.fullResolution.y;
    impl_->header.cropWindow = h.cropWindow;
    impl_->header.color = h.color == ColorSpace::XYZ ? DumpColor::XYZ : DumpColor::RGB;
    if (h.settings) impl_->header.settings = FromRecord(*h.settings);
    return 0;
  });
}
DumpReader::~DumpReader() = default;
const DumpOptions& DumpReader::Header() const { return impl_->header; }

bool DumpReader::Next(std::vector<DumpRecord>& samples, std::vector<DumpRecord>& splats) {
  return Translated([&] {
    samples.clear();
    splats.clear();
    if (!impl_->src->Next(impl_->chunk)) return false;
    const SampleChunk& c = impl_->chunk;
    samples.resize(c.samples.size());
    splats.resize(c.splats.size());
    if (!c.samples.empty()) std::memcpy(samples.data(), c.samples.data(), c.samples.size() * sizeof(Record));
    if (!c.splats.empty()) std::memcpy(splats.data(), c.splats.data(), c.splats.size() * sizeof(Record));
    return true;
  });
}

namespace {

ReconstructOptions ToOptions(const ReconstructSettings& s) {
  ReconstructOptions o;
  FilterParams f = DefaultFilterParams(ParseFilterKind(s.filter));
  if (s.xradius) f.radius.x = *s.xradius;
  if (s.yradius) f.radius.y = *s.yradius;
  // the API's parameter fields, by their names in the filter specs (filters.h)
  const std::pair<const char*, const std::optional<float>*> given[] = {
      {"alpha", &s.alpha}, {"B", &s.B}, {"C", &s.C}, {"tau", &s.tau}, {"sigma", &s.sigma}};
  for (const auto& [name, value] : given) {
    if (!*value) continue;
    const FilterParamSpec* v4Form = FindPbrtV4Form(name);  // sigma: pbrt-v4's form of alpha
    const std::string param = v4Form ? v4Form->name : name;
    if (const FilterParamSpec* p = FindParam(f.kind, param)) {
      if (param == name) f.*p->field = **value;
      continue;
    }
    throw UsageError(ParamOfOtherFilters(name, param, FilterName(f.kind)));
  }
  if (s.alpha && s.sigma) throw UsageError("alpha and sigma contradict each other");
  if (s.sigma) {
    if (!(*s.sigma > 0)) throw UsageError("sigma must be positive");
    f.alpha = AlphaFromSigma(double(*s.sigma));
  }
  ValidateFilterParams(f);
  o.film.filter = f;
  if (s.filterTable < 0 || s.filterTable > 65536) throw UsageError("filterTable: expected 0 (exact) .. 65536");
  o.film.tableSize = s.filterTable;
  if (s.overrideCrop) o.film.crop = s.cropWindow;
  o.film.maxSampleLuminance = s.maxSampleLuminance;
  o.develop.splatScale = s.splatScale;
  o.develop.scale = s.scale;
  o.read.threads = s.threads;
  o.report.quiet = true;
  o.engine = EngineOptions::FromEnvironment();  // as the CLI: PBRTFILM_KERNEL, _LISTING, _FAST_PATHS
  return o;
}

FilmImage ToImage(const ReconstructResult& r) {
  FilmImage img;
  img.fullWidth = r.image.fullResolution.x;
  img.fullHeight = r.image.fullResolution.y;
  img.x = r.image.dataWindow.pMin.x;
  img.y = r.image.dataWindow.pMin.y;
  img.width = r.image.Width();
  img.height = r.image.Height();
  img.rgb.assign(r.image.rgb.begin(), r.image.rgb.end());
  img.samples = r.stats.samples;
  img.splats = r.stats.splats;
  return img;
}

}  // namespace

FilmImage ReconstructDump(const std::vector<std::string>& inputs, const ReconstructSettings& settings) {
  return Translated([&] {
    if (inputs.empty()) throw UsageError("ReconstructDump: no input");
    ReconstructOptions o = ToOptions(settings);
    o.read.inputs = inputs;
    return ToImage(Reconstruct(o));
  });
}

FilmImage ReconstructRecords(const DumpOptions& header, const std::vector<DumpRecord>& samples,
                             const std::vector<DumpRecord>& splats, const ReconstructSettings& settings) {
  return Translated([&] {
    ReconstructOptions o = ToOptions(settings);
    // The records as a binary dump in memory: one block of each kind, read by
    // the same reader as a file (so every check and every bit is the same).
    std::string bytes(48, '\0');
    const Header h = ToHeader(header);
    ValidateHeader(h, "records", false);
    const uint32_t version = 1, headerBytes = 48, color = uint32_t(h.color), reserved = 0;
    std::memcpy(&bytes[0], "PBRTSMP\0", 8);
    std::memcpy(&bytes[8], &version, 4);
    std::memcpy(&bytes[12], &headerBytes, 4);
    std::memcpy(&bytes[16], &h.fullResolution.x, 4);
    std::memcpy(&bytes[20], &h.fullResolution.y, 4);
    std::memcpy(&bytes[24], h.cropWindow.data(), 16);
    std::memcpy(&bytes[40], &color, 4);
    std::memcpy(&bytes[44], &reserved, 4);
    for (uint32_t kind : {1u, 2u}) {
      const std::vector<DumpRecord>& v = kind == 1 ? samples : splats;
      for (size_t i = 0; i < v.size(); i += 1u << 20) {
        const uint32_t n = uint32_t(std::min<size_t>(v.size() - i, 1u << 20));
        bytes.append(reinterpret_cast<const char*>(&kind), 4);
        bytes.append(reinterpret_cast<const char*>(&n), 4);
        bytes.append(reinterpret_cast<const char*>(v.data() + i), size_t(n) * sizeof(DumpRecord));
      }
    }
    o.read.source = [&bytes](const ReaderOptions& ro) {
      return OpenDump(ByteInput::FromMemory("records", bytes.data(), bytes.size()), ro);
    };
    return ToImage(Reconstruct(o));
  });
}

SplitReport SplitDump(const std::vector<std::string>& inputs, const std::string& prefix, const SplitSettings& settings) {
  return Translated([&] {
    ShardSplitOptions o;
    o.inputs = inputs;
    o.prefix = prefix;
    o.shards = settings.shards;
    o.chunkRecords = settings.chunkRecords;
    o.compress = settings.compress;
    o.fsync = settings.fsync;
    ShardSplitResult r = SplitIntoShards(o);
    SplitReport out;
    out.shards = std::move(r.paths);
    out.records = std::move(r.records);
    out.total = r.total;
    out.warnings = std::move(r.warnings);
    return out;
  });
}

namespace {

// The settings as compare's options (by their names, in the CLI's order), checked as the CLI checks them.
VerdictOptions ToVerdictOptions(const CompareSettings& s) {
  const std::pair<const char*, const std::optional<double>*> given[] = {
      {"--fail-threshold", &s.failThreshold}, {"--fail-relative", &s.failRelative}, {"--fail-percent", &s.failPercent},
      {"--hard-fail", &s.hardFail},           {"--fail-rmse", &s.failRmse},         {"--fail-relmse", &s.failRelmse},
      {"--fail-max", &s.failMax},             {"--fail-psnr", &s.failPsnr},         {"--warn-threshold", &s.warnThreshold},
      {"--warn-relative", &s.warnRelative},   {"--warn-percent", &s.warnPercent},   {"--hard-warn", &s.hardWarn},
      {"--warn-rmse", &s.warnRmse},           {"--warn-relmse", &s.warnRelmse},     {"--warn-max", &s.warnMax},
      {"--warn-psnr", &s.warnPsnr},           {"--psnr-peak", &s.psnrPeak}};
  std::map<std::string, double> byName;  // the CLI's order: by option name
  for (const auto& [name, value] : given)
    if (*value) byName[name] = **value;
  ThresholdArgs t;
  t.numbers.assign(byName.begin(), byName.end());
  t.allowFailures = s.allowFailures;
  t.allowWarnings = s.allowWarnings;
  return MakeVerdictOptions(t, true);
}

}  // namespace

ImageComparison CompareImageFiles(const std::string& a, const std::string& b, const CompareSettings& settings) {
  return Translated([&] {
    if (!(settings.relEps > 0 && std::isfinite(settings.relEps))) throw UsageError("relEps must be a finite number > 0");
    const VerdictOptions vo = ToVerdictOptions(settings);
    const JudgedComparison j = CompareAndJudge(a, b, vo, settings.relEps);
    ImageComparison c;
    c.verdict = j.verdict.Name();
    c.pass = j.verdict.level == Verdict::Pass || j.verdict.level == Verdict::Warn;
    c.exitCode = j.verdict.ExitCode();
    c.reasons = j.verdict.Reasons();
    const DiffStats& d = j.result.stats;
    c.comparable = j.read && d.Comparable();
    if (c.comparable) {
      c.rmse = d.rmse, c.relMse = d.relMse, c.maxAbs = d.maxAbs, c.meanAbs = d.meanAbs, c.psnr = d.Psnr(vo.psnrPeak);
      c.maxX = d.maxX, c.maxY = d.maxY, c.maxChannel = d.maxC;
    }
    c.pixels = d.pixels;
    c.values = d.values;
    c.pixelsFailing = d.failing;
    c.pixelsWarning = d.warning;
    c.json = CompareJson(a, b, vo, j);
    return c;
  });
}

}  // namespace pbrtfilm
