// rtw-align over a recording that passes several surveyed segments: the frames of the segment
// being passed are held, each pass aligned by align() as it ends (rtw/align/align.hpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "align_detail.hpp"
#include "rtw/align/align.hpp"
#include "rtw/error.hpp"

namespace rtw::align {
namespace {

// Frames in recording order, the oldest numbered `base`: appended at the back, released at the
// front. The storage grows to the most frames ever held, never to the recording's length.
class HeldFrames {
 public:
  explicit HeldFrames(Eigen::Index cols = 0) : buf_(0, cols) {}
  Eigen::Index base() const { return base_; }
  Eigen::Index end() const { return base_ + size_; }
  // Appends `in` (its columns first, NaN in the rest).
  void append(const Frames& in) {
    const Eigen::Index n = in.rows();
    if (head_ + size_ + n > buf_.rows()) {
      if (size_ > 0) buf_.topRows(size_) = buf_.middleRows(head_, size_).eval();
      head_ = 0;
      if (size_ + n > buf_.rows())
        buf_.conservativeResize(std::max(2 * buf_.rows(), size_ + n), buf_.cols());
    }
    auto rows = buf_.middleRows(head_ + size_, n);
    rows.leftCols(in.cols()) = in;
    rows.rightCols(buf_.cols() - in.cols()).setConstant(std::nan(""));
    size_ += n;
  }
  // Frames first .. first + count - 1 (recording numbers; they must be held).
  auto rows(Eigen::Index first, Eigen::Index count) {
    return buf_.middleRows(head_ + first - base_, count);
  }
  // Releases the frames before `upto`.
  Frames release(Eigen::Index upto) {
    const Eigen::Index n = std::clamp<Eigen::Index>(upto - base_, 0, size_);
    Frames out = buf_.middleRows(head_, n);
    head_ += n, size_ -= n, base_ += n;
    return out;
  }

 private:
  Frames buf_;
  Eigen::Index head_ = 0, size_ = 0, base_ = 0;
};

struct Segment {
  std::string path, source;
  Signal signal;
  double lo = 0, hi = 0;  // m: positions of the reference's first and last sample
  bool open = false;      // a pass is being held
  Eigen::Index first = 0, last_near = 0, near = 0;
  bool passed = false;
};

class SegmentStage : public stage::Stage {
 public:
  SegmentStage(std::vector<std::string> references, AlignOptions o, SegmentsReport& report)
      : o_(std::move(o)), report_(report) {
    for (auto& r : references) segments_.push_back({.path = std::move(r)});
  }

  Header header(const Header& in) override {
    if (in.domain() != Domain::time) throw DataError("the ABA stream must be in the time domain");
    std::vector<std::string> names;
    for (auto& s : segments_) {
      Input rin(s.path);
      StreamReader reader(rin);
      s.source = reader.source();
      s.signal = {reader.header(), with_source(s.source, [&] { return reader.read_all(); })};
      if (s.signal.header.domain() != Domain::space)
        throw DataError(s.source, "the reference must be in the space domain (a trolley profile)");
      if (s.signal.frames.rows() < 16) throw DataError(s.source, "too few samples to align");
      s.lo = s.signal.header.start();
      s.hi = s.signal.header.axis(s.signal.frames.rows() - 1);
      std::vector<std::string> these;
      for (const auto& p : detail::choose_pairs(in, "", s.signal.header, s.source, o_))
        these.push_back(p.out_name);
      if (names.empty()) names = these;
      if (these != names)
        throw DataError(s.source, "adds other channels than " + segments_[0].source +
                                      " (give every reference the same channels)");
    }
    in_ = in;
    pos_ = detail::find_channel(in, o_.position, "");
    context_ = static_cast<Eigen::Index>(std::ceil(kContext * in.rate()));
    single_ = segments_.size() == 1 && !o_.all_frames;
    report_ = {};
    report_.references = segments_.size();
    Header out = in;
    for (const auto& n : names) out.add_channel(n, "m");
    if (!detail::has_recorded_position(in)) {
      recorded_ = out.channels();
      out.add_channel(stage::kRecordedPosition, "m");
    } else {
      recorded_ = in.channel_index(stage::kRecordedPosition);
    }
    out.set(stage::kPositionKey, stage::kPositionCorrected);
    held_ = HeldFrames(out.channels());
    return out;
  }

  Frames push(const Frames& in) override {
    const Eigen::Index begin = held_.end();
    held_.append(in);
    if (recorded_ >= in.cols()) held_.rows(begin, in.rows()).col(recorded_) = in.col(pos_);
    const double margin = 2 * o_.max_shift;
    for (Eigen::Index r = 0; r < in.rows(); ++r) {
      const Eigen::Index i = begin + r;
      const double x = in(r, pos_);
      lowest_ = std::min(lowest_, x), highest_ = std::max(highest_, x);
      for (auto& s : segments_) {
        if (x >= s.lo - margin && x <= s.hi + margin) {
          if (!s.open) s.open = true, s.first = std::max(i - context_, held_.base()), s.near = 0;
          s.last_near = i, ++s.near;
        } else if (s.open && i - s.last_near > context_) {
          close(s, i - 1);
        }
      }
    }
    return release(held_.end() - context_);
  }

