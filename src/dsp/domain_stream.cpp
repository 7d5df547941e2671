// The time <-> space mapping as streams (rtw/dsp/domain.hpp: SpaceMapper, BridgedPositions,
// TimeSampler): the time -> space mapping's one implementation (to_space drives a SpaceMapper),
// decided as the samples arrive, in memory independent of the recording's length.
#include <algorithm>
#include <cmath>
#include <iostream>

#include "rtw/dsp/domain.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {
namespace {

constexpr double kGridEps = 1e-9;          // to_space's tolerance at the grid's ends
constexpr Eigen::Index kChunk = 4096;      // intervals served by one cubic window
constexpr Eigen::Index kTrim = 1 << 16;    // knots dropped at once from the window's front
constexpr Eigen::Index kMaxOut = 1 << 20;  // output frames per call of TimeSampler

std::string grid_too_large(double a, double b, double values) {
  return "the space grid from " + format_number(a) + " to " + format_number(b) + " m would hold " +
         format_number(values) +
         " values, more than 2^25 (a position far off? see --max-speed; or a larger --spacing)";
}

// numpy.interp on the interval [xl, xh] (to_space/interpolate's linear formula).
double linear(double xl, double yl, double xh, double yh, double t) {
  if (t == xh) return yh;
  return (yh - yl) / (xh - xl) * (t - xl) + yl;
}

// The cubic spline on [xl, xh] with second derivatives ml, mh (interpolate's cubic formula).
double cubic(double xl, double yl, double ml, double xh, double yh, double mh, double t) {
  const double h = xh - xl, a = (xh - t) / h, b = (t - xl) / h;
  return a * yl + b * yh + ((a * a * a - a) * ml + (b * b * b - b) * mh) * h * h / 6.0;
}

}  // namespace

std::vector<Carry> carry_of(const std::vector<std::string>& names) {
  std::vector<Carry> out;
  for (const auto& n : names)
    out.push_back(stage::is_validity(n) ? Carry::validity
                  : stage::is_sd(n)     ? Carry::linear
                                        : Carry::signal);
  return out;
}

// ---- SpaceMapper ----

SpaceMapper::SpaceMapper(const ToSpaceOptions& o, int channels, int direction)
    : o_(o), ch_(channels), glitches_(o.rate, o.max_speed, o.spacing), dir_(direction) {
  if (!(o.spacing > 0)) throw UsageError("--spacing must be positive");
}

Eigen::MatrixXd SpaceMapper::push(Eigen::Ref<const Eigen::VectorXd> position,
                                  Eigen::Ref<const Eigen::MatrixXd> values, Eigen::Index max_rows,
                                  const Eigen::Index* numbers) {
  limit_ = max_rows;
  numbers_ = numbers, numbers_from_ = n_;
  std::vector<double> row(static_cast<std::size_t>(ch_));
  for (Eigen::Index i = 0; i < position.size(); ++i) {
    for (int c = 0; c < ch_; ++c) row[c] = values(i, c);
    sample(position(i), row.data());
  }
  advance(max_rows);
  numbers_ = nullptr;
  return dir_ < 0 ? Eigen::MatrixXd(0, ch_) : block(out_);
}

void SpaceMapper::sample(double p, const double* row) {
  ++n_;
  // The rows of the samples the glitch test holds back (the first five) wait beside it.
  const bool waits =
      glitches_.active() && head_n_ == static_cast<Eigen::Index>(glitches_.waiting());
  if (waits && head_n_ < static_cast<Eigen::Index>(SpeedGlitches::kHead))
    head_rows_.insert(head_rows_.end(), row, row + ch_), ++head_n_;
  auto decided = [&](Eigen::Index i, double q, bool glitch) {
    if (glitch) {
      if (!o_.bridge) failed_ = true;  // from here on only counted: finish() throws
      bridging_ = true;
      return;
    }
    if (!failed_) good(i, q, i < head_n_ ? head_rows_.data() + i * ch_ : row);
  };
  glitches_.push(p, decided);
  if (glitches_.waiting() == 0 && head_n_ > 0) head_rows_.clear(), head_n_ = -1;
}

