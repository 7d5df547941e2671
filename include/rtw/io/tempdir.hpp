// A temporary output folder, the folder counterpart of Output's temporary file: made beside its
// target, renamed into place by its owner, removed otherwise (rtw-synth's data sets).
#pragma once

#include <string>

namespace rtw {

// TARGET.tmp.XXXXXX (mkdtemp, mode 0700), removed with everything in it when destroyed unless
// released, and by Output's handler of SIGINT, SIGTERM and SIGHUP (rtw/io/io.hpp), so neither a
// failed nor an interrupted run leaves it behind.
class TempDir {
 public:
  explicit TempDir(const std::string& target);  // throws DataError(target, ...)
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  // The folder has been renamed into place: keep it.
  void release();

 private:
  std::string path_;
  int slot_ = -1;  // in the signal handler's registry
};

}  // namespace rtw
