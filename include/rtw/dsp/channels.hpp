// Per-channel output buffers of the block filters, and the allocator setting they want.
#pragma once

#include <Eigen/Core>
#include <algorithm>

namespace rtw::dsp {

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

// Lets malloc reuse freed blocks of any size instead of returning them to the kernel: the
// block filters allocate tens of MB per batch, and fresh pages each time cost more than the
// filtering (page faults). Call once at the start of a program.
void keep_freed_memory();

}  // namespace rtw::dsp