void SpaceMapper::good(Eigen::Index i, double p, const double* row) {
  ++good_;
  if (!have_first_) {
    have_first_ = true, first_p_ = p;
    first_row_.assign(row, row + ch_);
    latest_row_ = first_row_;
    if (dir_ != 0) keep(dir_ * p, row);
    return;
  }
  if (knots_ == 0) {
    if (p == first_p_) {  // a stop before the first move
      latest_row_.assign(row, row + ch_);
      return;
    }
    dir_ = p > first_p_ ? 1 : -1;
    keep(dir_ * first_p_, dir_ > 0 ? first_row_.data() : latest_row_.data());
  }
  const double u = dir_ * p, last = u_.back();
  if (u == last) {  // a stop: the first sample (increasing) or the last (decreasing) stays
    if (dir_ < 0) std::copy(row, row + ch_, y_.end() - ch_);
    return;
  }
  if (u < last) {
    if (o_.drop_reversals) return;
    const Eigen::Index number = numbers_ ? numbers_[i - numbers_from_] : i;
    throw DataError("position is not monotone: sample " + std::to_string(number) + " at " +
                    format_number(p) + " m goes back past " + format_number(dir_ * last) +
                    " m (use --drop-reversals to skip such samples)");
  }
  keep(u, row);
}

void SpaceMapper::keep(double u, const double* row) {
  const double s = o_.spacing;
  if (knots_ == 0) {
    u_first_ = u;
    next_j_ = first_j_ = std::ceil(u / s - kGridEps);
    if (dir_ > 0) start_ = next_j_ * s;  // decreasing: known at the end
  } else {
    // Refused before the grid between the two samples is computed: such a step is a position
    // far off (see --max-speed), not a journey.
    const double from = u_.back(),
                 points = std::floor(u / s + kGridEps) - std::ceil(from / s - kGridEps) + 1;
    const double values_needed = points * std::max(1, ch_);
    if (values_needed > kMaxGridValues)
      throw DataError(grid_too_large(std::min(dir_ * from, dir_ * u),
                                     std::max(dir_ * from, dir_ * u), values_needed));
  }
  u_.push_back(u);
  y_.insert(y_.end(), row, row + ch_);
  bridged_.push_back(bridging_ && knots_ > 0);
  bridging_ = false;
  ++knots_;
  advance(limit_);
}

// The value of channel c at t (in u) on the interval from knot `left`, in the journey's own
// orientation, so that the arithmetic is to_space's (which visits a decreasing journey
// backwards: x = -u ascending).
Carry SpaceMapper::carry(Eigen::Index c) const {
  return c < static_cast<Eigen::Index>(o_.carry.size()) ? o_.carry[static_cast<std::size_t>(c)]
                                                        : Carry::signal;
}

double SpaceMapper::value(double t, Eigen::Index left, Eigen::Index c) const {
  const Eigen::Index a = left - base_, b = a + 1;
  const double ya = y_[a * ch_ + c], yb = y_[b * ch_ + c];
  const Carry k = carry(c);
  if (k == Carry::validity) {
    // The knots the point is interpolated from: the one it falls on, else both.
    const double at = dir_ > 0 ? t : -t, pa = dir_ > 0 ? u_[a] : -u_[a],
                 pb = dir_ > 0 ? u_[b] : -u_[b];
    if (at == pa) return stage::is_valid(ya) ? 1.0 : 0.0;
    if (at == pb) return stage::is_valid(yb) ? 1.0 : 0.0;
    // Between knots across bridged positions the track under the samples is not known.
    if (bridged_[static_cast<std::size_t>(b)]) return 0.0;
    return stage::is_valid(ya) && stage::is_valid(yb) ? 1.0 : 0.0;
  }
  const bool cub = o_.interp == Interp::cubic && k == Carry::signal;
  if (dir_ > 0) {
    if (t == u_[a]) return ya;
    if (!cub) return linear(u_[a], ya, u_[b], yb, t);
    return cubic(u_[a], ya, m_[c](left - w0_), u_[b], yb, m_[c](left + 1 - w0_), t);
  }
  // Decreasing: the interval in positions is [-u_b, -u_a].
  const double x = -t;
  if (x == -u_[b]) return yb;
  if (!cub) return linear(-u_[b], yb, -u_[a], ya, x);
  // The window's second derivatives are stored in ascending position (reversed knots).
  const Eigen::Index mb = (w1_ - 1) - (left + 1), ma = (w1_ - 1) - left;
  return cubic(-u_[b], yb, m_[c](mb), -u_[a], ya, m_[c](ma), x);
}

