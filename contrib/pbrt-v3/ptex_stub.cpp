// Replaces pbrt-v3's src/textures/ptex.cpp when pbrt-v3 is built against
// Debian's libraries (build-pbrt-v3.sh): Debian has no Ptex. A "ptex"
// texture is reported as unsupported and no texture is made (pbrt's
// MakeFloatTexture / MakeSpectrumTexture then hold a null texture, as for an
// unknown texture name).
#include "textures/ptex.h"

#include "error.h"
#include "paramset.h"

namespace pbrt {

namespace {
void ReportNoPtex(const TextureParams &tp) {
    const std::string file = tp.FindFilename("filename", "");
    Error("\"ptex\" texture \"%s\": this pbrt-v3 was built without Ptex "
          "(pbrtfilm contrib/pbrt-v3/build-pbrt-v3.sh); no texture made",
          file.c_str());
}
}  // namespace

PtexTexture<Float> *CreatePtexFloatTexture(const Transform &,
                                           const TextureParams &tp) {
    ReportNoPtex(tp);
    return nullptr;
}

PtexTexture<Spectrum> *CreatePtexSpectrumTexture(const Transform &,
                                                 const TextureParams &tp) {
    ReportNoPtex(tp);
    return nullptr;
}

}  // namespace pbrt
