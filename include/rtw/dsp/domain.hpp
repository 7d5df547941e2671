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

#include "rtw/dsp/glitch.hpp"
#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

enum class Interp { linear, cubic };
Interp parse_interp(const std::string& name);  // "linear" | "cubic" (UsageError)

// Interpolation of samples (x strictly increasing) at points xq inside [x0, x_last]:
// linear = numpy.interp, cubic = scipy.interpolate.CubicSpline (not-a-knot ends).
Eigen::MatrixXd interpolate(Eigen::Ref<const Eigen::VectorXd> x,
                            Eigen::Ref<const Eigen::MatrixXd> y,
                            Eigen::Ref<const Eigen::VectorXd> xq, Interp interp);

// Most values (grid points x channels) a space grid held in memory (to_space), or the grid
// between two samples (SpaceMapper), may have: 2^25, 256 MB of doubles. A longer step comes
// from a position far beyond the journey, not from a journey. (A streamed grid has no limit.)
inline constexpr double kMaxGridValues = 33554432;

// How a channel is carried onto a new grid. A signal: by the interpolation asked for. A validity
// companion (NAME_valid, rtw/stage/companions.hpp): 1 where every sample the point is
// interpolated from is valid (both neighbours; the one sample a point falls on), 0 elsewhere,
// never a value in between. An SD companion (NAME_sd): linearly whatever the interpolation (a
// spline of an error bar overshoots below 0 and rings across a step of it).
enum class Carry { signal, validity, linear };
// The carry of each channel by its name: validity and SD companions as such, the rest signals.
std::vector<Carry> carry_of(const std::vector<std::string>& names);

struct ToSpaceOptions {
  double spacing = 0.002;  // metres between grid points
  Interp interp = Interp::linear;
  bool drop_reversals = false;  // skip samples moving backwards instead of refusing them
  // Position glitches (the speed rule of rtw/dsp/glitch.hpp, at the time stream's `rate`):
  // refused (DataError saying how many and where) unless bridge: then the glitched samples are
  // skipped, as if they had not been recorded.
  double rate = 0;         // of the time stream; 0: no glitch check
  double max_speed = 100;  // m/s (360 km/h)
  bool bridge = false;
  std::vector<Carry> carry;  // per channel (the values' columns); empty: every one a signal
};

struct SpaceSignal {
  Eigen::MatrixXd values;     // grid points x channels
  double start = 0;           // position of the first grid point (m)
  Eigen::Index kept = 0;      // time samples used
  Eigen::Index glitches = 0;  // samples skipped as position glitches (bridge)
  std::string glitch_text;    // SpeedGlitches::describe, empty without
};

// Maps time samples onto the uniform grid k * spacing covering the positions travelled: a
// SpaceMapper (below: the rules) over the whole signal. The whole signal is known, so the
// direction of travel is that from the first to the last sample without a glitch, and a journey
// in the decreasing direction is visited backwards (the grid increases; of a stop the last
// sample in time stays, a step back is judged against the samples after it). A grid of more
// than kMaxGridValues values is refused before it is allocated.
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

// to_space as a stream: time samples in, grid points out, memory independent of the length of
// both (a window of knots; the spline's reach). The rules, decided causally:
// - position glitches: the speed rule of rtw/dsp/glitch.hpp with one spacing of slack (o.rate,
//   o.max_speed); without bridge the rest of the stream is only counted and finish() throws;
// - the direction of travel is `direction` if given, else that of the first sample that moves
//   away from the first good one;
// - a stop (samples at the position of the last kept one) keeps one sample of it: the first
//   (increasing direction) or the last (decreasing): the others are dropped;
// - a step backwards (against the direction of travel, behind the last kept sample) is a
//   DataError naming the sample, or with drop_reversals dropped;
// - a grid step of more than kMaxGridValues values between two kept samples is refused (a
//   position far off, not a journey).
// Increasing journeys come out as they go (one knot behind, kSplineReach for cubic), at most
// max_rows rows per call: what a call holds back comes from the next one (drain). A decreasing
// journey's grid is spilled to a temporary file and comes out reversed after finish (drain).
// The output does not depend on the block sizes or the row limits (linear and cubic alike).
class SpaceMapper {
 public:
  static constexpr Eigen::Index kAll = Eigen::Index(1) << 62;
  // direction: +1 or -1 if known (to_space: first to last good sample), 0: from the data.
  SpaceMapper(const ToSpaceOptions& o, int channels, int direction = 0);
  // Time samples: positions (m) and the values' rows; returns up to max_rows grid rows ready.
  // numbers (one per sample, without the glitch check only) are the samples' numbers in
  // messages, if they are not the count from 0.
  Eigen::MatrixXd push(Eigen::Ref<const Eigen::VectorXd> position,
                       Eigen::Ref<const Eigen::MatrixXd> values, Eigen::Index max_rows = kAll,
                       const Eigen::Index* numbers = nullptr);
  // The end: throws the data's errors; returns up to max_rows of the rest (a decreasing
  // journey: at most a block).
  Eigen::MatrixXd finish(Eigen::Index max_rows = kAll);
  // The next rows (up to max_rows; a decreasing journey's after finish, at most a block): those
  // a limited push or finish held back. Empty when none are ready.
  Eigen::MatrixXd drain(Eigen::Index max_rows = kBlockFrames);
  // The position of the first output grid point: known with the first output rows.
  double start() const { return start_; }
  Eigen::Index kept() const { return knots_; }
  Eigen::Index glitches() const { return glitches_.count(); }
  std::string glitch_text() const { return glitches_.describe(); }
  // After finish: the grid's points, and a DataError if they hold more than max_values values
  // (a caller that holds the whole grid checks before it allocates).
  Eigen::Index points() const;
  void refuse_grid_above(double max_values) const;

