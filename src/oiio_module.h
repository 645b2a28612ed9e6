// The C interface of the OpenImageIO output module (libpbrtfilm_oiio.so).
//
// OpenImageIO links ~260 shared libraries (codecs, GDAL, DICOM, OpenCV...),
// which costs ~0.35 s of dynamic loading at every process start, more than
// reconstructing a small dump. pbrtfilm therefore writes EXR with OpenEXR and
// PFM itself, and loads OpenImageIO with dlopen only when an image goes to a
// format that needs it (PNG, TIFF, HDR).
#pragma once
#include <cstddef>

extern "C" {

struct PbrtfilmOiioImage {
  int width, height, x, y, fullWidth, fullHeight, channels;
  const char* const* channelNames;
  int isUint8;  // 1: data is uint8, else float
  const void* data;
  int nStrings;
  const char* const* stringKeys;
  const char* const* stringValues;
  int nFloats;
  const char* const* floatKeys;
  const float* floatValues;
};

// Writes `img` as `format` ("png", "tiff", "hdr") to `path`. Returns 0 on
// success, else writes a message into err.
typedef int (*PbrtfilmOiioWriteFn)(const char* format, const char* path, const PbrtfilmOiioImage* img, char* err,
                                   size_t errLen);
int pbrtfilm_oiio_write(const char* format, const char* path, const PbrtfilmOiioImage* img, char* err, size_t errLen);

// Error metrics between two images over the union of their data windows
// (pixels outside a data window count as 0), first three channels.
struct PbrtfilmOiioCompare {
  double meanAbs, rmse, psnr, maxAbs, relMse;
  int maxX, maxY, maxC;
  long long values;
  int fullWidth, fullHeight, channels;
  int sameDataWindow;
};
typedef int (*PbrtfilmOiioCompareFn)(const char* a, const char* b, double relEps, PbrtfilmOiioCompare* out, char* err,
                                     size_t errLen);
int pbrtfilm_oiio_compare(const char* a, const char* b, double relEps, PbrtfilmOiioCompare* out, char* err,
                          size_t errLen);
}
