#include "rtw/condition/track.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>

#include "rtw/cli/cli.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/stage/stage.hpp"

namespace rtw::condition {

void TrackOptions::register_on(cli::Parser& p, bool drift) {
  p.option("spacing", &spacing, "M", "space grid of a time-domain stream, m");
  p.option("min-speed", &min_speed, "V", "leave out frames slower than V m/s");
  if (drift)
    p.option("drift-wavelength", &drift_wavelength, "M",
             "high-pass of the ABA's double integration, m");
  p.option("position", &position, "NAME", "position channel");
  p.option("speed", &speed, "NAME", "speed channel (without it, from the position)");
}

void TrackOptions::validate() const {
  // (rtw-roughness(1) has no --drift-wavelength: its default never fails.)
  if (!(spacing > 0) || !(min_speed > 0))
    throw UsageError("--spacing and --min-speed must be positive");
  if (!(drift_wavelength > 0)) throw UsageError("--drift-wavelength must be positive");
}

double track_shift(const Header& h) {
  if (h.get(stage::kPositionKey) == std::optional<std::string>(stage::kPositionCorrected)) return 0;
  if (auto shift = h.get("align_shift")) {
    auto v = parse_number(*shift);
    if (!v || !std::isfinite(*v)) throw DataError("align_shift '" + *shift + "' is not a number");
    return *v;
  }
  return 0;
}

MovingFrames::MovingFrames(const Header& h, const TrackOptions& o, Admit admit)
    : admit_(std::move(admit)),
      position_(h.channel_index(o.position)),
      speed_(-1),
      channels_(h.channels()),
      shift_(track_shift(h)),
      rate_(h.rate()),
      min_speed_(o.min_speed),
      row_(static_cast<std::size_t>(h.channels())) {
  const auto names = h.names();
  if (std::find(names.begin(), names.end(), o.speed) != names.end())
    speed_ = h.channel_index(o.speed);
}

void MovingFrames::admit(double x, const double* frame, double v) {
  if (!(v >= min_speed_)) return;
  ++moving_;
  admit_(x, frame, v);
}

void MovingFrames::push(const Frames& block) {
  for (Eigen::Index r = 0; r < block.rows(); ++r) {
    const double x = block(r, position_) - shift_;  // as track_position
    for (int c = 0; c < channels_; ++c) row_[static_cast<std::size_t>(c)] = block(r, c);
    if (speed_ >= 0) {
      admit(x, row_.data(), std::abs(block(r, speed_)));
      continue;
    }
    // The speed of the frame before from its neighbours, as moving_frames below.
    if (have_cur_) {
      const double v =
          have_prev_ ? std::abs(x - prev_x_) * rate_ / 2 : std::abs(x - cur_x_) * rate_;
      admit(cur_x_, cur_row_.data(), v);
      prev_x_ = cur_x_, have_prev_ = true;
    }
    cur_x_ = x, cur_row_ = row_, have_cur_ = true;
  }
}

void MovingFrames::finish() {
  if (speed_ < 0 && have_cur_) {
    admit(cur_x_, cur_row_.data(), have_prev_ ? std::abs(cur_x_ - prev_x_) * rate_ : 0.0);
    have_cur_ = false;
  }
  if (moving_ < 2)
    throw DataError("fewer than two frames at or above the minimum speed of " +
                    format_number(min_speed_) + " m/s");
}

Eigen::VectorXd track_position(const Signal& s, const std::string& position_channel) {
  const int p = s.header.channel_index(position_channel);
  Eigen::VectorXd x = s.frames.col(p);
  x.array() -= track_shift(s.header);
  return x;
}

namespace {

// The frames at or above the minimum speed, as (positions, values) ready for dsp::to_space.
struct Moving {
  Eigen::VectorXd position;
  Eigen::MatrixXd values;  // the channel, the speed, then the validity companion if any
};

Moving moving_frames(const Signal& s, int channel, std::optional<int> valid,
                     const TrackOptions& o) {
  const Eigen::VectorXd x = track_position(s, o.position);
  const Eigen::Index n = x.size();
  Eigen::VectorXd v(n);
  const auto names = s.header.names();
  if (std::find(names.begin(), names.end(), o.speed) != names.end()) {
    v = s.frames.col(s.header.channel_index(o.speed)).cwiseAbs();
  } else {  // the speed from the positions (central differences)
    const double rate = s.header.rate();
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index a = std::max<Eigen::Index>(i - 1, 0), b = std::min(i + 1, n - 1);
      v[i] = b > a ? std::abs(x[b] - x[a]) * rate / static_cast<double>(b - a) : 0;
    }
  }
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < n; ++i)
    if (v[i] >= o.min_speed) keep.push_back(i);
  if (keep.size() < 2)
    throw DataError("fewer than two frames at or above the minimum speed of " +
                    format_number(o.min_speed) + " m/s");
  Moving m{Eigen::VectorXd(keep.size()), Eigen::MatrixXd(keep.size(), valid ? 3 : 2)};
  for (std::size_t k = 0; k < keep.size(); ++k) {
    m.position[k] = x[keep[k]];
    m.values(k, 0) = s.frames(keep[k], channel);
    m.values(k, 1) = v[keep[k]];
    if (valid) m.values(k, 2) = s.frames(keep[k], *valid);
  }
  return m;
}

