// Helpers the dsp programs share: which channels to process, and a queue of frames waiting for
// the (delayed) output of a block filter so that untouched channels stay aligned.
#pragma once

#include <algorithm>
#include <deque>
#include <string>
#include <vector>

#include "rtw/stream.hpp"

namespace rtw::dsp {

// Indices of the channels named (by name or index); with no names, every channel except those
// called "position" (a position must never be filtered or integrated). Throws DataError (with
// `source`) for an unknown channel or when nothing is left to process.
std::vector<int> select_channels(const Header& h, const std::vector<std::string>& names,
                                 const std::string& source);

// Columns `cols` of `f` as a column-major matrix (one contiguous vector per channel).
Eigen::MatrixXd gather(const Frames& f, const std::vector<int>& cols);
// Moves per-channel output buffers (all of one length) into a matrix, leaving them empty.
template <class Columns>
Eigen::MatrixXd drain_columns(Columns& columns) {
  const auto n = columns.empty() ? Eigen::Index{0} : static_cast<Eigen::Index>(columns[0].size());
  Eigen::MatrixXd y(n, static_cast<Eigen::Index>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) {
    std::copy(columns[c].begin(), columns[c].end(), y.col(static_cast<Eigen::Index>(c)).data());
    columns[c].clear();
  }
  return y;
}
// Writes the columns of `m` into columns `cols` of `f`.
void scatter(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::vector<int>& cols, Frames& f);

// Lets malloc reuse freed blocks of any size instead of returning them to the kernel: the
// block filters allocate tens of MB per batch, and fresh pages each time cost more than the
// filtering (page faults). Call once at the start of a program.
void keep_freed_memory();

// FIFO of frames: push blocks, pop any number of frames in order.
class FrameQueue {
 public:
  void push(Frames f);
  Frames pop(Eigen::Index n, Eigen::Index channels);
  Eigen::Index size() const { return size_; }

 private:
  std::deque<Frames> q_;
  Eigen::Index offset_ = 0, size_ = 0;
};

}  // namespace rtw::dsp
