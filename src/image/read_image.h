// pbrtfilm's own reading of the two float formats it writes natively: EXR
// (through OpenEXR) and PFM. --reference reads its image so, and compare
// reads EXR and PFM inputs so when it can (compare.h): OpenImageIO, with its
// 260 libraries to load, is only asked for other formats and for files this
// reader declines.
#pragma once
#include <memory>
#include <string>

#include "base/geometry.h"
#include "image/image.h"

namespace pbrtfilm {

enum class FloatImageFormat { Exr, Pfm };

// The format a file's first bytes announce, or false when neither.
bool SniffFloatImage(const char* bytes, size_t n, FloatImageFormat* format);

// An EXR or PFM file, its header read on construction; its pixels are read by
// ReadRgb, so that a caller can check the header (sizes, memory) first.
// Every error throws CannotJudgeError "NAME: reason".
class FloatImageFile {
 public:
  // `bytes`, when not null, is the whole file (a stream read into memory),
  // else the file at `path` is read. `name` is the input's name in messages,
  // `noun` what it is ("NAME: cannot read the NOUN: reason").
  FloatImageFile(const std::string& name, const std::string& path, const std::string* bytes = nullptr,
                 const std::string& noun = "image");
  ~FloatImageFile();
  FloatImageFile(const FloatImageFile&) = delete;
  FloatImageFile& operator=(const FloatImageFile&) = delete;

  FloatImageFormat format() const { return format_; }
  Point2i displayOrigin() const { return displayOrigin_; }  // EXR's display window min; PFM: (0, 0)
  Point2i fullResolution() const { return full_; }          // the display window's size
  Bounds2i dataWindow() const { return data_; }
  int channels() const { return channels_; }                // every channel of the file
  // R, G, B are there: EXR channels named R, G, B (no layer), each half or
  // float; a colour PFM ("PF").
  bool HasRgb() const { return hasRgb_; }
  // PFM's scale line: its sign is the byte order (negative: little-endian);
  // OpenImageIO also multiplies the values by its magnitude. EXR: 1.
  double pfmScale() const;
  // An EXR string attribute, or "" (PFM, absent, another type).
  std::string StringAttribute(const std::string& key) const;
  // R, G, B over the data window, as float (EXR half values widened exactly).
  // PFM rows (stored bottom to top) come top to bottom. Needs HasRgb().
  Image ReadRgb();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string name_, noun_;
  FloatImageFormat format_ = FloatImageFormat::Exr;
  Point2i displayOrigin_, full_;
  Bounds2i data_;
  int channels_ = 0;
  bool hasRgb_ = false;
};

}  // namespace pbrtfilm