// Second derivatives of the spline over knots around left ones [left, left + kChunk).
void SpaceMapper::window(Eigen::Index left, Eigen::Index last_final, bool final) {
  v0_ = left;
  v1_ = std::min(left + kChunk, last_final - 1);
  w0_ = std::max(base_, left - kSplineReach);
  w1_ = final ? last_final : std::min(last_final, v1_ + 1 + kSplineReach);
  const Eigen::Index n = w1_ - w0_;
  Eigen::VectorXd x(n), y(n);
  m_.assign(static_cast<std::size_t>(ch_), {});
  for (int c = 0; c < ch_; ++c) {
    if (carry(c) != Carry::signal) continue;  // (never a spline)
    for (Eigen::Index k = 0; k < n; ++k) {
      // Ascending position: u itself, or reversed and negated (decreasing journeys).
      const Eigen::Index g = dir_ > 0 ? w0_ + k : w1_ - 1 - k;
      x(k) = dir_ * u_[g - base_];
      y(k) = y_[(g - base_) * ch_ + c];
    }
    m_[c] = detail::spline_m(x, y);
  }
}

// Grid rows into out_ until `limit` rows are held (true: more may be ready) or until the knots
// run out. Which rows and windows are computed does not depend on when emit is called: the
// cursor and the windows follow the grid, the knots only gate them.
bool SpaceMapper::emit(bool final, Eigen::Index limit) {
  // Every kept knot is final but the last (a stop in the decreasing direction replaces it).
  const Eigen::Index nf = final ? knots_ : knots_ - 1;
  if (nf < 2 || dir_ == 0) return false;
  const double s = o_.spacing, u_last = u_.back();
  const bool cub = o_.interp == Interp::cubic;
  bool held_back = false;
  for (;;) {
    if (final && next_j_ > end_j_) break;
    if (held() >= limit) {
      held_back = true;
      break;
    }
    double t = std::max(next_j_ * s, u_first_);
    if (final) t = std::min(t, u_last);
    // The left knot: the last one below t (0 at the first knot).
    while (cursor_ + 1 < nf && u_[cursor_ + 1 - base_] < t) ++cursor_;
    if (cursor_ + 1 >= nf) {
      if (!final) break;  // beyond the last final knot: wait
      cursor_ = nf - 2;
    }
    if (!final && u_[cursor_ + 1 - base_] < t) break;
    if (cub && (cursor_ < v0_ || cursor_ >= v1_ || (final && w1_ != nf))) {
      if (!final && cursor_ + kChunk + 1 + kSplineReach > nf) break;  // the window's reach
      window(cursor_, nf, final);
    }
    for (int c = 0; c < ch_; ++c) out_.push_back(value(t, cursor_, c));
    next_j_ += 1;
  }
  // Drop the knots no window will need again.
  const Eigen::Index keep_from = std::min(cursor_, cub ? w0_ : cursor_) - 1;
  if (keep_from - base_ > kTrim) {
    const Eigen::Index drop = keep_from - base_;
    u_.erase(u_.begin(), u_.begin() + drop);
    y_.erase(y_.begin(), y_.begin() + drop * ch_);
    bridged_.erase(bridged_.begin(), bridged_.begin() + drop);
    base_ += drop;
  }
  return held_back;
}

// The rows ready after the knots so far: the non-final rows first, then (after finish) the
// final ones, as a stream that had every row taken at once would have computed them.
bool SpaceMapper::produce(Eigen::Index limit) {
  if (!ended_) return emit(false, limit);
  if (!final_) {
    if (emit(false, limit)) return true;
    final_ = true;
  }
  return emit(true, limit);
}

// Increasing: up to `limit` rows held for the caller. Decreasing: everything ready, through the
// spill a block at a time (nothing when the caller asks for no rows).
void SpaceMapper::advance(Eigen::Index limit) {
  if (dir_ >= 0) {
    produce(limit);
    return;
  }
  if (limit == 0) return;
  while (produce(kBlockFrames)) flush();
  flush();
}

void SpaceMapper::flush() {
  if (out_.empty()) return;
  if (!spill_) spill_ = std::make_unique<SpillFile>(static_cast<std::size_t>(ch_));
  spill_->append(out_.data(), out_.size() / static_cast<std::size_t>(ch_));
  out_.clear();
}

Eigen::MatrixXd SpaceMapper::block(std::vector<double>& rows) const {
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size()) / std::max(1, ch_);
  Eigen::MatrixXd m(n, ch_);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int c = 0; c < ch_; ++c) m(i, c) = rows[i * ch_ + c];
  rows.clear();
  return m;
}

