#include "tools/annotate.h"

#include "dump/dump_writer.h"
#include "base/errors.h"
#include "scene/pbrt_scene.h"
#include "dump/sample_reader.h"

namespace pbrtfilm {

namespace {

// Every record of `src` into `w`, block for block (a JSON dump: one block
// per run of records of a kind).
void CopyRecords(SampleSource& src, BinaryDumpWriter& w, uint64_t& samples, uint64_t& splats, uint64_t& blocks) {
  SampleChunk c;
  uint64_t block = 0;
  while (src.Next(c)) {
    for (const RecordSpan& sp : c.spans) {
      const RecordVector& v = sp.kind == 1 ? c.samples : c.splats;
      if (sp.json) {  // a JSON dump has no blocks: one per run of records
        w.WriteBlock(sp.kind, v.data() + sp.first, sp.count);
        blocks += sp.count > 0;
      } else {
        if (sp.block != block) {  // the input's block, with its own count
          w.BeginBlock(sp.kind, uint32_t(sp.blockRecords));
          block = sp.block;
          ++blocks;
        }
        w.WriteRecords(v.data() + sp.first, sp.count);
      }
    }
    samples += c.samples.size();
    splats += c.splats.size();
  }
}

}  // namespace

CompressResult CompressDump(const CompressOptions& o) {
  CompressResult res;
  ReaderOptions ro;
  const std::unique_ptr<SampleSource> src = OpenDump(o.input, ro);
  Header h = src->GetHeader();
  BinaryDumpWriter w(o.output, h, OutputOptions{o.fsync});
  if (o.level > 0) w.SetCompression(o.level);
  CopyRecords(*src, w, res.samples, res.splats, res.blocks);
  res.warnings = src->Stats().warnings;
  res.bytesIn = src->BytesRead();
  w.Close();
  return res;
}

AnnotateResult Annotate(const AnnotateOptions& o) {
  AnnotateResult res;
  const PbrtScene sc = ReadPbrtScene(o.scene);
  auto rec = std::make_shared<const RecordedSettings>(SettingsFromScene(sc, o.scene));
  res.settings = *rec;
  ReaderOptions ro;
  const std::unique_ptr<SampleSource> src = OpenDump(o.input, ro);
  Header h = src->GetHeader();
  if (sc.xresolution != h.fullResolution.x || sc.yresolution != h.fullResolution.y)
    throw InputError(o.scene + ": the scene's Film resolution " + std::to_string(sc.xresolution) + " x " +
                     std::to_string(sc.yresolution) + " differs from the dump's " + std::to_string(h.fullResolution.x) +
                     " x " + std::to_string(h.fullResolution.y) + " (" + o.input + "): not the scene it was rendered from");
  if (*rec->cropWindow != h.cropWindow) {
    const auto& a = *rec->cropWindow;
    const auto& b = h.cropWindow;
    throw InputError(o.scene + ": the scene's crop window " + FloatText(a[0]) + " " + FloatText(a[1]) + " " +
                     FloatText(a[2]) + " " + FloatText(a[3]) + " differs from the dump's " + FloatText(b[0]) + " " +
                     FloatText(b[1]) + " " + FloatText(b[2]) + " " + FloatText(b[3]) + " (" + o.input + ")");
  }
  if (h.settings) {
    res.replaced = FirstDifference(*h.settings, *rec);
    if (!res.replaced.empty() && !o.replace)
      throw InputError(o.input + ": the dump already records settings that differ from the scene's: " + res.replaced +
                       " (--replace writes the scene's instead)");
  }
  h.settings = rec;
  h.version = 2;
  BinaryDumpWriter w(o.output, h, OutputOptions{o.fsync});
  if (o.compress) w.SetCompression(o.compress);
  CopyRecords(*src, w, res.samples, res.splats, res.blocks);
  res.warnings = src->Stats().warnings;
  w.Close();
  return res;
}

}  // namespace pbrtfilm
