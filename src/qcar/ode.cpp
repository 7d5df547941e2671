// The quarter car's CVODE loop over a streamed input (cvode.hpp) and the forces of eq. 1.
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cvode.hpp"
#include "rtw/error.hpp"
#include "rtw/ode/cvode.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar::detail {

struct OdeStream::Scratch {
  N_Vector v = nullptr;
  ~Scratch() {
    if (v) N_VDestroy(v);
  }
};

namespace {

constexpr Eigen::Index kStopGrid = 4096;

int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  const auto* s = static_cast<const OdeStream*>(user);
  return s->rhs_at(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

int jac(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector,
        N_Vector) {
  const auto* s = static_cast<const OdeStream*>(user);
  Eigen::Matrix4d A;  // CVODE's n states in the top left
  const int n = s->jacobian_at(t, N_VGetArrayPointer(y), A);
  const bool band = SUNMatGetID(J) == SUNMATRIX_BAND;
  const int upper = std::min(3, n - 1), lower = std::min(2, n - 1);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (!band)
        SM_ELEMENT_D(J, i, j) = A(i, j);
      else if (j - i <= upper && i - j <= lower)  // the band of upper 3, lower 2; A(3, 0) is 0
        SM_ELEMENT_B(J, i, j) = A(i, j);
    }
  return 0;
}

ode::Cvode::Options cvode_options(const IntegratorOptions& o, int n) {
  return {
      .method = o.multistep == Multistep::bdf ? ode::Cvode::Method::bdf : ode::Cvode::Method::adams,
      .matrix =
          o.solver == LinearSolver::band ? ode::Cvode::Matrix::band : ode::Cvode::Matrix::dense,
      .upper = std::min(3, n - 1),
      .lower = std::min(2, n - 1),
      .newton = o.solver != LinearSolver::fixed_point};
}

// The fastest mode CVODE may meet, as a multiple of the sample rate (in Hz). A mode far above
// the sampling is not in the data, and CVODE cannot step across it in bounded work: a
// non-stiff method steps at its period, 2 pi 1e4 (about 6e4) steps a sample at this limit, within
// IntegratorOptions::max_steps. The wheel of a vehicle on its contact spring is 50-1500 Hz.
constexpr double kMaxModeRatio = 1e4;

// Refuses a parameter set whose linearisation at rest has a mode CVODE cannot integrate (a
// k_us of 1e300 N/m puts the wheel at 6e147 Hz), before any step is taken.
void check_modes(const OdeProblem& problem, double rate) {
  if (!problem.jacobian) return;
  Eigen::Matrix4d J;
  problem.jacobian(0.0, Eigen::Vector4d::Zero(), J);
  // J = [-M^-1 C, -M^-1 K; I, 0] on x = [x_s', x_us', x_s, x_us]. Its fastest mode is at least
  // the largest sqrt(K_ii / m_i) and C_ii / m_i (Rayleigh quotients of the symmetrised forms), a
  // bound that holds where an eigensolver loses itself in the scaling of a 1e300 entry.
  const double stiff = std::max({0.0, -J(0, 2), -J(1, 3)});
  const double damped = std::max(std::abs(J(0, 0)), std::abs(J(1, 1)));
  const double fastest = std::max(std::sqrt(stiff), damped) / (2 * M_PI);
  if (!std::isfinite(fastest) || fastest > kMaxModeRatio * rate)
    throw DataError("the model's fastest mode (" + format_number(fastest) + " Hz) is more than " +
                    format_number(kMaxModeRatio) + " times the sample rate (" +
                    format_number(rate) +
                    " Hz): not a vehicle CVODE can integrate; check the parameters (k_us / m_us, "
                    "k_s / m_s) or use --method exact (LTI models)");
}

}  // namespace

OdeStream::OdeStream(OdeProblem problem, double rate, const IntegratorOptions& opt)
    : problem_(std::move(problem)),
      rate_(rate),
      opt_(opt),
      n_(problem_.wheel_input ? 2 : 4),
      cv_(std::make_unique<ode::Cvode>(n_, cvode_options(opt, n_))),
      scratch_(std::make_unique<Scratch>()) {
  check_modes(problem_, rate_);
  if (problem_.wheel_input) index_ = {0, 2, 1, 3};
  scratch_->v = N_VClone(cv_->y());
  if (!scratch_->v) throw DataError("cannot allocate the CVODE integrator");
}

