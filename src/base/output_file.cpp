#include "base/output_file.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "base/errors.h"

namespace pbrtfilm {

namespace {

// The signal cleanup registry: pointers to the temporary paths of the live
// OutputFiles (the strings are owned by them and outlive their slot). Read by
// the handler with plain atomic loads and unlink(), both async-signal-safe.
constexpr int kSlots = 1 << 14;
std::atomic<const char*> g_temps[kSlots];

int Register(const char* path) {
  for (int i = 0; i < kSlots; ++i) {
    const char* expected = nullptr;
    if (g_temps[i].compare_exchange_strong(expected, path)) return i;
  }
  return -1;  // full: the file is still removed on every path but a signal
}

void Unregister(int& slot) {
  if (slot >= 0) g_temps[slot].store(nullptr);
  slot = -1;
}

// The signals whose default action ends the process and that end a run.
constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP};
std::atomic<int> g_signalled{0};

// The first of the cleanup signals (on whichever thread it lands) removes
// every temporary file, then ends the process by its default action. A
// second one (`timeout` signals the child and then its process group; a
// user presses ^C twice) landing on another thread waits for the first to
// finish instead of killing the process halfway through the cleanup.
extern "C" void CleanupAndReraise(int sig) {
  if (g_signalled.exchange(sig) != 0)
    for (;;) ::pause();
  for (int i = 0; i < kSlots; ++i)
    if (const char* p = g_temps[i].load()) ::unlink(p);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  for (int s : kCleanupSignals) ::sigaction(s, &dfl, nullptr);
  sigset_t unblock;
  sigemptyset(&unblock);
  sigaddset(&unblock, sig);
  ::pthread_sigmask(SIG_UNBLOCK, &unblock, nullptr);
  ::raise(sig);
  ::_exit(128 + sig);  // not reached: the default action ends the process
}

std::string DirOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::atomic<unsigned> g_counter{0};

// The file a path names, its symbolic links followed (each one relative to
// the folder of the link), existing or not: an output that is a link is
// written where the link points, and the link stays a link.
std::string FollowLinks(const std::string& path) {
  std::string p = path;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::vector<char> buf(size_t(st.st_size > 0 ? st.st_size : 4096) + 1);
    const ssize_t n = ::readlink(p.c_str(), buf.data(), buf.size());
    if (n < 0 || size_t(n) >= buf.size()) return p;  // changed under us: the rename will tell
    const std::string link(buf.data(), size_t(n));
    p = link[0] == '/' ? link : DirOf(p) + "/" + link;
  }
  throw InputError("output " + path + ": too many levels of symbolic links");
}

constexpr size_t kBufferBytes = 1 << 20;

}  // namespace

void InstallSignalCleanup() {
  // A closed pipe is a write error (EPIPE), reported and cleaned up like a
  // full disk, not a silent death by SIGPIPE with temporary files left.
  ::signal(SIGPIPE, SIG_IGN);
  struct sigaction sa {};
  sa.sa_handler = CleanupAndReraise;
  sigemptyset(&sa.sa_mask);
  for (int s : kCleanupSignals) sigaddset(&sa.sa_mask, s);  // one handler at a time on a thread
  sa.sa_flags = 0;
  for (int sig : kCleanupSignals) {
    struct sigaction old {};
    // a signal ignored when we start (nohup, a background job) stays ignored
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaction(sig, &sa, nullptr);
  }
}

void GuardStandardDescriptors() {
  for (int fd = 0; fd <= 2; ++fd)
    if (fcntl(fd, F_GETFD) == -1 && errno == EBADF) {
      const int got = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
      if (got >= 0 && got != fd) {
        ::dup2(got, fd);
        ::close(got);
      }
    }
}

void FinishStdout() {
  errno = 0;
  const bool flushFailed = std::fflush(stdout) != 0;
  const int err = errno;
  if (flushFailed || std::ferror(stdout))
    throw InputError(std::string("standard output: write failed: ") +
                     (err ? std::strerror(err) : "an earlier write failed"));
}

