#include "base/errors.h"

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

namespace {

// The length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no overlong
// form, no surrogate, nothing above U+10FFFF), or 0.
size_t Utf8Length(const std::string& s, size_t i) {
  auto at = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = at(i);
  if (c < 0x80) return 1;
  size_t n;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;  // overlong
    if (c == 0xED) hi = 0x9F;  // surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;  // overlong
    if (c == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + n > s.size() || at(i + 1) < lo || at(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if ((at(i + k) & 0xC0) != 0x80) return 0;
  return n;
}

}  // namespace

std::string QuotedText(const std::string& s, size_t maxChars) {
  std::string o;
  size_t shown = 0, i = 0;
  auto hex = [&](unsigned char c) {
    char b[8];
    std::snprintf(b, sizeof b, "\\x%02X", c);
    o += b;
  };
  for (; i < s.size() && shown < maxChars; ++shown) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '\n' || c == '\r' || c == '\t') {
      o += ' ';
      ++i;
      continue;
    }
    if (c < 0x20 || c == 0x7f) {
      hex(c);
      ++i;
      continue;
    }
    const size_t n = Utf8Length(s, i);
    if (n == 0) {
      hex(c);
      ++i;
      continue;
    }
    if (n == 3 && s.compare(i, 3, "\xEF\xBB\xBF") == 0)
      o += "\\uFEFF";
    else
      o.append(s, i, n);
    i += n;
  }
  return i < s.size() ? o + "..." : o;
}

}  // namespace pbrtfilm