OdeStream::~OdeStream() = default;

long OdeStream::steps() const {
  long n = 0;
  if (started_) CVodeGetNumSteps(cv_->mem(), &n);
  return n;
}

double OdeStream::sample(Eigen::Index k) const {
  if (k >= base_ && k < received_) return w_[static_cast<std::size_t>(k - base_)];
  // Beyond either end the input continues along its end secant (one-sided end slopes).
  auto at = [this](Eigen::Index i) { return w_[static_cast<std::size_t>(i - base_)]; };
  if (received_ == 1) return at(0);
  if (k < 0) return at(0) + static_cast<double>(k) * (at(1) - at(0));
  const Eigen::Index last = received_ - 1;
  return at(last) + static_cast<double>(k - last) * (at(last) - at(last - 1));
}

double OdeStream::input(double t) const {
  // The interval [j, j + 1] that holds t, clamped to the intervals the samples define.
  const Eigen::Index hi =
      opt_.interpolant == Interpolant::linear || ended_ ? received_ - 2 : received_ - 3;
  const Eigen::Index j = std::clamp<Eigen::Index>(static_cast<Eigen::Index>(std::floor(t * rate_)),
                                                  0, std::max<Eigen::Index>(hi, 0));
  const double s = t * rate_ - static_cast<double>(j);
  const double p1 = sample(j), p2 = sample(j + 1);
  if (opt_.interpolant == Interpolant::linear) return p1 + s * (p2 - p1);
  // Catmull-Rom: the cubic Hermite interpolant with central-difference slopes, C1 at samples.
  const double p0 = sample(j - 1), p3 = sample(j + 2);
  return p1 + s * (0.5 * (p2 - p0) + s * ((p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3) +
                                          s * (1.5 * (p1 - p2) + 0.5 * (p3 - p0))));
}

int OdeStream::rhs_at(double t, const double* x, double* dx) const {
  Eigen::Vector4d d;
  if (n_ == 4) {
    problem_.rhs(input(t), Eigen::Map<const Eigen::Vector4d>(x), d);
    Eigen::Map<Eigen::Vector4d> out(dx);
    out = d;
    return 0;
  }
  problem_.rhs(input(t), Eigen::Vector4d(x[0], 0, x[1], 0), d);
  dx[0] = d[0];
  dx[1] = d[2];
  return 0;
}

int OdeStream::jacobian_at(double t, const double* x, Eigen::Matrix4d& J) const {
  if (n_ == 4) {
    problem_.jacobian(input(t), Eigen::Map<const Eigen::Vector4d>(x), J);
    return 4;
  }
  Eigen::Matrix4d A;
  problem_.jacobian(input(t), Eigen::Vector4d(x[0], 0, x[1], 0), A);
  J.setZero();
  J.topLeftCorner<2, 2>() << A(0, 0), A(0, 2), A(2, 0), A(2, 2);
  return 2;
}

void OdeStream::start() {
  double* y0 = N_VGetArrayPointer(cv_->y());
  for (int i = 0; i < n_; ++i) y0[i] = x0_[index_[static_cast<std::size_t>(i)]];
  cv_->init(detail::rhs, 0.0, this);
  Eigen::Vector4d atol;
  for (int i = 0; i < n_; ++i)
    atol[i] = opt_.atol * problem_.scale[index_[static_cast<std::size_t>(i)]];
  cv_->tolerances(opt_.rtol, atol.data());
  cv_->check(CVodeSetMaxNumSteps(cv_->mem(), opt_.max_steps), "max steps");
  if (opt_.max_order > 0) cv_->check(CVodeSetMaxOrd(cv_->mem(), opt_.max_order), "max order");
  if (problem_.jacobian && opt_.solver != LinearSolver::fixed_point)
    cv_->check(CVodeSetJacFn(cv_->mem(), detail::jac), "Jacobian");
  started_ = true;
}

