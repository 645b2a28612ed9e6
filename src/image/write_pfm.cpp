// PFM in pbrt-v3's layout (WriteImagePFM, imageio.cpp 437-480): "PF", the
// size, -1 (little endian), float R, G, B rows from the bottom to the top,
// the crop region only. It keeps no metadata.
#include <algorithm>
#include <cstdio>

#include "image/format_writers.h"

namespace pbrtfilm {

namespace {

void WritePfmHeader(OutputFile& out, int width, int height) {
  char head[64];
  const int n = std::snprintf(head, sizeof head, "PF\n%d %d\n%f\n", width, height, -1.0);
  out.Write(head, size_t(n));
}

}  // namespace

void WritePfmImage(OutputFile& out, ImageFormat, const Image& img, const WriteOptions&, const Metadata&,
                   const ExtraChannels&, WriteStats&) {
  const int w = img.Width(), h = img.Height();
  WritePfmHeader(out, w, h);
  for (int y = h - 1; y >= 0; --y) out.Write(img.rgb.data() + size_t(y) * size_t(w) * 3, sizeof(float) * size_t(w) * 3);
}

void WritePfmBands(OutputFile& out, Point2i, const Bounds2i& dw, const RowSource& rows, const WriteOptions&,
                   const Metadata&, WriteStats&) {
  const int w = dw.Width(), h = dw.Height();
  const size_t rowFloats = size_t(w) * 3;
  const int bandRows = BandRows(w, h);
  std::vector<float> band(rowFloats * size_t(bandRows));
  WritePfmHeader(out, w, h);
  for (int y1 = dw.pMax.y; y1 > dw.pMin.y;) {  // the bands from the bottom, each written bottom row first
    const int y0 = std::max(dw.pMin.y, y1 - bandRows);
    rows(y0, y1, band.data());
    for (int y = y1 - 1; y >= y0; --y) out.Write(band.data() + size_t(y - y0) * rowFloats, sizeof(float) * rowFloats);
    y1 = y0;
  }
}

}  // namespace pbrtfilm
