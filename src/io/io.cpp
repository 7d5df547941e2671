// Buffered input and output with every call checked; output renamed into place on commit
// (rtw/io/io.hpp).
#include "rtw/io/io.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <utility>

#include "rtw/error.hpp"
#include "rtw/io/tempdir.hpp"

namespace rtw {
namespace {

constexpr std::size_t kBufferBytes = 1 << 20;

bool is_stdio(const std::string& path) {
  return path.empty() || path == "-";
}

std::string errno_text() {
  return std::strerror(errno);
}

// The temporary output files and folders of this process, for the signal handler: fixed
// storage and lock-free flags, because a handler may only call async-signal-safe functions
// (unlink, raise, and the plain system calls of remove_tree_at).
constexpr int kMaxTemps = 16;
char g_temp_paths[kMaxTemps][PATH_MAX];
std::atomic<bool> g_temp_used[kMaxTemps], g_temp_is_dir[kMaxTemps];
static_assert(std::atomic<bool>::is_always_lock_free);

// Removes the folder `name` (relative to the folder `parent`) and everything in it, up to
// `depth` levels of subfolders, with system calls only: no allocation, no opendir. Read again
// from the start while a pass removes something (removing entries while reading may skip some,
// and other threads may still be adding files), at most 64 times. True if the folder is gone.
bool remove_tree_at(int parent, const char* name, int depth) {
  const int fd = ::openat(parent, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return false;
  alignas(struct dirent64) char buf[4096];
  bool removed = true;
  for (int pass = 0; removed && pass < 64; ++pass) {
    removed = false;
    ::lseek(fd, 0, SEEK_SET);
    for (ssize_t n; (n = ::getdents64(fd, buf, sizeof buf)) > 0;)
      for (ssize_t off = 0; off < n;) {
        const auto* d = reinterpret_cast<const struct dirent64*>(buf + off);
        off += d->d_reclen;
        if (std::strcmp(d->d_name, ".") == 0 || std::strcmp(d->d_name, "..") == 0) continue;
        if (::unlinkat(fd, d->d_name, 0) == 0 ||
            (depth > 0 && remove_tree_at(fd, d->d_name, depth - 1)))
          removed = true;
      }
  }
  ::close(fd);
  return ::unlinkat(parent, name, AT_REMOVEDIR) == 0;
}

// SIGINT, SIGTERM, SIGHUP: remove every temporary output file and folder, then die of the same
// signal with the default action, so the parent sees 128 + signal (as coreutils' sort and split
// do).
extern "C" void remove_temps_and_die(int sig) {
  for (int i = 0; i < kMaxTemps; ++i)
    if (g_temp_used[i].load()) {
      if (g_temp_is_dir[i].load())
        remove_tree_at(AT_FDCWD, g_temp_paths[i], 4);
      else
        ::unlink(g_temp_paths[i]);
    }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install_signal_handlers() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    ::sigaction(sig, nullptr, &old);
    if (old.sa_handler == SIG_IGN) continue;  // ignored by the parent (nohup): stay so
    struct sigaction sa {};
    sa.sa_handler = remove_temps_and_die;
    ::sigemptyset(&sa.sa_mask);
    for (int s : {SIGINT, SIGTERM, SIGHUP}) ::sigaddset(&sa.sa_mask, s);
    ::sigaction(sig, &sa, nullptr);
  }
}

// A slot of the registry holding `path`, or -1 when all are taken (then only an orderly exit
// removes the file).
int register_temp(const std::string& path, bool is_dir = false) {
  install_signal_handlers();
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kMaxTemps; ++i) {
    if (g_temp_used[i].load()) continue;
    std::memcpy(g_temp_paths[i], path.c_str(), path.size() + 1);
    g_temp_is_dir[i].store(is_dir);
    g_temp_used[i].store(true);  // after the path is complete
    return i;
  }
  return -1;
}

void unregister_temp(int slot) {
  if (slot >= 0) g_temp_used[slot].store(false);
}

}  // namespace

std::string Input::name_of(const std::string& path) {
  return is_stdio(path) ? "stdin" : path;
}

