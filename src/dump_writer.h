// Writes sample dumps in the binary v1 format (shared/SAMPLE_FORMAT.md), as a
// stream of blocks; the file appears under its name only when Close succeeds.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "samples.h"

namespace pbrtfilm {

class DumpWriter {
 public:
  DumpWriter(const std::string& path, const Header& h);
  ~DumpWriter();
  DumpWriter(const DumpWriter&) = delete;
  DumpWriter& operator=(const DumpWriter&) = delete;
  // One block of `kind` (1 samples, 2 splats); empty blocks are skipped.
  void WriteBlock(uint32_t kind, const Record* recs, size_t n);
  void Close();  // flush, close, rename into place; throws InputError on failure

 private:
  std::string path_, tmp_;
  FILE* f_ = nullptr;
};

}  // namespace pbrtfilm