double largest_step(const Eigen::VectorXd& x) {
  double step = 0;
  for (Eigen::Index i = 1; i < x.size(); ++i) step = std::max(step, std::abs(x[i] - x[i - 1]));
  return step;
}

}  // namespace

void report_left_out(const std::string& program, long long left_out, std::size_t kept,
                     const char* reason) {
  if (left_out > 0)
    std::cerr << program << ": " << left_out << " of " << left_out + static_cast<long long>(kept)
              << " whole sections left out: " << reason << "\n";
}

std::string default_profile_channel(const Header& h) {
  const auto names = h.names(), units = h.units();
  for (const char* n : {"profile_left", "profile"})
    if (std::find(names.begin(), names.end(), n) != names.end()) return n;
  for (std::size_t c = 0; c < names.size(); ++c)
    if (units[c] == "m" && !stage::is_position(names[c]) && !stage::is_companion(names[c]))
      return names[c];
  throw DataError("no profile channel (unit m): name one with --channel");
}

TrackProfile track_profile(const Signal& s, const std::string& channel, const TrackOptions& o) {
  o.validate();
  const int c = s.header.channel_index(channel);
  const std::string unit = s.header.units()[c];
  const std::optional<int> valid = stage::valid_column(s.header, c);
  TrackProfile t;
  if (s.header.domain() == Domain::space) {
    if (unit != "m")
      throw DataError("channel " + channel + " has unit '" + unit + "': a profile needs m");
    t.start = s.header.start();
    t.spacing = 1.0 / s.header.rate();
    t.z = s.frames.col(c);
    t.sample_distance = t.spacing;
    if (valid)
      t.valid =
          s.frames.col(*valid).unaryExpr([](double v) { return stage::is_valid(v) ? 1.0 : 0.0; });
    const auto names = s.header.names();
    if (std::find(names.begin(), names.end(), o.speed) != names.end())
      t.speed = s.frames.col(s.header.channel_index(o.speed)).cwiseAbs();
    return t;
  }
  const bool aba = unit == "m/s^2" || unit == "m/s2";
  if (!aba && unit != "m")
    throw DataError("channel " + channel + " has unit '" + unit +
                    "': expected a profile (m) or an ABA (m/s^2)");
  const Moving m = moving_frames(s, c, valid, o);
  dsp::ToSpaceOptions to{.spacing = o.spacing, .drop_reversals = true};
  if (valid) to.carry = {dsp::Carry::signal, dsp::Carry::signal, dsp::Carry::validity};
  const dsp::SpaceSignal sp = dsp::to_space(m.position, m.values, to);
  if (sp.values.rows() < 16) throw DataError("the journey covers less than 16 grid points");
  t.start = sp.start;
  t.spacing = o.spacing;
  t.sample_distance = std::max(largest_step(m.position), o.spacing);
  t.speed = sp.values.col(1);
  if (valid)
    t.valid = sp.values.col(2).unaryExpr([](double v) { return stage::is_valid(v) ? 1.0 : 0.0; });
  if (!aba) {
    t.z = sp.values.col(0);
    return t;
  }
  // a = v^2 z''(x) for a wheel on the rail at a steady speed: the curvature, integrated twice.
  const Eigen::VectorXd curvature = sp.values.col(0).array() / sp.values.col(1).array().square();
  dsp::IntegrateOptions io;
  io.times = 2;
  io.cutoff = 1.0 / o.drift_wavelength;
  t.z = dsp::integrate(curvature, 1.0 / o.spacing, Domain::space, io);
  return t;
}

}  // namespace rtw::condition
