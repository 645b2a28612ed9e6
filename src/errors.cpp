#include "errors.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>

namespace pbrtfilm {

InputError InputError::AtOffset(const std::string& file, uint64_t offset, const std::string& msg) {
  return InputError(file + ":" + std::to_string(offset) + ": " + msg);
}

InputError InputError::AtPath(const std::string& file, const std::string& path, const std::string& msg) {
  return InputError(file + ": " + (path.empty() ? std::string("(top level)") : path) + ": " + msg);
}

std::string FloatText(float v) {
  char buf[64];
  for (int p = 1; p <= 9; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, double(v));
    if (std::strtof(buf, nullptr) == v) break;
  }
  // a whole number below 2^24 in full ("2000", not "2e+03")
  if (std::strchr(buf, 'e') && std::fabs(v) < 16777216.f && v == std::trunc(v))
    std::snprintf(buf, sizeof buf, "%.0f", double(v));
  return buf;
}

}  // namespace pbrtfilm