Input::Input(const std::string& path) : buffer_(kBufferBytes) {
  if (is_stdio(path)) {
    fd_ = STDIN_FILENO;
    name_ = name_of(path);
    struct stat st {};
    if (::fstat(fd_, &st) == 0 && S_ISDIR(st.st_mode)) throw DataError(name_, "is a directory");
    return;
  }
  name_ = path;
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw DataError(name_, "cannot open: " + errno_text());
  owns_fd_ = true;
  struct stat st {};
  if (::fstat(fd_, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd_);
    throw DataError(name_, "is a directory");
  }
}

Input::~Input() {
  if (owns_fd_) ::close(fd_);
}

bool Input::fill() {
  if (eof_) return false;
  if (begin_ == end_) begin_ = end_ = 0;
  if (end_ == buffer_.size()) {  // compact to make room
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  for (;;) {
    ssize_t got = ::read(fd_, buffer_.data() + end_, buffer_.size() - end_);
    if (got > 0) {
      end_ += static_cast<std::size_t>(got);
      return true;
    }
    if (got == 0) {
      eof_ = true;
      return false;
    }
    if (errno != EINTR) throw DataError(name_, "read failed: " + errno_text());
  }
}

std::size_t Input::read(void* dst, std::size_t n) {
  auto* out = static_cast<char*>(dst);
  std::size_t done = 0;
  while (done < n) {
    if (begin_ == end_) {
      // Large reads bypass the buffer.
      if (n - done >= buffer_.size() && !eof_) {
        ssize_t got = ::read(fd_, out + done, n - done);
        if (got > 0) {
          done += static_cast<std::size_t>(got);
          continue;
        }
        if (got == 0)
          eof_ = true;
        else if (errno != EINTR)
          throw DataError(name_, "read failed: " + errno_text());
        continue;
      }
      if (!fill()) break;
    }
    std::size_t take = std::min(n - done, end_ - begin_);
    std::memcpy(out + done, buffer_.data() + begin_, take);
    begin_ += take;
    done += take;
  }
  offset_ += done;
  return done;
}

bool Input::read_line(std::string& line, std::size_t max_bytes, bool strip_cr) {
  line.clear();
  bool any = false;
  for (;;) {
    if (begin_ == end_ && !fill()) {
      if (!any) return false;
      break;
    }
    any = true;
    const char* start = buffer_.data() + begin_;
    const auto* nl = static_cast<const char*>(std::memchr(start, '\n', end_ - begin_));
    std::size_t take = nl ? static_cast<std::size_t>(nl - start) : end_ - begin_;
    if (line.size() + take > max_bytes)
      throw DataError(name_, "line longer than " + std::to_string(max_bytes) + " bytes");
    line.append(start, take);
    begin_ += take + (nl ? 1 : 0);
    offset_ += take + (nl ? 1 : 0);
    if (nl) break;
  }
  if (strip_cr && !line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

Output::Output(const std::string& path) : buffer_(kBufferBytes) {
  if (is_stdio(path)) {
    fd_ = STDOUT_FILENO;
    name_ = "stdout";
    return;
  }
  name_ = path;
  // A device or a FIFO (/dev/null, a named pipe) is written as it is: renaming a temporary
  // file onto it would replace the device node.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    if (S_ISDIR(st.st_mode)) throw DataError(name_, "is a directory");
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) throw DataError(name_, "cannot open: " + errno_text());
    owns_fd_ = true;
    return;
  }
  is_file_ = true;
  temp_path_ = path + ".tmp.XXXXXX";
  fd_ = ::mkostemp(temp_path_.data(), O_CLOEXEC);
  if (fd_ < 0) throw DataError(name_, "cannot create: " + errno_text());
  temp_slot_ = register_temp(temp_path_);
}

Output::~Output() {
  if (is_file_ && !committed_) {
    ::close(fd_);
    ::unlink(temp_path_.c_str());
  } else if (owns_fd_ && !committed_) {
    ::close(fd_);
  }
  unregister_temp(temp_slot_);
}

void Output::flush() {
  std::size_t done = 0;
  while (done < used_) {
    ssize_t put = ::write(fd_, buffer_.data() + done, used_ - done);
    if (put < 0) {
      if (errno == EINTR) continue;
      used_ = 0;
      throw DataError(name_, "write failed: " + errno_text());
    }
    done += static_cast<std::size_t>(put);
  }
  used_ = 0;
}

void Output::write(const void* src, std::size_t n) {
  const auto* in = static_cast<const char*>(src);
  while (n > 0) {
    if (used_ == buffer_.size()) flush();
    std::size_t take = std::min(n, buffer_.size() - used_);
    std::memcpy(buffer_.data() + used_, in, take);
    used_ += take;
    in += take;
    n -= take;
  }
}

void Output::commit() {
  if (committed_) return;
  flush();
  if (!is_file_) {
    // Some file systems report a failed write only at close; stdout is closed too.
    committed_ = true;
    if (::close(fd_) != 0 && errno != EINTR)
      throw DataError(name_, "write failed: " + errno_text());
    return;
  }
  // mkostemp creates 0600; give the file the permissions an ordinary create would.
  mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd_, 0666 & ~mask);
  if (::close(fd_) != 0) throw DataError(name_, "write failed: " + errno_text());
  committed_ = true;
  if (::rename(temp_path_.c_str(), name_.c_str()) != 0) {
    std::string why = errno_text();
    ::unlink(temp_path_.c_str());
    unregister_temp(std::exchange(temp_slot_, -1));
    throw DataError(name_, "cannot rename into place: " + why);
  }
  unregister_temp(std::exchange(temp_slot_, -1));
}