void OdeStream::wheel_at(Eigen::Index k) {
  // Over [j, j + 1] the input is w(s) = p1 + c1 s + c2 s^2 + c3 s^3 (s = (t - t_j) rate, the
  // interpolant of input()), so the velocity gains T (p1 + c1/2 + c2/3 + c3/4) and the position
  // T v_j + T^2 (p1/2 + c1/6 + c2/12 + c3/20).
  const double T = 1.0 / rate_;
  for (; wheel_k_ < k; ++wheel_k_) {
    const Eigen::Index j = wheel_k_;
    // The samples j - 1 to j + 2, from w_ directly where they are all there (sample() extends
    // the ends).
    double p0, p1, p2, p3;
    if (j - 1 >= base_ && j + 2 < received_) {
      const double* w = w_.data() + (j - 1 - base_);
      p0 = w[0], p1 = w[1], p2 = w[2], p3 = w[3];
    } else {
      p0 = sample(j - 1), p1 = sample(j), p2 = sample(j + 1), p3 = sample(j + 2);
    }
    double iv, ix;
    if (opt_.interpolant == Interpolant::cubic) {
      // p1 + c1/2 + c2/3 + c3/4 and p1/2 + c1/6 + c2/12 + c3/20 in the samples.
      iv = (13.0 / 24) * (p1 + p2) - (1.0 / 24) * (p0 + p3);
      ix = (11.0 / 30) * p1 + (7.0 / 40) * p2 - (1.0 / 40) * p0 - (1.0 / 60) * p3;
    } else {
      iv = 0.5 * (p1 + p2), ix = (2 * p1 + p2) / 6;
    }
    wheel_x_ += T * wheel_v_ + T * T * ix;
    wheel_v_ += T * iv;
  }
}

void OdeStream::visit(Eigen::Index k, const Eigen::Vector4d& relative) {
  Eigen::Vector4d x = relative;
  if (problem_.wheel_input) {
    wheel_at(k);
    x[1] = wheel_v_;
    x[3] = wheel_x_;
    x[0] += wheel_v_;
    x[2] += wheel_x_;
  }
  chunk_.add(x, sample(k));
  next_ = k + 1;
  if (chunk_.size() == kChunk) {
    chunk_.flush(chunk_first_, *sink_);
    chunk_first_ = next_;
  }
}

void OdeStream::run(Eigen::Index target, Sink& sink) {
  sink.begin(std::max<Eigen::Index>(target - next_ + 1, 0));
  sink_ = &sink;
  chunk_first_ = next_;
  if (target >= 0 && next_ == 0) {
    x0_ = problem_.rest * w_[0];
    visit(0, x0_);
  }
  if (target > 0) advance(target);
  chunk_.flush(chunk_first_, sink);
  sink_ = nullptr;
}

void OdeStream::push(const Eigen::Ref<const Eigen::VectorXd>& w, Sink& sink) {
  if (ended_) throw std::logic_error("OdeStream::push after finish");
  w_.insert(w_.end(), w.data(), w.data() + w.size());
  received_ += w.size();
  // Integrate up to the last multiple of kStopGrid samples the input defines: CVODE stops there,
  // never at a block's end, so the result does not depend on how the input is split in blocks.
  const Eigen::Index ahead = opt_.interpolant == Interpolant::linear ? 1 : 2;
  const Eigen::Index last =
      std::max<Eigen::Index>((received_ - 1 - ahead) / kStopGrid, 0) * kStopGrid;
  run(received_ > 0 ? std::max(last, next_ - 1) : -1, sink);
  // Keep the samples the interpolant still needs (from the current step's interval on), the
  // ones not yet visited, and the two before the next one (the wheel's integrals, wheel_at).
  const Eigen::Index keep =
      std::min(next_ - 2, static_cast<Eigen::Index>(std::floor(tn_ * rate_)) - 2);
  if (keep - base_ > 65536 && keep - base_ > static_cast<Eigen::Index>(w_.size() / 2)) {
    w_.erase(w_.begin(), w_.begin() + (keep - base_));
    base_ = keep;
  }
}

void OdeStream::finish(Sink& sink) {
  ended_ = true;
  run(received_ - 1, sink);
}

Eigen::Vector4d OdeStream::state(const double* y) const {
  if (n_ == 4) return Eigen::Map<const Eigen::Vector4d>(y);
  return {y[0], 0, y[1], 0};
}

