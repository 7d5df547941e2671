#include "rtw/dsp/channels.hpp"

#include <malloc.h>

#include <algorithm>

#include "rtw/error.hpp"

namespace rtw::dsp {

std::vector<int> select_channels(const Header& h, const std::vector<std::string>& names,
                                 const std::string& source) {
  std::vector<int> idx;
  if (names.empty()) {
    const auto all = h.names();
    for (int c = 0; c < h.channels(); ++c)
      if (all[c] != "position") idx.push_back(c);
  } else {
    for (const auto& n : names) {
      int c;
      try {
        c = h.channel_index(n);
      } catch (DataError& e) {
        e.set_source(source);
        throw;
      }
      if (std::find(idx.begin(), idx.end(), c) == idx.end()) idx.push_back(c);
    }
  }
  if (idx.empty()) throw DataError(source, "no channel to process (name one with --channel)");
  std::sort(idx.begin(), idx.end());
  return idx;
}

Eigen::MatrixXd gather(const Frames& f, const std::vector<int>& cols) {
  Eigen::MatrixXd m(f.rows(), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t k = 0; k < cols.size(); ++k) m.col(k) = f.col(cols[k]);
  return m;
}

void scatter(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::vector<int>& cols, Frames& f) {
  for (std::size_t k = 0; k < cols.size(); ++k) f.col(cols[k]) = m.col(k);
}

void keep_freed_memory() {
#ifdef M_MMAP_THRESHOLD
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

void FrameQueue::push(Frames f) {
  if (f.rows() == 0) return;
  size_ += f.rows();
  q_.push_back(std::move(f));
}

Frames FrameQueue::pop(Eigen::Index n, Eigen::Index channels) {
  Frames out(n, channels);
  Eigen::Index done = 0;
  while (done < n) {
    Frames& front = q_.front();
    const Eigen::Index take = std::min(n - done, front.rows() - offset_);
    out.middleRows(done, take) = front.middleRows(offset_, take);
    done += take;
    offset_ += take;
    if (offset_ == front.rows()) q_.pop_front(), offset_ = 0;
  }
  size_ -= n;
  return out;
}

}  // namespace rtw::dsp
