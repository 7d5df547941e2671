// Byte-level input and output for rtw programs: buffered, every call checked,
// output files written under a temporary name and renamed only on commit().
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace rtw {

// A buffered reader over a file or standard input ("-" or "").
class Input {
 public:
  explicit Input(const std::string& path);
  ~Input();
  Input(const Input&) = delete;
  Input& operator=(const Input&) = delete;

  // Name used in messages: the path, or "stdin".
  const std::string& name() const { return name_; }
  // The name an Input of `path` has, without opening it (a FIFO would block).
  static std::string name_of(const std::string& path);

  // Reads up to n bytes; returns fewer only at the end of input. Throws DataError on failure.
  std::size_t read(void* dst, std::size_t n);

  // Reads one line without its '\n' (and without a trailing '\r' when strip_cr). Returns false
  // at the end of input with nothing read. Throws DataError("...longer than max") past max bytes.
  bool read_line(std::string& line, std::size_t max_bytes, bool strip_cr = false);

  // Bytes consumed so far.
  std::size_t offset() const { return offset_; }

 private:
  bool fill();
  int fd_ = -1;
  bool owns_fd_ = false;
  bool eof_ = false;
  std::string name_;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0, offset_ = 0;
};

// The whole of a small text file (a parameter, prior or sensor file): through Input, so that a
// missing file or a directory is named as such; more than 1 MiB is not one of those (a device or
// a wrong file): DataError "`what` larger than 1 MiB".
std::string read_small_text(const std::string& path, const std::string& what);

// A buffered writer to a file or standard output ("-" or ""). A file is created under a
// temporary name beside the target and renamed to it by commit(); destroyed uncommitted, the
// temporary file is removed, so a failed run never leaves a half-written output file. An
// existing device or FIFO (/dev/null) is written directly. SIGINT, SIGTERM and SIGHUP (unless
// ignored when the program started) remove every temporary file and end the program by the
// same signal (exit status 128 + signal), as coreutils do.
class Output {
 public:
  explicit Output(const std::string& path);
  ~Output();
  Output(const Output&) = delete;
  Output& operator=(const Output&) = delete;

  const std::string& name() const { return name_; }
  void write(const void* src, std::size_t n);
  void write(const std::string& text) { write(text.data(), text.size()); }
  // Flushes, closes (stdout too: a full disk is reported here) and renames into place.
  void commit();

 private:
  void flush();
  int fd_ = -1;
  bool is_file_ = false, owns_fd_ = false, committed_ = false;
  int temp_slot_ = -1;  // in the signal handler's registry
  std::string name_, temp_path_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
};

// Rows of doubles a stage must hand back in another order than it made them (a journey in the
// decreasing direction mapped onto an increasing grid) or read again (a space stream sampled at
// the positions of a reference): kept in an unnamed file in $TMPDIR (default /tmp), unlinked at
// once, so nothing is left behind however the program ends. Memory stays one block; the disk
// holds what the stage spills.
class SpillFile {
 public:
  explicit SpillFile(std::size_t row_values);
  ~SpillFile();
  SpillFile(const SpillFile&) = delete;
  SpillFile& operator=(const SpillFile&) = delete;

  std::size_t rows() const { return rows_; }
  // Appends n rows of row_values doubles each (row-major).
  void append(const double* rows, std::size_t n);
  // Reads rows [first, first + n) into dst (row-major); they must exist.
  void read(std::size_t first, std::size_t n, double* dst) const;

 private:
  int fd_ = -1;
  std::size_t row_values_, rows_ = 0;
};

}  // namespace rtw
