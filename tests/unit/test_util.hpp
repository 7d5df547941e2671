// Helpers shared by the unit tests: streams in memory through temporary files.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>

#include "rtw/stream/stream.hpp"

namespace rtw::test {

// A temporary file that is removed at the end of the test.
class TempFile {
 public:
  explicit TempFile(const std::string& contents = "") {
    static int counter = 0;
    path_ = (std::filesystem::temp_directory_path() /
             ("rtw_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
                .string();
    std::ofstream(path_, std::ios::binary) << contents;
  }
  ~TempFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }
  std::string contents() const {
    std::ifstream in(path_, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string path_;
};

// Writes header + frames to a temporary file's path.
// Writes any samples, NaN and Inf too (test input for the readers).
inline void write_stream(const std::string& path, const Header& h, const Frames& frames) {
  Output out(path);
  StreamWriter w(out, h, {.allow_nonfinite = true});
  w.write(frames);
  out.commit();
}

inline Frames random_frames(Eigen::Index n, Eigen::Index channels, unsigned seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Frames f(n, channels);
  for (Eigen::Index i = 0; i < f.size(); ++i) f.data()[i] = normal(rng);
  return f;
}

// The message of what f throws; empty if it throws nothing.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace rtw::test