Eigen::MatrixXd SpaceMapper::finish(Eigen::Index max_rows) {
  if (n_ < 2) throw DataError("--to-space needs at least two samples");
  glitches_.finish([&](Eigen::Index i, double q, bool glitch) {
    if (glitch) {
      if (!o_.bridge) failed_ = true;
      return;
    }
    if (!failed_) good(i, q, head_rows_.data() + i * ch_);
  });
  if (failed_) throw DataError(glitch_text() + "; --bridge skips them");
  if (good_ < 2) throw DataError("fewer than two samples without a position glitch");
  if (dir_ == 0) throw DataError("the position channel does not move (first and last equal)");
  if (knots_ < 2) throw DataError("fewer than two samples with increasing position");
  const double s = o_.spacing;
  end_j_ = std::floor(u_.back() / s + kGridEps);
  if (end_j_ < first_j_) throw DataError("the positions cover less than one grid spacing");
  ended_ = true;
  limit_ = max_rows;
  if (dir_ < 0) {
    start_ = -end_j_ * s;  // the first grid point in position is the last one computed
    return drain(max_rows);
  }
  advance(max_rows);
  return block(out_);
}

Eigen::MatrixXd SpaceMapper::drain(Eigen::Index max_rows) {
  if (dir_ < 0) return ended_ ? from_spill(max_rows) : Eigen::MatrixXd(0, ch_);
  limit_ = max_rows;
  advance(max_rows);
  return block(out_);
}

Eigen::MatrixXd SpaceMapper::from_spill(Eigen::Index max_rows) {
  if (max_rows == 0) return Eigen::MatrixXd(0, ch_);
  if (!spilled_) {
    spilled_ = true;
    advance(kAll);
    left_ = spill_ ? static_cast<Eigen::Index>(spill_->rows()) : 0;
  }
  if (left_ == 0) return Eigen::MatrixXd(0, ch_);
  const Eigen::Index n = std::min({left_, kBlockFrames, max_rows});
  left_ -= n;
  std::vector<double> rows(static_cast<std::size_t>(n * ch_));
  spill_->read(static_cast<std::size_t>(left_), static_cast<std::size_t>(n), rows.data());
  Eigen::MatrixXd m(n, ch_);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int c = 0; c < ch_; ++c) m(n - 1 - i, c) = rows[i * ch_ + c];
  return m;
}

Eigen::Index SpaceMapper::points() const {
  return static_cast<Eigen::Index>(end_j_ - first_j_) + 1;
}

void SpaceMapper::refuse_grid_above(double max_values) const {
  const double values = static_cast<double>(points()) * std::max(1, ch_);
  if (values > max_values)
    throw DataError(grid_too_large(std::min(dir_ * u_first_, dir_ * u_.back()),
                                   std::max(dir_ * u_first_, dir_ * u_.back()), values));
}

// ---- BridgedPositions ----

BridgedPositions::BridgedPositions(double rate, const ToSpaceOptions& o)
    : bridge_(o.bridge), glitches_(rate, o.max_speed, 0) {}

void BridgedPositions::push(Eigen::Ref<const Eigen::VectorXd> p) {
  auto decided = [&](Eigen::Index, double q, bool glitch) {
    if (glitch && !bridge_) failed_ = true;
    if (!failed_) line_.push(q, glitch);
  };
  for (Eigen::Index i = 0; i < p.size(); ++i) glitches_.push(p(i), decided);
}

void BridgedPositions::finish() {
  glitches_.finish([&](Eigen::Index, double q, bool glitch) {
    if (glitch && !bridge_) failed_ = true;
    if (!failed_) line_.push(q, glitch);
  });
  if (failed_) throw DataError(glitch_text() + "; --bridge skips them");
  if (!line_.finish()) throw DataError("every reference position is a glitch");
  if (glitches()) std::cerr << "rtw-resample: warning: bridged " << glitch_text() << "\n";
}

Eigen::Index BridgedPositions::pop(std::vector<double>& out, Eigen::Index max) {
  std::vector<double>& ready = line_.ready();
  const auto n = std::min<std::size_t>(ready.size() - ready_at_, static_cast<std::size_t>(max));
  out.insert(out.end(), ready.begin() + static_cast<std::ptrdiff_t>(ready_at_),
             ready.begin() + static_cast<std::ptrdiff_t>(ready_at_ + n));
  ready_at_ += n;
  if (ready_at_ == ready.size()) ready.clear(), ready_at_ = 0;
  return static_cast<Eigen::Index>(n);
}

// ---- TimeSampler ----

TimeSampler::TimeSampler(double start, double rate, int channels, Interp interp,
                         std::optional<double> fill, Positions positions)
    : start_(start),
      rate_(rate),
      ch_(channels),
      interp_(interp),
      fill_(fill),
      positions_(std::move(positions)),
      spill_(static_cast<std::size_t>(channels)) {}

Eigen::MatrixXd TimeSampler::push(
    const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>&
        values) {
  if (values.rows()) spill_.append(values.data(), static_cast<std::size_t>(values.rows()));
  return run(kMaxOut);
}

