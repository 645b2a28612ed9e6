// Every file pbrtfilm writes goes through OutputFile, so that exit status 0
// means the file is complete and true, and a failure leaves the old file at
// the target byte-identical and no temporary file behind:
//   - the data goes to a temporary file beside the target (same folder, so the
//     rename is atomic), created when the OutputFile is constructed, i.e. before
//     the work: a folder that cannot be written to fails at once;
//   - every write is checked to its last byte (short writes are continued,
//     EINTR retried); the first failure is kept and reported with the path and
//     the OS reason (ENOSPC, EDQUOT, EIO, EFBIG...);
//   - Commit() optionally fsyncs the file, closes it (checked), renames it over
//     the target and optionally fsyncs the folder (--fsync: durable across a
//     power loss);
//   - the temporary names are registered with a signal handler
//     (InstallSignalCleanup) that unlinks them on SIGINT, SIGTERM and SIGHUP and
//     then re-raises the signal, so the exit status still says "killed".
// The temporary name does not contain the target's name (".pbrtfilm-PID-N.tmp"),
// so any target whose name is legal gets a legal temporary name.
//
// Targets that are not regular files are written in place: "-" (standard
// output), an existing FIFO or character device; there is nothing to rename
// and nothing to remove. Their bytes are held in memory and written whole at
// Commit, so seeking writers (OpenEXR's line offsets, TIFF) work there too and
// a run that fails writes nothing to the stream.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pbrtfilm {

struct OutputOptions {
  bool fsync = false;  // fsync the file before the rename and the folder after it
};

class OutputFile {
 public:
  // Opens the temporary file (or the stream target). Throws InputError naming
  // `target` if it cannot be created.
  explicit OutputFile(const std::string& target, const OutputOptions& opts = {});
  ~OutputFile();  // removes the temporary file unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::string& Target() const { return target_; }
  // The file being written (the temporary one, or the target itself).
  const std::string& WritingPath() const { return tmp_.empty() ? target_ : tmp_; }
  bool InPlace() const { return tmp_.empty(); }  // stdout, FIFO or device
  int Fd() const { return fd_; }

  // Appends (buffered). Throws InputError on failure.
  void Write(const void* data, size_t n);
  void Write(const std::string& s) { Write(s.data(), s.size()); }
  // Writes at an absolute offset, for seeking writers (OpenEXR's line offset
  // table, TIFF): an append when offset is Position(), else unbuffered after
  // a flush.
  void WriteAt(const void* data, size_t n, uint64_t offset);
  // Bytes appended so far (the offset of the next Write).
  uint64_t Position() const { return pos_; }

  // Records a failure seen by a writer that reports errors itself (OpenEXR in
  // a destructor, OpenImageIO); Commit() then throws it.
  void SetError(int err, const std::string& what);
  bool Failed() const { return failed_; }
  // Throws the recorded failure, if any.
  void ThrowIfFailed() const;

  // Flushes, checks, closes and renames into place. Throws InputError; on any
  // failure the temporary file is removed and the target is left as it was.
  void Commit();
  // Gives up: removes the temporary file (idempotent).
  void Abandon();

 private:
  void Flush();
  void RawWrite(const char* p, size_t n, int64_t offset);  // offset < 0: append at the fd position
  [[noreturn]] void Fail(int err, const std::string& what);

  std::string target_, tmp_;
  std::string final_;  // what the temporary file is renamed onto: target_, its symbolic links followed
  OutputOptions opts_;
  int fd_ = -1;
  bool ownsFd_ = false;
  bool failed_ = false, committed_ = false, abandoned_ = false;
  int errno_ = 0;
  std::string errorWhat_;
  int slot_ = -1;  // in the signal cleanup registry
  std::vector<char> buf_;
  uint64_t pos_ = 0, flushed_ = 0;
};

// One output of a command: what it is ("output", "--stats-json", "shard") and its path.
struct NamedPath {
  std::string what, path;
};
// Checks, before any work, that no output is an input (the same file, also
// through symlinks and hard links, and stdin's file when stdin is redirected
// from one), that no two outputs are the same file, and that no output is a
// folder. "-" is standard output (or standard input among the inputs).
// Throws UsageError naming both. Writability is checked by opening the
// OutputFiles, also before the work.
void CheckOutputPaths(const std::vector<std::string>& inputs, const std::vector<NamedPath>& outputs);

// Installs handlers for SIGINT, SIGTERM and SIGHUP that unlink every
// registered temporary file and re-raise the signal with its default action.
void InstallSignalCleanup();

// Standard output is a file too: flushes it and throws InputError ("standard
// output: No space left on device") if any write to it failed.
void FinishStdout();

// Makes sure file descriptors 0, 1 and 2 are open (a closed one is opened on
// /dev/null read-only), so no output file is ever opened as fd 1 and a write to
// a closed standard output fails (EBADF) instead of going into a file.
void GuardStandardDescriptors();

}  // namespace pbrtfilm
