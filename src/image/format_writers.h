// The writers that the format table (AllFormats, image_writer.cpp) points
// at, one file each: write_exr.cpp (OpenEXR), write_pfm.cpp (pbrt-v3's PFM
// layout), write_oiio.cpp (PNG, TIFF, HDR through the OpenImageIO module).
// Each gets the image already scaled by --exposure and the metadata with the
// display options; the options have been checked (ValidateWriteOptions).
#pragma once
#include <vector>

#include "image/image_writer.h"

namespace pbrtfilm {

void WriteExrImage(OutputFile& out, ImageFormat fmt, const Image& img, const WriteOptions& opts, const Metadata& md,
                   const ExtraChannels& extra, WriteStats& st);
void WriteExrBands(OutputFile& out, Point2i fullResolution, const Bounds2i& dataWindow, const RowSource& rows,
                   const WriteOptions& opts, const Metadata& md, WriteStats& st);
void WritePfmImage(OutputFile& out, ImageFormat fmt, const Image& img, const WriteOptions& opts, const Metadata& md,
                   const ExtraChannels& extra, WriteStats& st);
void WritePfmBands(OutputFile& out, Point2i fullResolution, const Bounds2i& dataWindow, const RowSource& rows,
                   const WriteOptions& opts, const Metadata& md, WriteStats& st);
void WriteOiioImage(OutputFile& out, ImageFormat fmt, const Image& img, const WriteOptions& opts, const Metadata& md,
                    const ExtraChannels& extra, WriteStats& st);

// Throws UsageError for an unknown --exr-compression name.
void CheckExrCompression(const std::string& name);

// R, G, B and then each extra channel, interleaved per pixel (nch = 3 + extra.size()).
std::vector<float, DefaultInitAllocator<float>> InterleaveChannels(const Image& img, const ExtraChannels& extra);

}  // namespace pbrtfilm