SpillFile::SpillFile(std::size_t row_values) : row_values_(row_values) {
  const char* dir = std::getenv("TMPDIR");
  std::string path = std::string(dir && *dir ? dir : "/tmp") + "/rtwspill.XXXXXX";
  fd_ = ::mkstemp(path.data());
  if (fd_ < 0) throw DataError("cannot create a temporary file in " + path + ": " + errno_text());
  ::unlink(path.c_str());
}

SpillFile::~SpillFile() {
  if (fd_ >= 0) ::close(fd_);
}

void SpillFile::append(const double* rows, std::size_t n) {
  const std::size_t bytes = n * row_values_ * sizeof(double);
  const auto* p = reinterpret_cast<const char*>(rows);
  auto at = static_cast<off_t>(rows_ * row_values_ * sizeof(double));
  for (std::size_t done = 0; done < bytes;) {
    const ssize_t w = ::pwrite(fd_, p + done, bytes - done, at + static_cast<off_t>(done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) throw DataError("cannot write the temporary file: " + errno_text());
    done += static_cast<std::size_t>(w);
  }
  rows_ += n;
}

void SpillFile::read(std::size_t first, std::size_t n, double* dst) const {
  if (first + n > rows_) throw DataError("internal: reading past the temporary file");
  const std::size_t bytes = n * row_values_ * sizeof(double);
  auto* p = reinterpret_cast<char*>(dst);
  auto at = static_cast<off_t>(first * row_values_ * sizeof(double));
  for (std::size_t done = 0; done < bytes;) {
    const ssize_t r = ::pread(fd_, p + done, bytes - done, at + static_cast<off_t>(done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) throw DataError("cannot read the temporary file: " + errno_text());
    done += static_cast<std::size_t>(r);
  }
}

TempDir::TempDir(const std::string& target) {
  std::string tmpl = target + ".tmp.XXXXXX";
  if (!::mkdtemp(tmpl.data()))
    throw DataError(target, "cannot create the output folder: " + errno_text());
  path_ = tmpl;
  slot_ = register_temp(path_, true);
}

TempDir::~TempDir() {
  unregister_temp(slot_);
  if (!path_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
}

void TempDir::release() {
  unregister_temp(slot_);
  slot_ = -1;
  path_.clear();
}

std::string read_small_text(const std::string& path, const std::string& what) {
  constexpr std::size_t kMaxBytes = 1 << 20;
  Input in(path);
  std::string text(kMaxBytes + 1, '\0');
  text.resize(in.read(text.data(), text.size()));
  if (text.size() > kMaxBytes) throw DataError(in.name(), what + " larger than 1 MiB");
  return text;
}

}  // namespace rtw