OutputFile::OutputFile(const std::string& target, const OutputOptions& opts) : target_(target), opts_(opts) {
  if (target.empty()) throw UsageError("empty output path");
  if (target == "-") {
    std::fflush(stdout);  // what stdio already holds goes first
    fd_ = 1;
  } else {
    final_ = FollowLinks(target);
    struct stat st {};
    if (::stat(final_.c_str(), &st) == 0) {
      if (S_ISDIR(st.st_mode)) throw InputError("output " + target + ": is a directory");
      if (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)) {
        fd_ = ::open(target.c_str(), O_WRONLY | O_CLOEXEC);
        if (fd_ < 0) throw InputError("output " + target + ": cannot open: " + std::strerror(errno));
        ownsFd_ = true;
      } else if (!S_ISREG(st.st_mode)) {
        throw InputError("output " + target + ": exists and is neither a regular file, a FIFO nor a device");
      }
    }
    if (fd_ < 0) {
      const std::string dir = DirOf(final_);
      struct stat ds {};
      if (::stat(dir.c_str(), &ds) != 0 || !S_ISDIR(ds.st_mode))
        throw InputError("output " + target + ": folder " + dir + " does not exist");
      for (int attempt = 0; fd_ < 0; ++attempt) {
        tmp_ = dir + "/.pbrtfilm-" + std::to_string(getpid()) + "-" + std::to_string(g_counter++) + ".tmp";
        slot_ = Register(tmp_.c_str());  // before it exists: a signal right after the open still removes it
        fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd_ < 0) {
          const int err = errno;
          Unregister(slot_);
          if (err != EEXIST || attempt > 100) {
            tmp_.clear();
            throw InputError("output " + target + ": cannot create a file in " + dir + ": " + std::strerror(err));
          }
        }
      }
      ownsFd_ = true;
    }
  }
  buf_.reserve(kBufferBytes);
}

OutputFile::~OutputFile() {
  if (!committed_) Abandon();
}

void OutputFile::Fail(int err, const std::string& what) {
  SetError(err, what);
  ThrowIfFailed();
  throw InputError("output " + target_ + ": " + what);  // not reached
}

void OutputFile::SetError(int err, const std::string& what) {
  if (failed_) return;  // the first failure is the one to report
  failed_ = true;
  errno_ = err;
  errorWhat_ = what;
}

void OutputFile::ThrowIfFailed() const {
  if (!failed_) return;
  std::string msg = "output " + target_ + ": " + errorWhat_;
  if (errno_) msg += std::string(": ") + std::strerror(errno_);
  throw InputError(msg);
}

void OutputFile::RawWrite(const char* p, size_t n, int64_t offset) {
  while (n > 0) {
    const ssize_t k = offset >= 0 ? ::pwrite(fd_, p, n, offset) : ::write(fd_, p, n);
    if (k < 0) {
      if (errno == EINTR) continue;
      Fail(errno, "write failed");
    }
    if (k == 0) Fail(ENOSPC, "write failed");
    p += k;
    n -= size_t(k);
    if (offset >= 0) offset += k;
  }
}

void OutputFile::Flush() {
  ThrowIfFailed();
  if (buf_.empty() || InPlace()) return;  // a stream target is written whole at Commit
  RawWrite(buf_.data(), buf_.size(), InPlace() ? -1 : int64_t(flushed_));
  flushed_ += buf_.size();
  buf_.clear();
}

void OutputFile::Write(const void* data, size_t n) {
  ThrowIfFailed();
  if (fd_ < 0) Fail(EBADF, "write after close");
  const char* p = static_cast<const char*>(data);
  if (!InPlace() && buf_.size() + n > kBufferBytes) {
    Flush();
    if (n >= kBufferBytes) {  // large: straight from the caller's memory
      RawWrite(p, n, InPlace() ? -1 : int64_t(flushed_));
      flushed_ += n;
      pos_ += n;
      return;
    }
  }
  buf_.insert(buf_.end(), p, p + n);
  pos_ += n;
}

void OutputFile::WriteAt(const void* data, size_t n, uint64_t offset) {
  ThrowIfFailed();
  if (offset == pos_ && !InPlace()) return Write(data, n);  // an append: buffered
  if (InPlace()) {  // in memory until Commit
    if (offset + n > buf_.size()) buf_.resize(size_t(offset + n));
    std::memcpy(buf_.data() + offset, data, n);
    pos_ = std::max<uint64_t>(pos_, offset + n);
    return;
  }
  Flush();
  RawWrite(static_cast<const char*>(data), n, int64_t(offset));
  if (offset + n > pos_) pos_ = flushed_ = offset + n;
}

