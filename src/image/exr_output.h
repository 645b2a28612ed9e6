// OpenEXR output through a checked OutputFile: every byte OpenEXR writes,
// including the line offset table it writes from its destructor (where it
// swallows errors), goes through the OutputFile, which keeps the first failure
// for Commit() to report.
#pragma once
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>

#include "base/output_file.h"

namespace pbrtfilm {

// Writes every scanline of `header`'s data window from `fb`, with `threads`
// OpenEXR worker threads (0: none). Throws InputError naming the target.
void WriteExr(OutputFile& out, const Imf::Header& header, const Imf::FrameBuffer& fb, int threads);

}  // namespace pbrtfilm
