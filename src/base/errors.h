// Errors carry where they happened, so a user can find the bad byte:
//   "dump.bin:1048: block 3: unknown kind 7, expected 1 or 2"
//   "scene.json: samples[12].L: expected an array of 3 numbers, found string"
// Exit codes (apps/cli/main.cpp): 0 success, 1 bad input or I/O, 2 usage, 3 a verdict failed (beyond a
// threshold), 4 cannot judge (src/image/verdict.h).
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace pbrtfilm {

// 3: a verdict (compare, reconstruct --reference) failed: the images differ beyond a threshold.
// 4: no verdict could be given: an image unreadable, of another size, nothing comparable.
enum ExitCode : int { kExitOk = 0, kExitInput = 1, kExitUsage = 2, kExitDiffer = 3, kExitCannotJudge = 4 };

// Bad input data or a failed read/write.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  // file:offset: message
  static InputError AtOffset(const std::string& file, uint64_t offset, const std::string& msg);
  // file: path: message   (JSON path such as samples[12].L)
  static InputError AtPath(const std::string& file, const std::string& path, const std::string& msg);
};

// A record refused by a validity policy set to "error". Thrown where the
// record is classified (which knows its kind and index), completed with the
// file and byte offset (or JSON path) by the pipeline, which knows the chunk.
class PolicyError : public InputError {
 public:
  PolicyError(const std::string& msg, uint32_t recordKind, size_t index)
      : InputError(msg), kind(recordKind), indexInChunk(index) {}
  uint32_t kind;        // 1 camera sample, 2 splat
  size_t indexInChunk;  // in the chunk's samples or splats
};

// An image that was to be judged (compare's A or B, a --reference) cannot be:
// unreadable, of another size, without R, G, B. Exit 4, not 1.
class CannotJudgeError : public InputError {
 public:
  using InputError::InputError;
};

// Bad options or contradictory arguments.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A float in messages and reports: the shortest decimal that reads back as
// the same float ("0.0625", "1e-30", "inf"), so a figure can be read back.
std::string FloatText(float v);

// Text from an input (a scene's token, a partial film's attribute) as a
// message quotes it: at most `maxChars` characters on one line, valid UTF-8
// whatever the bytes: control characters and bytes that are not well-formed
// UTF-8 (overlong forms and surrogates included) shown as \xHH, a byte order
// mark as \uFEFF, line breaks and tabs as spaces; "..." when cut.
std::string QuotedText(const std::string& s, size_t maxChars = 60);

}  // namespace pbrtfilm