void OdeStream::advance(Eigen::Index last) {
  if (last < next_) return;
  if (!started_) start();
  void* mem = cv_->mem();
  N_Vector y = cv_->y();
  if (opt_.interpolant == Interpolant::linear) {
    // A stop at every sample: no step ever holds a kink of the interpolant.
    for (Eigen::Index k = next_; k <= last; ++k) {
      const double t1 = time(k);
      cv_->check(CVodeSetStopTime(mem, t1), "stop time");
      sunrealtype t = tn_;
      const int flag = CVode(mem, t1, y, &t, CV_NORMAL);
      if (flag < 0)
        cv_->check(flag, "at t = " + format_number(t) + " s (try looser --rtol/--atol)");
      tn_ = t1;
      visit(k, state(N_VGetArrayPointer(y)));
    }
    return;
  }
  // Stop at every grid point on the way (and at `last`), whatever the blocks were.
  for (Eigen::Index stop = (next_ + kStopGrid - 1) / kStopGrid * kStopGrid; next_ <= last;
       stop += kStopGrid)
    advance_to(std::min(stop, last));
}

void OdeStream::advance_to(Eigen::Index last) {
  void* mem = cv_->mem();
  N_Vector y = cv_->y();
  const double t_stop = time(last);
  cv_->check(CVodeSetStopTime(mem, t_stop), "stop time");
  // A sample within this margin of the step's end counts as inside it (the stop lands on t_stop
  // only to rounding).
  const double margin = 1e-6 / rate_;
  // CVODE's own step limit counts within one call, and a call here is one step: the budget
  // between two samples is kept here, so that no parameter set makes the loop endless.
  long steps_to_next = 0;
  while (next_ <= last) {
    sunrealtype t = tn_;
    const int flag = CVode(mem, t_stop, y, &t, CV_ONE_STEP);
    if (flag < 0) cv_->check(flag, "at t = " + format_number(t) + " s (try looser --rtol/--atol)");
    if (++steps_to_next > opt_.max_steps)
      throw DataError("CVODE took " + std::to_string(opt_.max_steps) +
                      " steps without reaching sample " + std::to_string(next_) +
                      " (t = " + format_number(time(next_)) +
                      " s): the model is too stiff for these settings (try --multistep bdf "
                      "--linear-solver dense, or --method exact for LTI models)");
    const Eigen::Index visited_before = next_;
    cv_->check(CVodeGetCurrentTime(mem, &tn_), "current time");
    int q = 1;
    cv_->check(CVodeGetLastOrder(mem, &q), "order");
    // The step's polynomial as Taylor coefficients about t_n: y(t) = sum_j c_j (t - t_n)^j,
    // c_j = y^(j)(t_n) / j! (CVODE's Nordsieck array, valid over the last step).
    taylor_.resize(static_cast<std::size_t>(q) + 1);
    double fact = 1;
    // The step's end value is the one CVODE returned (when it returned t_n itself): the longest
    // of the q + 1 sums CVodeGetDky would form is saved.
    const bool at_tn = t == tn_;
    if (at_tn) taylor_[0] = state(N_VGetArrayPointer(y));
    for (int j = at_tn ? 1 : 0; j <= q; ++j) {
      if (j > 0) fact *= j;
      cv_->check(CVodeGetDky(mem, tn_, j, scratch_->v), "dense output");
      taylor_[static_cast<std::size_t>(j)] = state(N_VGetArrayPointer(scratch_->v)) / fact;
    }
    for (; next_ <= last && time(next_) <= tn_ + margin;) {
      const double d = time(next_) - tn_;
      Eigen::Vector4d x = taylor_[static_cast<std::size_t>(q)];
      for (int j = q - 1; j >= 0; --j) x = x * d + taylor_[static_cast<std::size_t>(j)];
      visit(next_, x);
    }
    if (next_ != visited_before) steps_to_next = 0;
  }
}

