// A journey's channel as a profile along the track: the common first step of the condition
// tools (rtw-defects(1), rtw-roughness(1)), which report in metres on the track, not in seconds.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "rtw/stream/stream.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::condition {

struct TrackOptions {
  double spacing = 0.002;  // m, the space grid of a time-domain stream (the trolley's 2 mm)
  double min_speed = 1.0;  // m/s, frames slower than this are left out (a / v^2 is unbounded)
  std::string position = "position", speed = "speed";
  // Wavelength (m) above which the double integration of an ABA channel is high-passed (the
  // drift suppression of rtw-integrate(1), applied in the space domain).
  double drift_wavelength = 5;
  // --spacing, --min-speed, --drift-wavelength (only with `drift`), --position, --speed.
  void register_on(cli::Parser& p, bool drift);
  // UsageError unless the grid, the minimum speed and the drift wavelength are positive.
  void validate() const;
};

// A profile (m, upward positive) on the uniform grid start + i * spacing, increasing.
struct TrackProfile {
  double start = 0, spacing = 0;
  Eigen::VectorXd z;
  // The largest distance between the samples the grid was interpolated from (m): wavelengths
  // shorter than twice this were never measured.
  double sample_distance = 0;
  // The speed (m/s) at each grid point where the stream has one (a time-domain stream's speed
  // channel, or the positions' rate; a space-domain stream's speed channel); else empty.
  Eigen::VectorXd speed;
  // 1 where the channel's validity companion (NAME_valid, rtw/stage/companions.hpp) says valid,
  // 0 where not, at each grid point (in the time domain carried as dsp::Carry::validity); empty
  // without a companion.
  Eigen::VectorXd valid;
  double x(Eigen::Index i) const { return start + spacing * static_cast<double>(i); }
  double end() const { return x(z.size() - 1); }
};

// The position on the track of every frame: the position channel minus track_shift (rtw-align(1)
// corrects the position for the GNSS error it finds against the trolley reference).
Eigen::VectorXd track_position(const Signal& s, const std::string& position_channel);

// The frames at or above the minimum speed, as a stream arrives (track_profile's rule, decided
// block by block): each is handed to `admit(track position, frame, speed)`, the frame's
// samples in stream order (a copy: without a speed channel a frame waits for the next one, its
// speed being the central difference of the positions, one-sided at the ends).
class MovingFrames {
 public:
  using Admit = std::function<void(double x, const double* frame, double v)>;
  MovingFrames(const Header& h, const TrackOptions& o, Admit admit);
  void push(const Frames& block);
  // The end of the stream: the last frame; throws DataError if fewer than two frames moved.
  void finish();
  Eigen::Index moving() const { return moving_; }

 private:
  void admit(double x, const double* frame, double v);
  Admit admit_;
  int position_, speed_, channels_;
  double shift_, rate_, min_speed_;
  Eigen::Index moving_ = 0;
  double prev_x_ = 0, cur_x_ = 0;
  bool have_cur_ = false, have_prev_ = false;
  std::vector<double> row_, cur_row_;
};

// What to subtract from the position channel to get the position on the track: 0 where
// rtw-align(1) corrected the positions (align_position: corrected), else the header key
// align_shift (an older rtw-align's rigid shift) as a number, 0 without it; DataError if not one.
double track_shift(const Header& h);

// A section tool's line on standard error when `left_out` whole sections (of left_out + kept)
// were left out, for `reason` (by default: they held samples the channel's validity companion
// marks invalid); nothing when none were.
inline constexpr const char* kLeftOutInvalid =
    "they hold samples the channel's _valid companion marks invalid";
void report_left_out(const std::string& program, long long left_out, std::size_t kept,
                     const char* reason = kLeftOutInvalid);

// The profile channel a condition tool reads when none is named: profile_left, profile, or the
// first other channel in m that is not the position or a companion. DataError if there is none.
std::string default_profile_channel(const Header& h);

// Channel `channel` of a stream as a profile along the track.
// - space-domain stream: the channel as it is (unit m);
// - time-domain, unit m (an estimated profile): mapped onto the grid with dsp::to_space;
// - time-domain, unit m/s^2 (ABA): the curvature a / v^2 (1/m: for a wheel that follows the rail,
//   a = v^2 z''(x), the paper's "ABA equals the second time derivative of the profile" at a
//   steady speed) mapped onto the grid and integrated twice over distance with the drift
//   high-pass of rtw-integrate(1) at 1 / drift_wavelength cycles per metre.
// Throws DataError (without source) for anything else.
TrackProfile track_profile(const Signal& s, const std::string& channel, const TrackOptions& o);

}  // namespace rtw::condition