  Frames finish() override {
    for (auto& s : segments_)
      if (s.open) close(s, held_.end() - 1);
    if (single_ && !written_) {
      if (held_.end() < 16) throw DataError("too few samples to align");
      throw DataError(segments_[0].source + ": does not overlap the journey's positions (" +
                      format_number(lowest_) + " to " + format_number(highest_) + " m)");
    }
    std::stable_sort(
        report_.passes.begin(), report_.passes.end(),
        [](const SegmentPass& a, const SegmentPass& b) { return a.frame_first < b.frame_first; });
    for (const auto& s : segments_)
      if (!s.passed) report_.passes.push_back({.reference = s.path, .written = false});
    return release(held_.end());
  }

  std::optional<Header> late_header() const override { return header_; }
  bool writes_nonfinite() const override { return !single_; }

 private:
  // The pass of `s` over frames s.first .. last ends: it is aligned, and its kept span gets the
  // reference channels.
  void close(Segment& s, Eigen::Index last) {
    s.open = false;
    if (s.near < detail::min_near_frames()) return;
    s.passed = true;
    SegmentPass pass{.reference = s.path, .frame_first = s.first, .frame_last = last};
    const Eigen::Index n = last - s.first + 1, cols = in_.channels();
    Signal frames{in_, held_.rows(s.first, n).leftCols(cols)};
    // (The start only where it moves, so that one short journey is aligned bit for bit as a
    // whole one.)
    if (s.first > 0) frames.header.set_start(in_.axis(s.first));
    pass.time_first = in_.axis(s.first), pass.time_last = in_.axis(last);
    try {
      const Signal out =
          detail::align_frames(frames, "", s.signal, s.source, o_, pass.align, s.first);
      pass.status = "aligned";
      const Eigen::Index kept_first = s.first + pass.align.first_frame, kept = out.frames.rows();
      pass.written = !single_ || !written_;
      if (pass.written) {
        held_.rows(kept_first, kept).rightCols(out.frames.cols() - cols) =
            out.frames.rightCols(out.frames.cols() - cols);
        correct_positions(s.first, kept_first, kept, last, out.frames.col(pos_));
      } else {
        pass.align.warnings.push_back(
            "a later pass over the reference, not written (one reference writes its first pass; "
            "--all-frames writes every pass)");
      }
      if (single_ && !written_) {
        header_ = out.header;
        kept_first_ = kept_first, kept_last_ = kept_first + kept - 1;
        written_ = true;
      }
    } catch (DataError& e) {
      if (single_) throw;
      pass.status = "failed";
      pass.error = (e.source().empty() ? std::string() : e.source() + ": ") + e.what();
      pass.written = false;
    }
    report_.passes.push_back(std::move(pass));
  }

  // The position of a pass's kept span (frames kept_first .. + kept - 1) is the corrected one;
  // over the held frames before it (from `first`) and after it (to `last`) the correction ramps
  // linearly from zero to its value at the span's end and back, so that the position stays
  // continuous and monotone from the recorded one outside to the corrected one inside.
  void correct_positions(Eigen::Index first, Eigen::Index kept_first, Eigen::Index kept,
                         Eigen::Index last, const Eigen::Ref<const Eigen::VectorXd>& corrected) {
    const Eigen::Index kept_last = kept_first + kept - 1;
    held_.rows(kept_first, kept).col(pos_) = corrected;
    auto recorded = [&](Eigen::Index i) { return held_.rows(i, 1)(0, recorded_); };
    const double before = recorded(kept_first) - corrected[0],
                 after = recorded(kept_last) - corrected[kept - 1];
    const auto ramp_in = static_cast<double>(kept_first - first + 1),
               ramp_out = static_cast<double>(last - kept_last + 1);
    for (Eigen::Index i = first; i < kept_first; ++i)
      held_.rows(i, 1)(0, pos_) =
          recorded(i) - before * static_cast<double>(i - first + 1) / ramp_in;
    for (Eigen::Index i = kept_last + 1; i <= last; ++i)
      held_.rows(i, 1)(0, pos_) =
          recorded(i) - after * static_cast<double>(last - i + 1) / ramp_out;
  }

  // The held frames that no pass can still need, up to `upto`: written (one reference: those
  // of its kept span only) and let go.
  Frames release(Eigen::Index upto) {
    for (const auto& s : segments_)
      if (s.open) upto = std::min(upto, s.first);
    const Eigen::Index base = held_.base();
    Frames f = held_.release(upto);
    if (!single_) return f;
    const Eigen::Index lo = std::clamp<Eigen::Index>(kept_first_ - base, 0, f.rows()),
                       hi = std::clamp<Eigen::Index>(kept_last_ + 1 - base, 0, f.rows());
    if (!written_ || hi <= lo) return Frames(0, f.cols());
    return f.middleRows(lo, hi - lo);
  }

  AlignOptions o_;
  SegmentsReport& report_;
  std::vector<Segment> segments_;
  Header in_;
  std::optional<Header> header_;
  HeldFrames held_;
  int pos_ = 0, recorded_ = 0;  // the position column, the recorded position's
  Eigen::Index context_ = 0, kept_first_ = 0, kept_last_ = -1;
  bool single_ = true, written_ = false;
  double lowest_ = std::numeric_limits<double>::infinity(), highest_ = -lowest_;
};

}  // namespace

std::unique_ptr<stage::Stage> align_stage(const std::vector<std::string>& references,
                                          const AlignOptions& o, SegmentsReport& report) {
  // The options first, before any input is read: exit 2 whatever the data.
  if (references.empty()) throw UsageError("--reference REF is required");
  validate(o);
  return std::make_unique<SegmentStage>(references, o, report);
}

}  // namespace rtw::align
