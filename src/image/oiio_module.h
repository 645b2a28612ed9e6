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

// Reads two images for compare (src/image/compare.h): the first three channels
// of each, as float, over the union of their data windows (pixels outside an
// image's data window read as 0); the display windows must agree.
struct PbrtfilmOiioInput {
  const char* name;        // for messages ("stdin", a path)
  const char* path;        // the file, or (data set) a name whose extension tells the format
  const void* data;        // when set: the image's bytes (a stream read into memory)
  unsigned long long size;
};
struct PbrtfilmOiioPairRequest {
  unsigned long long maxBytes;  // the memory it may use; beyond it, refused before the pixels are read
  void* pixelsA;                // std::vector<float>*: A's R, G, B over the union
  void* pixelsB;                // the same for B
};
struct PbrtfilmOiioPair {
  int fullWidth, fullHeight, channelsA, channelsB;
  int sameDataWindow;
  int roiX, roiY, roiW, roiH;  // the union of the data windows
};
// Returns 0 on success, 1 when an input cannot be read or the two cannot be
// compared (other display windows, fewer than 3 channels; message in err),
// 2 when an input is a partial film (a usage error).
typedef int (*PbrtfilmOiioReadPairFn)(const PbrtfilmOiioInput* a, const PbrtfilmOiioInput* b,
                                      const PbrtfilmOiioPairRequest* req, PbrtfilmOiioPair* out, char* err,
                                      size_t errLen);
int pbrtfilm_oiio_read_pair(const PbrtfilmOiioInput* a, const PbrtfilmOiioInput* b, const PbrtfilmOiioPairRequest* req,
                            PbrtfilmOiioPair* out, char* err, size_t errLen);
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
