#include "errors.h"

namespace pbrtfilm {

InputError InputError::AtOffset(const std::string& file, uint64_t offset, const std::string& msg) {
  return InputError(file + ":" + std::to_string(offset) + ": " + msg);
}

InputError InputError::AtPath(const std::string& file, const std::string& path, const std::string& msg) {
  return InputError(file + ": " + (path.empty() ? std::string("(top level)") : path) + ": " + msg);
}

}  // namespace pbrtfilm
