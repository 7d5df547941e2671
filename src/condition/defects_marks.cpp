// rtw-defects(1)'s marks: the detections as per-frame channels of a journey, a block at a time
// (include/rtw/condition/defects.hpp, MarksWriter, write_marks).
#include <algorithm>
#include <cmath>
#include <memory>

#include "rtw/condition/defects.hpp"
#include "rtw/io/io.hpp"

namespace rtw::condition {
namespace {

constexpr std::size_t kRows = 65536;  // frames read back from the kept ones at a time

}  // namespace

MarksWriter::MarksWriter(const Header& journey, const std::vector<Detection>& defects,
                         const DefectsOptions& o)
    : header_(journey), defects_(defects) {
  position_ = journey.channel_index(o.track.position);
  shift_ = track_shift(journey);
  for (const auto& c : defect_channels(journey, o.channels)) {
    if (std::find(rails_.begin(), rails_.end(), c.second) != rails_.end()) continue;
    rails_.push_back(c.second);
    header_.add_channel(c.second == 0 ? "defect_left" : "defect_right", "m");
  }
  // Each defect in the buckets of kBucket metres its extent touches (with a margin for the
  // rounding of |x - position|), so that a frame looks only at the defects near it.
  for (std::size_t k = 0; k < defects_.size(); ++k) {
    const Detection& d = defects_[k];
    const double half = 0.5 * d.length, slack = 1e-9 * (std::abs(d.position) + half + 1);
    const auto b0 = static_cast<long long>(std::floor((d.position - half - slack) / kBucket));
    const auto b1 = static_cast<long long>(std::floor((d.position + half + slack) / kBucket));
    for (long long b = b0; b <= b1; ++b) buckets_[b * 2 + d.rail].push_back(k);
  }
}

Frames MarksWriter::operator()(const Frames& in) const {
  Frames f(in.rows(), in.cols() + static_cast<Eigen::Index>(rails_.size()));
  f.leftCols(in.cols()) = in;
  for (Eigen::Index i = 0; i < in.rows(); ++i) {
    const double x = in(i, position_) - shift_;
    const bool near = std::abs(x) < 1e15;  // (a frame beyond that holds no defect's extent)
    const auto b = near ? static_cast<long long>(std::floor(x / kBucket)) : 0;
    for (std::size_t r = 0; r < rails_.size(); ++r) {
      // defect_marks: the last defect of the list whose extent holds the frame.
      double m = 0;
      std::size_t last = 0;
      bool any = false;
      if (near)
        if (auto it = buckets_.find(b * 2 + rails_[r]); it != buckets_.end())
          for (std::size_t k : it->second) {
            const Detection& d = defects_[k];
            if (std::abs(x - d.position) <= 0.5 * d.length && (!any || k > last))
              m = d.depth, last = k, any = true;
          }
      f(i, in.cols() + static_cast<Eigen::Index>(r)) = m;
    }
  }
  return f;
}

Signal with_marks(const Signal& journey, const std::vector<Detection>& defects,
                  const DefectsOptions& o) {
  const MarksWriter marks(journey.header, defects, o);
  return {marks.header(), marks(journey.frames)};
}

void write_marks(const std::string& path, const Header& header, const SpillFile* kept,
                 const std::vector<Detection>& defects, const DefectsOptions& o,
                 const std::string& history, const std::string& output) {
  std::unique_ptr<Input> in;
  std::unique_ptr<StreamReader> reader;
  if (!kept) in = std::make_unique<Input>(path), reader = std::make_unique<StreamReader>(*in);
  const Header& h = kept ? header : reader->header();
  const MarksWriter marks(h, defects, o);
  Header out_header = marks.header();
  out_header.add_history(history);
  Output out(output);
  StreamWriter writer(out, out_header);
  Frames block;
  if (kept) {
    const auto channels = static_cast<std::size_t>(h.channels());
    std::vector<double> rows;
    for (std::size_t at = 0; at < kept->rows(); at += kRows) {
      const std::size_t m = std::min<std::size_t>(kRows, kept->rows() - at);
      rows.resize(m * channels);
      kept->read(at, m, rows.data());
      block =
          Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              rows.data(), static_cast<Eigen::Index>(m), h.channels());
      writer.write(marks(block));
    }
  } else {
    while (reader->read(block)) writer.write(marks(block));
  }
  out.commit();
}

}  // namespace rtw::condition
