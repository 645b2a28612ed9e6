// pbrtfilm info IMAGE: the statistics of an image (EXR, PFM, and whatever
// OpenImageIO reads), as oiiotool --stats gives them: size, data and display
// windows, channels, min/max/mean per channel, NaN/Inf counts, metadata.
// Schema pbrtfilm-image-info/1 (docs/STATS.md).
#pragma once
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace pbrtfilm {

// Whether `path` is to be read as a sample dump: stdin ("-"), anything that
// is not a regular file (a FIFO is judged by the dump reader on its first
// bytes), and a file that starts like a dump (the binary magic "PBRTSMP\0",
// JSON's '{' after white space or a byte order mark) or is compressed (the
// dump reader says how to read it). Throws nothing: an unreadable file is
// left to the dump reader's error.
bool LooksLikeDump(const std::string& path);

// The image's statistics (pbrtfilm-image-info/1), or nothing when
// OpenImageIO cannot open the file as an image. Throws InputError naming the
// file when it is an image that cannot be read (or would not fit in memory).
std::optional<nlohmann::json> ReadImageInfo(const std::string& path);

// The report as text, one "key: value" line each, a table of the channels.
std::string ImageInfoText(const nlohmann::json& info);

}  // namespace pbrtfilm
