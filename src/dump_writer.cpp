#include "dump_writer.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "errors.h"

namespace pbrtfilm {

DumpWriter::DumpWriter(const std::string& path, const Header& h)
    : path_(path), tmp_(path + ".tmp" + std::to_string(getpid())) {
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) throw InputError("output " + path + ": cannot create: " + std::strerror(errno));
  unsigned char b[48] = {};
  std::memcpy(b, "PBRTSMP\0", 8);
  const uint32_t version = 1, headerBytes = 48, color = uint32_t(h.color), reserved = 0;
  std::memcpy(b + 8, &version, 4);
  std::memcpy(b + 12, &headerBytes, 4);
  std::memcpy(b + 16, &h.fullResolution.x, 4);
  std::memcpy(b + 20, &h.fullResolution.y, 4);
  std::memcpy(b + 24, h.cropWindow.data(), 16);
  std::memcpy(b + 40, &color, 4);
  std::memcpy(b + 44, &reserved, 4);
  if (std::fwrite(b, 1, 48, f_) != 48) throw InputError("output " + path + ": write failed: " + std::strerror(errno));
}

DumpWriter::~DumpWriter() {
  if (f_) {
    std::fclose(f_);
    std::remove(tmp_.c_str());
  }
}

void DumpWriter::WriteBlock(uint32_t kind, const Record* recs, size_t n) {
  while (n > 0) {
    const uint32_t count = uint32_t(std::min<size_t>(n, 1u << 20));
    const uint32_t head[2] = {kind, count};
    if (std::fwrite(head, 4, 2, f_) != 2 || std::fwrite(recs, sizeof(Record), count, f_) != count)
      throw InputError("output " + path_ + ": write failed: " + std::strerror(errno));
    recs += count;
    n -= count;
  }
}

void DumpWriter::Close() {
  const bool ok = std::fflush(f_) == 0 && std::fclose(f_) == 0;
  f_ = nullptr;
  if (!ok || std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    std::remove(tmp_.c_str());
    throw InputError("output " + path_ + ": write failed: " + std::strerror(errno));
  }
}

}  // namespace pbrtfilm
