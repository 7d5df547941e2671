// Position glitches: the speed rule, the jump rule and the straight-line bridge
// (rtw/dsp/glitch.hpp).
#include "rtw/dsp/glitch.hpp"

#include <algorithm>
#include <cmath>

#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

SpeedGlitches::SpeedGlitches(double rate, double max_speed, double slack)
    : rate_(rate), max_speed_(max_speed), slack_(slack), active_(rate > 0 && max_speed > 0) {}

double SpeedGlitches::median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

bool SpeedGlitches::test(Eigen::Index i, double p) {
  const double dt = have_last_ ? static_cast<double>(i - last_i_) / rate_ : 5.0 / rate_;
  if (std::abs(p - last_) > max_speed_ * dt + slack_) {
    if (count_++ < 5) first_i_.push_back(i), first_p_.push_back(p);
    return true;
  }
  last_ = p, last_i_ = i, have_last_ = true;
  return false;
}

std::string SpeedGlitches::describe() const {
  if (count_ == 0) return "";
  std::string s = std::to_string(count_) + " position sample" + (count_ == 1 ? "" : "s") +
                  " jump faster than " + format_number(max_speed_) + " m/s (--max-speed): sample";
  for (std::size_t k = 0; k < first_i_.size(); ++k)
    s +=
        (k ? ", " : " ") + std::to_string(first_i_[k]) + " at " + format_number(first_p_[k]) + " m";
  if (count_ > 5) s += ", ...";
  return s;
}

void LineBridge::push(double p, bool glitch) {
  if (glitch) {
    ++pending_;
    return;
  }
  // The run before this good sample: the straight line from the last good one (a run at the
  // start: this sample).
  const auto k = static_cast<double>(pending_ + 1);
  for (std::size_t j = 0; j < pending_; ++j)
    ready_.push_back(have_last_ ? last_ + (p - last_) * static_cast<double>(j + 1) / k : p);
  ready_.push_back(p);
  pending_ = 0;
  last_ = p, have_last_ = true;
}

bool LineBridge::finish() {
  const bool bridged = have_last_ || pending_ == 0;
  if (pending_ && have_last_) ready_.insert(ready_.end(), pending_, last_);
  pending_ = 0;
  return bridged;
}

namespace {

// The step into sample i (i >= 1) is larger than max_jump + |speed[i]| dt: a vehicle cannot make
// it.
bool is_jump(const Eigen::VectorXd& x, const Eigen::VectorXd* speed, double dt, double max_jump,
             Eigen::Index i) {
  const double v = speed ? std::abs((*speed)[i]) : 0.0;
  return std::abs(x[i] - x[i - 1]) > max_jump + v * dt;
}

// The glitches around the jumps: further than max_jump / 2 from the median of the kJumpRun
// samples on each side (only looked for near a jump, so a clean segment costs one pass).
std::vector<char> jump_glitches(const Eigen::VectorXd& x, const Eigen::VectorXd* speed, double dt,
                                double max_jump) {
  const Eigen::Index n = x.size();
  std::vector<char> bad(static_cast<std::size_t>(n), 0);
  std::vector<double> around;
  for (Eigen::Index i = 1; i < n; ++i) {
    if (!is_jump(x, speed, dt, max_jump, i)) continue;
    for (Eigen::Index j = std::max<Eigen::Index>(0, i - kJumpRun); j < std::min(n, i + kJumpRun);
         ++j) {
      around.clear();
      for (Eigen::Index k = std::max<Eigen::Index>(0, j - kJumpRun);
           k <= std::min(n - 1, j + kJumpRun); ++k)
        around.push_back(x[k]);
      auto mid = around.begin() + static_cast<std::ptrdiff_t>(around.size() / 2);
      std::nth_element(around.begin(), mid, around.end());
      // Half the jump: two neighbours that both pass differ by less than a jump plus the
      // median's own motion, so a jump that remains is a step, not a glitch.
      if (std::abs(x[j] - *mid) > 0.5 * max_jump) bad[static_cast<std::size_t>(j)] = 1;
    }
  }
  return bad;
}

}  // namespace

JumpGlitches bridge_jump_glitches(Eigen::VectorXd& x, const Eigen::VectorXd* speed, double dt,
                                  double max_jump) {
  JumpGlitches r;
  const Eigen::Index n = x.size();
  for (Eigen::Index i = 1; i < n; ++i) r.jumps += is_jump(x, speed, dt, max_jump, i);
  if (r.jumps * 20 > n) return r;
  if (r.jumps > 0) {
    const std::vector<char> bad = jump_glitches(x, speed, dt, max_jump);
    LineBridge line;
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool glitch = bad[static_cast<std::size_t>(i)];
      if (glitch) r.glitches.push_back(i), r.was.push_back(x[i]);
      line.push(x[i], glitch);
    }
    line.finish();
    if (static_cast<Eigen::Index>(r.glitches.size()) * 2 > n) return r;
    for (Eigen::Index i = 0; i < n; ++i) x[i] = line.ready()[static_cast<std::size_t>(i)];
  }
  for (Eigen::Index i = 1; i < n; ++i)
    if (is_jump(x, speed, dt, max_jump, i)) {
      r.step = i;
      break;
    }
  return r;
}

}  // namespace rtw::dsp