 private:
  void sample(double p, const double* row);
  void good(Eigen::Index i, double p, const double* row);
  void keep(double u, const double* row);
  void advance(Eigen::Index limit);
  bool produce(Eigen::Index limit);
  bool emit(bool final, Eigen::Index limit);
  double value(double t, Eigen::Index left, Eigen::Index c) const;
  Carry carry(Eigen::Index c) const;
  void window(Eigen::Index left, Eigen::Index last_final, bool final);
  void flush();
  Eigen::MatrixXd from_spill(Eigen::Index max_rows);
  Eigen::MatrixXd block(std::vector<double>& rows) const;
  Eigen::Index held() const { return static_cast<Eigen::Index>(out_.size()) / ch_; }

  ToSpaceOptions o_;
  int ch_;
  Eigen::Index n_ = 0, good_ = 0;          // samples seen, without a glitch
  const Eigen::Index* numbers_ = nullptr;  // push's numbers, for samples numbers_from_ on
  Eigen::Index numbers_from_ = 0;
  SpeedGlitches glitches_;
  std::vector<double> head_rows_;  // the rows of the samples the glitch test holds back
  Eigen::Index head_n_ = 0;
  bool failed_ = false;  // a glitch without bridge: the rest is only counted
  // The first good sample, and the last one of a stop there, until the direction is known.
  bool have_first_ = false;
  double first_p_ = 0;
  std::vector<double> first_row_, latest_row_;
  int dir_ = 0;  // +1 increasing, -1 decreasing; u = dir * position increases
  // Kept knots (u, rows) from knot base_ on; knots_ kept in all.
  std::vector<double> u_, y_;
  // bridged_[k]: the interval from knot k - 1 to knot k spans bridged glitches (--bridge): a
  // validity channel is 0 inside it.
  std::vector<bool> bridged_;
  bool bridging_ = false;  // a glitch was bridged since the last knot
  Eigen::Index base_ = 0, knots_ = 0;
  double u_first_ = 0;
  // Grid: the next point j * spacing (in u), the first and the last one (known at the end).
  double next_j_ = 0, first_j_ = 0, end_j_ = 0;
  Eigen::Index limit_ = kAll;  // rows a push may hold in out_ (increasing)
  bool ended_ = false, final_ = false, spilled_ = false;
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

// Positions of a time stream as they are read, glitches found by the speed rule of
// rtw/dsp/glitch.hpp (no slack) and bridged by its straight line: --to-time's reference.
class BridgedPositions {
 public:
  // rate of the time stream; o.max_speed (0: no check) and o.bridge.
  BridgedPositions(double rate, const ToSpaceOptions& o);
  void push(Eigen::Ref<const Eigen::VectorXd> p);
  void finish();  // throws for glitches without bridge, or when every position is one
  // Positions ready, in order; moves up to max of them into out, returns how many.
  Eigen::Index pop(std::vector<double>& out, Eigen::Index max);
  bool failed() const { return failed_; }  // a glitch without bridge: finish() will throw
  Eigen::Index glitches() const { return glitches_.count(); }
  std::string glitch_text() const { return glitches_.describe(); }

 private:
  bool bridge_, failed_ = false;
  SpeedGlitches glitches_;
  LineBridge line_;
  std::size_t ready_at_ = 0;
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