void OutputFile::Commit() {
  if (committed_) return;
  try {
    Flush();
    if (!InPlace()) {
      if (opts_.fsync && ::fsync(fd_) != 0) Fail(errno, "fsync failed");
      const int fd = fd_;
      fd_ = -1;
      ownsFd_ = false;
      if (::close(fd) != 0) Fail(errno, "close failed");
      if (::rename(tmp_.c_str(), final_.c_str()) != 0) Fail(errno, "cannot rename the finished file into place");
      Unregister(slot_);
      committed_ = true;
      if (opts_.fsync) {
        const std::string dir = DirOf(final_);
        const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        const bool ok = dfd >= 0 && ::fsync(dfd) == 0;
        const int err = errno;
        if (dfd >= 0) ::close(dfd);
        if (!ok) throw InputError("output " + target_ + ": fsync of folder " + dir + " failed: " + std::strerror(err));
      }
    } else {
      RawWrite(buf_.data(), buf_.size(), -1);
      buf_.clear();
      if (opts_.fsync && ::fsync(fd_) != 0 && errno != EINVAL && errno != EROFS) Fail(errno, "fsync failed");
      if (ownsFd_) {
        const int fd = fd_;
        fd_ = -1;
        ownsFd_ = false;
        if (::close(fd) != 0) Fail(errno, "close failed");
      }
      committed_ = true;
    }
  } catch (...) {
    if (!committed_) Abandon();
    throw;
  }
}

void OutputFile::Abandon() {
  if (ownsFd_ && fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ownsFd_ = false;
  if (!tmp_.empty() && !committed_ && !abandoned_) ::unlink(tmp_.c_str());
  abandoned_ = true;
  Unregister(slot_);
  buf_.clear();
}

namespace {

struct FileId {
  bool exists = false;
  dev_t dev = 0;
  ino_t ino = 0;
  std::string key;  // the real folder + name, for paths that do not exist yet
};

FileId Identify(const std::string& path, int stdFd) {
  FileId id;
  struct stat st {};
  if (path == "-") {
    if (fstat(stdFd, &st) == 0 && S_ISREG(st.st_mode)) {
      id.exists = true;
      id.dev = st.st_dev;
      id.ino = st.st_ino;
    }
    id.key = stdFd == 0 ? "<stdin>" : "<stdout>";
    return id;
  }
  if (::stat(path.c_str(), &st) == 0) {
    id.exists = true;
    id.dev = st.st_dev;
    id.ino = st.st_ino;
  }
  const std::string dir = DirOf(path);
  const auto slash = path.find_last_of('/');
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  char* real = ::realpath(dir.c_str(), nullptr);
  id.key = (real ? std::string(real) : dir) + "/" + name;
  std::free(real);
  return id;
}

bool Same(const FileId& a, const FileId& b) {
  if (a.exists && b.exists) return a.dev == b.dev && a.ino == b.ino;
  return a.key == b.key;
}

}  // namespace

void CheckOutputPaths(const std::vector<std::string>& inputs, const std::vector<NamedPath>& outputs) {
  std::vector<FileId> in;
  for (auto& p : inputs) in.push_back(Identify(p, 0));
  std::vector<FileId> out;
  for (auto& o : outputs) {
    if (o.path.empty()) throw UsageError(o.what + ": empty path");
    out.push_back(Identify(o.path, 1));
    struct stat st {};
    if (o.path != "-" && ::stat(o.path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
      throw UsageError(o.what + " " + o.path + " is a folder");
  }
  for (size_t i = 0; i < outputs.size(); ++i) {
    for (size_t j = 0; j < inputs.size(); ++j) {
      if (!in[j].exists || !out[i].exists) continue;  // an output that does not exist yet is no input
      if (in[j].dev == out[i].dev && in[j].ino == out[i].ino)
        throw UsageError(outputs[i].what + " " + outputs[i].path + " is also an input" +
                         (inputs[j] == outputs[i].path ? std::string() : " (" + (inputs[j] == "-" ? std::string("standard input") : inputs[j]) + ")") +
                         "; refusing to overwrite it");
    }
    for (size_t j = 0; j < i; ++j) {
      if (outputs[i].path == "-" && outputs[j].path == "-")
        throw UsageError(outputs[i].what + " and " + outputs[j].what + " cannot both go to standard output");
      if (outputs[i].path != "-" && outputs[j].path != "-" && Same(out[i], out[j]))
        throw UsageError(outputs[i].what + " " + outputs[i].path + " is the same file as " + outputs[j].what + " " +
                         outputs[j].path);
    }
  }
}

}  // namespace pbrtfilm
