// The C interface of the OpenImageIO output module (libpbrtfilm_oiio.so).
//
// OpenImageIO links some 260 shared libraries (codecs, GDAL, DICOM, OpenCV...),
// whose dynamic loading at every process start costs more than reconstructing
// a small dump (bench/NOTES.md, "OpenImageIO loaded on demand"). pbrtfilm therefore writes EXR with OpenEXR and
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

// Where the module's writer puts the bytes: every byte goes through `write`
// (pbrtfilm's checked OutputFile), so no write error can be lost inside
// OpenImageIO. `write` stores n bytes at `offset` and returns 0, or nonzero
// after a failure (which the caller has recorded).
struct PbrtfilmOiioSink {
  void* ctx;
  int (*write)(void* ctx, const void* data, size_t n, unsigned long long offset);
  const char* name;  // for messages and the format's own use
};

// Writes `img` as `format` ("png", "tiff", "hdr") through `sink`. Returns 0 on
// success, else writes a message into err.
typedef int (*PbrtfilmOiioWriteFn)(const char* format, const PbrtfilmOiioSink* sink, const PbrtfilmOiioImage* img,
                                   char* err, size_t errLen);
int pbrtfilm_oiio_write(const char* format, const PbrtfilmOiioSink* sink, const PbrtfilmOiioImage* img, char* err,
                        size_t errLen);

// Error metrics between two images over the union of their data windows
// (pixels outside a data window count as 0), first three channels.
struct PbrtfilmOiioCompareRequest {
  double relEps;                // relMSE = mean((A-B)^2 / (B^2 + relEps))
  double psnrPeak;              // PSNR = 20 log10(peak / RMSE)
  double thresholds[2];         // count the pixels whose largest |A-B| exceeds each (< 0: not counted)
  unsigned long long maxBytes;  // the memory it may use; beyond it, refused before the pixels are read
  void* diff;                   // when set, a std::vector<float>* that receives |A-B| * diffScale, RGB
  double diffScale;
};
struct PbrtfilmOiioCompare {
  double meanAbs, rmse, psnr, maxAbs, relMse;
  // Values that are NaN or +-Inf in A (the image tested) or B (the reference),
  // and those non-finite in A where B is finite or of another class: the
  // metrics above are over the values finite in both.
  long long nanA, infA, nanB, infB, nonfiniteMismatch;
  long long over[2];  // pixels over thresholds[0], [1]
  int maxX, maxY, maxC;
  long long values, pixels;
  int fullWidth, fullHeight, channels, channelsA, channelsB;
  int sameDataWindow;
  int roiX, roiY, roiW, roiH;  // the union of the data windows (the diff image's window)
};
// Returns 0 on success, 1 on an error (message in err), 2 when an input
// cannot be compared as an image (a partial film: a usage error).
typedef int (*PbrtfilmOiioCompareFn)(const char* a, const char* b, const PbrtfilmOiioCompareRequest* req,
                                     PbrtfilmOiioCompare* out, char* err, size_t errLen);
int pbrtfilm_oiio_compare(const char* a, const char* b, const PbrtfilmOiioCompareRequest* req,
                          PbrtfilmOiioCompare* out, char* err, size_t errLen);
}

// pbrtfilm info IMAGE: the statistics of an image (as oiiotool --stats) as a
// JSON document of schema pbrtfilm-image-info/1 (docs/STATS.md), into `json`
// (a std::string*). Returns 0 on success; 1 on an error (message in err: an
// unreadable image, or one larger than maxBytes as float); 3 when OpenImageIO
// cannot open the file as an image at all (the caller reports it as a dump).
extern "C" {
typedef int (*PbrtfilmOiioImageInfoFn)(const char* path, unsigned long long maxBytes, void* json, char* err,
                                       size_t errLen);
int pbrtfilm_oiio_image_info(const char* path, unsigned long long maxBytes, void* json, char* err, size_t errLen);
}