Eigen::MatrixXd TimeSampler::finish() {
  finished_ = true;
  if (spill_.rows() < 2) throw DataError("the space-domain stream needs at least two samples");
  return run(kMaxOut);
}

Eigen::MatrixXd TimeSampler::drain() {
  return run(kMaxOut);
}

// The rows around left samples [a, a + kChunk) (and for cubic the spline's reach beyond).
const TimeSampler::Chunk& TimeSampler::chunk(Eigen::Index left) {
  const Eigen::Index a = left / kChunk * kChunk;
  for (const Chunk& c : cache_)
    if (c.a == a) return c;
  Chunk& c = cache_[cache_next_];
  cache_next_ ^= 1;
  const Eigen::Index n = static_cast<Eigen::Index>(spill_.rows());
  const Eigen::Index reach = interp_ == Interp::cubic ? kSplineReach : 0;
  c.a = a;
  c.w0 = std::max<Eigen::Index>(0, a - reach);
  c.w1 = std::min(n, a + kChunk + 1 + reach);
  c.rows.resize(c.w1 - c.w0, ch_);
  spill_.read(static_cast<std::size_t>(c.w0), static_cast<std::size_t>(c.w1 - c.w0), c.rows.data());
  c.m.clear();
  if (interp_ == Interp::cubic) {
    Eigen::VectorXd x(c.w1 - c.w0);
    for (Eigen::Index k = 0; k < x.size(); ++k) x(k) = axis(c.w0 + k);
    for (int ch = 0; ch < ch_; ++ch) c.m.push_back(detail::spline_m(x, c.rows.col(ch)));
  }
  return c;
}

Eigen::MatrixXd TimeSampler::run(Eigen::Index limit) {
  const Eigen::Index n = static_cast<Eigen::Index>(spill_.rows());
  const Eigen::Index reach = interp_ == Interp::cubic ? kSplineReach : 0;
  const double lo = start_, tol = 1e-9 / rate_;
  std::vector<double> out;
  Eigen::Index made = 0;
  while (made < limit) {
    if (pos_at_ == pos_.size()) {
      pos_.clear(), pos_at_ = 0;
      if (positions_end_) break;
      if (!positions_(pos_)) positions_end_ = true;
      continue;
    }
    const double p = pos_[pos_at_];
    // Decided when the grid around p has arrived (every position, at the end).
    if (!finished_) {
      // Outside below, or beyond what has arrived: the end decides.
      const double f = std::floor((p - start_) * rate_) + 1;
      if (n < 2 || p < lo - tol || !(f < static_cast<double>(n))) break;
      const auto left = static_cast<Eigen::Index>(f);  // the interval's right sample, or one more
      if ((left / kChunk + 1) * kChunk + 1 + reach > n) break;
    }
    const double hi = axis(n - 1);
    if (finished_ && !(p >= lo - tol && p <= hi + tol)) {
      if (!fill_)
        throw DataError("position " + format_number(p) + " m of frame " + std::to_string(frame_) +
                        " is outside the space-domain stream [" + format_number(lo) + ", " +
                        format_number(hi) + "] m (use --fill VALUE)");
      out.insert(out.end(), static_cast<std::size_t>(ch_), *fill_);
    } else {
      double t = std::max(p, lo);
      if (finished_) t = std::min(t, hi);
      // interpolate's interval: x_j <= t < x_{j+1}, j at most n - 2.
      Eigen::Index j = std::clamp<Eigen::Index>(
          static_cast<Eigen::Index>(std::floor((t - start_) * rate_)), 0, n - 2);
      while (j > 0 && axis(j) > t) --j;
      while (j + 2 < n && axis(j + 1) <= t) ++j;
      const Chunk& c = chunk(j);
      const Eigen::Index r = j - c.w0;
      const double xl = axis(j), xh = axis(j + 1);
      for (int ch = 0; ch < ch_; ++ch) {
        const double yl = c.rows(r, ch), yh = c.rows(r + 1, ch);
        out.push_back(interp_ == Interp::linear
                          ? linear(xl, yl, xh, yh, t)
                          : cubic(xl, yl, c.m[ch](r), xh, yh, c.m[ch](r + 1), t));
      }
    }
    ++pos_at_, ++frame_, ++made;
  }
  Eigen::MatrixXd m(made, ch_);
  for (Eigen::Index i = 0; i < made; ++i)
    for (int c = 0; c < ch_; ++c) m(i, c) = out[i * ch_ + c];
  return m;
}

}  // namespace rtw::dsp
