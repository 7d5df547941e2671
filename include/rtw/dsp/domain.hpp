// Moving signals between the time domain and the space domain (paper section 3.2: "For the
// forward and back transformation between time and spatial domain the vehicle speed from the
// georeferencing is used"; the reference profile is sampled every 2 mm).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtw/io/io.hpp"

namespace rtw::dsp {

enum class Interp { linear, cubic };
Interp parse_interp(const std::string& name);  // "linear" | "cubic" (UsageError)

// Interpolation of samples (x strictly increasing) at points xq inside [x0, x_last]:
// linear = numpy.interp, cubic = scipy.interpolate.CubicSpline (not-a-knot ends).
Eigen::MatrixXd interpolate(Eigen::Ref<const Eigen::VectorXd> x,
                            Eigen::Ref<const Eigen::MatrixXd> y,
                            Eigen::Ref<const Eigen::VectorXd> xq, Interp interp);

// Most values (grid points x channels) a space grid may have: 2^25, 256 MB of doubles. A
// longer grid comes from a position far beyond the journey, not from a journey.
inline constexpr double kMaxGridValues = 33554432;

struct ToSpaceOptions {
  double spacing = 0.002;  // metres between grid points
  Interp interp = Interp::linear;
  bool drop_reversals = false;  // skip samples moving backwards instead of refusing them
  // Position glitches: a step between two samples faster than max_speed (m/s) at the time
  // stream's `rate` is a jump no vehicle makes. Refused (DataError saying how many and where)
  // unless bridge: then the glitched samples are skipped, as if they had not been recorded.
  double rate = 0;         // of the time stream; 0: no glitch check
  double max_speed = 100;  // m/s (360 km/h)
  bool bridge = false;
};

// The position glitches found: samples whose step from the last good sample is beyond
// max_speed * elapsed time (+ one spacing).
struct Glitches {
  std::vector<Eigen::Index> samples;  // glitched sample indices, increasing
  std::vector<bool> bad;              // per sample
};
Glitches find_glitches(Eigen::Ref<const Eigen::VectorXd> position, double rate, double max_speed,
                       double slack);
// "N position samples jump faster than V m/s: 12 (+1e+06 m), ..." (the first few).
std::string describe_glitches(const Glitches& g, Eigen::Ref<const Eigen::VectorXd> position,
                              double max_speed);

struct SpaceSignal {
  Eigen::MatrixXd values;     // grid points x channels
  double start = 0;           // position of the first grid point (m)
  Eigen::Index kept = 0;      // time samples used
  Eigen::Index glitches = 0;  // samples skipped as position glitches (bridge)
  std::string glitch_text;    // describe_glitches, empty without
};

// Maps time samples onto the uniform grid k * spacing covering the positions travelled.
// The rule for the position: the direction of travel is that from the first to the last
// sample; a journey in the decreasing direction is reversed so that the grid increases.
// Samples that do not advance (standstill: same position as the last kept sample) are
// dropped; a sample moving backwards is an error (DataError naming the sample), or with
// drop_reversals dropped too, so only strictly monotone samples are interpolated.
SpaceSignal to_space(Eigen::Ref<const Eigen::VectorXd> position,
                     Eigen::Ref<const Eigen::MatrixXd> values, const ToSpaceOptions& o);

// Samples a space-domain signal (grid start + i / rate) at `positions`. Positions outside the
// grid are an error (DataError naming the first), or take `fill` if given.
Eigen::MatrixXd to_time(double start, double rate, Eigen::Ref<const Eigen::MatrixXd> values,
                        Eigen::Ref<const Eigen::VectorXd> positions, Interp interp,
                        std::optional<double> fill = std::nullopt);

namespace detail {
// Second derivatives of the not-a-knot cubic spline through (x, y), x increasing (as
// CubicSpline's default boundary condition: the third derivative is continuous at x1, x_{n-2}).
Eigen::VectorXd spline_m(const Eigen::VectorXd& x, const Eigen::VectorXd& y);
}  // namespace detail

// Knots a streamed cubic spline looks beyond the interval it evaluates, on each side: the
// not-a-knot spline's second derivatives answer a change W knots away by about (2 - sqrt 3)^W
// of it (0.268^64 < 1e-36), so a window of the whole signal gives the whole-signal spline to
// rounding.
inline constexpr Eigen::Index kSplineReach = 64;

// to_space as a stream: time samples in, grid points out, memory independent of the length
// (a window of knots; the spline's reach). The same rules as to_space, decided causally:
// - glitches: find_glitches's test on each sample as it arrives (after the first five, whose
//   median is the reference); without bridge the rest of the stream is only counted and
//   finish() throws to_space's message;
// - the direction of travel is that of the first sample that moves away from the first good
//   one (to_space: first to last; the same for any monotone run);
// - a stop (samples at the position of the last kept one) keeps one sample of it: the first
//   (increasing direction) or the last (decreasing; to_space visits it backwards): the
//   others are dropped;
// - a step backwards (against the direction of travel, behind the last kept sample) is a
//   DataError naming the sample, or with drop_reversals dropped;
// - a grid step of more than kMaxGridValues values between two kept samples is refused.
// Increasing journeys come out as they go (one knot behind, kSplineReach for cubic); a
// decreasing journey's grid is spilled to a temporary file and comes out reversed after
// finish (drain). Equal to to_space on a monotone run for any block size (linear exactly; cubic
// to rounding).
class SpaceMapper {
 public:
  SpaceMapper(const ToSpaceOptions& o, int channels);
  // Time samples: positions (m) and the values' rows; returns the grid rows ready.
  Eigen::MatrixXd push(Eigen::Ref<const Eigen::VectorXd> position,
                       Eigen::Ref<const Eigen::MatrixXd> values);
  // The end: throws to_space's errors; returns the rest (increasing) or the first block.
  Eigen::MatrixXd finish();
  // After finish: the next block of a decreasing journey's grid; empty at the end.
  Eigen::MatrixXd drain();
  // The position of the first output grid point: known with the first output rows.
  double start() const { return start_; }
  Eigen::Index kept() const { return knots_; }
  Eigen::Index glitches() const { return bad_; }
  std::string glitch_text() const;  // describe_glitches of the glitches found