OdeProblem quarter_car_problem(const QuarterCarParams& p, bool inverse, bool full) {
  const double d0 = p.hertz_compression();
  OdeProblem problem;
  if (inverse && !full) {
    // x = [x_s' - x_us', 0, x_s - x_us, 0]: the suspension's forces depend on these alone, and
    // the relative velocity's rate is the sprung mass's acceleration less the wheel's, y.
    problem.wheel_input = true;
    problem.rhs = [p, d0](double w, const Eigen::Vector4d& x, Eigen::Vector4d& dx) {
      dx << -forces(p, d0, 0.0, x).suspension / p.m_s - w, 0, x[0], 0;
    };
    problem.jacobian = [p, d0](double, const Eigen::Vector4d& x, Eigen::Matrix4d& J) {
      const Eigen::Matrix<double, 2, 4> F = force_jacobian(p, d0, 0.0, x);
      J.setZero();
      J(0, 0) = -F(0, 0) / p.m_s;
      J(0, 2) = -F(0, 2) / p.m_s;
      J(2, 0) = 1;
    };
    problem.scale = inverse_scale(p);
    return problem;
  }
  problem.rhs = [p, d0, inverse](double w, const Eigen::Vector4d& x, Eigen::Vector4d& dx) {
    const Forces f = forces(p, d0, inverse ? 0.0 : w, x);
    dx << -f.suspension / p.m_s, inverse ? w : (f.suspension + f.contact) / p.m_us, x[0], x[1];
  };
  problem.jacobian = [p, d0, inverse](double w, const Eigen::Vector4d& x, Eigen::Matrix4d& J) {
    const Eigen::Matrix<double, 2, 4> F = force_jacobian(p, d0, inverse ? 0.0 : w, x);
    J.row(0) = -F.row(0) / p.m_s;
    if (inverse)
      J.row(1).setZero();
    else
      J.row(1) = (F.row(0) + F.row(1)) / p.m_us;
    J.row(2) << 1, 0, 0, 0;
    J.row(3) << 0, 1, 0, 0;
  };
  problem.scale = state_scale(p);
  return problem;
}

Forces forces(const QuarterCarParams& p, double d0, double u, const Eigen::Vector4d& x) {
  const double rel = x[2] - x[3], vrel = x[0] - x[1];
  Forces f;
  f.suspension = p.k_s * rel + p.c * vrel;
  if (p.f_c != 0) f.suspension += p.f_c * std::tanh(vrel / p.v_c);
  if (p.k_3 != 0) f.suspension += p.k_3 * rel * rel * rel;
  if (p.c_h > 0) {
    // Hertz: compression d0 + u - x_us; the wheel leaves the rail when it is negative.
    const double d = d0 + u - x[3];
    f.contact = (d > 0 ? p.c_h * d * std::sqrt(d) : 0.0) - p.load();
  } else {
    f.contact = p.k_us * (u - x[3]);
  }
  return f;
}

Eigen::Matrix<double, 2, 4> force_jacobian(const QuarterCarParams& p, double d0, double u,
                                           const Eigen::Vector4d& x) {
  const double rel = x[2] - x[3], vrel = x[0] - x[1];
  double dv = p.c, dr = p.k_s;  // d suspension / d vrel, d rel
  if (p.f_c != 0) {
    const double th = std::tanh(vrel / p.v_c);
    dv += p.f_c * (1 - th * th) / p.v_c;
  }
  if (p.k_3 != 0) dr += 3 * p.k_3 * rel * rel;
  double dc = -p.k_us;  // d contact / d x_us
  if (p.c_h > 0) {
    const double d = d0 + u - x[3];
    dc = d > 0 ? -1.5 * p.c_h * std::sqrt(d) : 0.0;
  }
  Eigen::Matrix<double, 2, 4> J;
  J << dv, -dv, dr, -dr,  //
      0, 0, 0, dc;
  return J;
}

double contact_inverse(const QuarterCarParams& p, double d0, double contact) {
  if (p.c_h <= 0) return contact / p.k_us;
  // Hertz: d = ((F + W) / c_h)^(2/3). Out of contact (F + W <= 0) the rail is only known to be
  // at least d0 below the wheel: that bound is returned.
  const double total = contact + p.load();
  if (total <= 0) return -d0;
  const double r = std::cbrt(total / p.c_h);  // cbrt squared: a third of pow's cost
  return r * r - d0;
}

Eigen::Vector4d inverse_scale(const QuarterCarParams& p) {
  const double k = p.c_h > 0 ? 1.5 * p.c_h * std::sqrt(p.hertz_compression()) : p.k_us;
  const double damping = p.c + (p.f_c != 0 ? std::abs(p.f_c) / p.v_c : 0.0);
  return {k / damping, 1.0, k / p.k_s, 1.0};
}

Eigen::Vector4d state_scale(const QuarterCarParams& p) {
  // The contact's stiffness at the static load: k_us, or the Hertz tangent 1.5 c_h sqrt(d0).
  const double k = p.c_h > 0 ? 1.5 * p.c_h * std::sqrt(p.hertz_compression()) : p.k_us;
  const double w = std::sqrt(k / p.m_us);
  return {w, w, 1.0, 1.0};
}

}  // namespace rtw::qcar::detail