 private:
  void check(double p, const double* row);
  void good(Eigen::Index i, double p, const double* row);
  void keep(double u, const double* row);
  void emit(bool final);
  double value(double t, Eigen::Index left, Eigen::Index c) const;
  void window(Eigen::Index left, Eigen::Index last_final, bool final);
  void flush();
  Eigen::MatrixXd block(std::vector<double>& rows) const;

  ToSpaceOptions o_;
  int ch_;
  bool check_;
  Eigen::Index n_ = 0, good_ = 0;  // samples seen, without a glitch
  // Glitch test (find_glitches): the first five samples wait for their median.
  std::vector<double> head_p_, head_rows_;
  bool head_done_ = false, have_last_ = false, failed_ = false;
  double last_ = 0;
  Eigen::Index last_i_ = 0, bad_ = 0;
  std::vector<Eigen::Index> bad_i_;
  std::vector<double> bad_p_;
  // The first good sample, and the last one of a stop there, until the direction is known.
  bool have_first_ = false;
  double first_p_ = 0;
  std::vector<double> first_row_, latest_row_;
  int dir_ = 0;  // +1 increasing, -1 decreasing; u = dir * position increases
  // Kept knots (u, rows) from knot base_ on; knots_ kept in all.
  std::vector<double> u_, y_;
  Eigen::Index base_ = 0, knots_ = 0;
  double u_first_ = 0;
  // Grid: the next point j * spacing (in u), the last one (known at the end).
  double next_j_ = 0, end_j_ = 0;
  Eigen::Index cursor_ = 0;  // left knot of the last interval used
  // The cubic window: knots [w0_, w1_) and their second derivatives, serving left knots
  // [v0_, v1_).
  Eigen::Index w0_ = 0, w1_ = 0, v0_ = 0, v1_ = -1;
  std::vector<Eigen::VectorXd> m_;
  std::vector<double> out_;
  double start_ = 0;
  std::unique_ptr<SpillFile> spill_;  // decreasing: the grid in decreasing position
  Eigen::Index left_ = 0;             // rows of the spill not yet drained
};

// Positions of a time stream as they are read, glitches bridged as bridge_glitches does
// (find_glitches with no slack; a bad run is replaced by the straight line between the good
// samples around it, held until the next good one): the streaming form of --to-time's check.
class BridgedPositions {
 public:
  // rate of the time stream; o.max_speed (0: no check) and o.bridge.
  BridgedPositions(double rate, const ToSpaceOptions& o);
  void push(Eigen::Ref<const Eigen::VectorXd> p);
  void finish();  // throws for glitches without bridge, or when every position is one
  // Positions ready, in order; moves up to max of them into out, returns how many.
  Eigen::Index pop(std::vector<double>& out, Eigen::Index max);
  bool failed() const { return failed_; }  // a glitch without bridge: finish() will throw
  Eigen::Index glitches() const { return bad_; }
  std::string glitch_text() const;

 private:
  void check(double p);
  double rate_;
  ToSpaceOptions o_;
  Eigen::Index n_ = 0, last_i_ = -1, bad_ = 0;
  std::vector<double> head_;
  bool head_done_ = false, have_last_ = false, failed_ = false;
  double last_ = 0;
  std::vector<double> pending_;  // the bad run since the last good sample
  std::vector<double> ready_;
  std::size_t ready_at_ = 0;
  std::vector<Eigen::Index> bad_i_;
  std::vector<double> bad_p_;
};

// to_time as a stream: the space-domain stream (grid start + i / rate) pushed block by block
// and spilled to a temporary file, sampled at positions read on demand (in the order of the
// time stream's frames), each as soon as the grid around it has arrived: memory is one block of
// each whatever the order of the positions (a decreasing journey waits for the end). Equal to
// to_time for any block size (linear exactly; cubic to rounding, kSplineReach).
class TimeSampler {
 public:
  // Fills the vector with the next positions (any number); returns false at the end.
  using Positions = std::function<bool(std::vector<double>&)>;
  TimeSampler(double start, double rate, int channels, Interp interp, std::optional<double> fill,
              Positions positions);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                                            Eigen::RowMajor>>& values);
  Eigen::MatrixXd finish();
  Eigen::MatrixXd drain();  // after finish: the next block; empty at the end

 private:
  struct Chunk {
    Eigen::Index a = -1, w0 = 0, w1 = 0;  // left samples [a, a + C); rows [w0, w1)
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows;
    std::vector<Eigen::VectorXd> m;
  };
  Eigen::MatrixXd run(Eigen::Index limit);
  const Chunk& chunk(Eigen::Index left);
  double axis(Eigen::Index i) const { return start_ + static_cast<double>(i) / rate_; }
  double start_, rate_;
  int ch_;
  Interp interp_;
  std::optional<double> fill_;
  Positions positions_;
  SpillFile spill_;
  bool finished_ = false, positions_end_ = false;
  std::vector<double> pos_;
  std::size_t pos_at_ = 0;
  Eigen::Index frame_ = 0;
  Chunk cache_[2];
  int cache_next_ = 0;
};

}  // namespace rtw::dsp
