// The quarter car streamed (rtw/qcar/qcar.hpp): simulate and invert as stage kernels of one
// channel, their recursions (the exact discretisation, CVODE) carrying the state across blocks,
// and the inverse's drift suppression streamed like rtw-filter (a ZeroPhaseFilter).
#include <Eigen/LU>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "cvode.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {

namespace {

// The state at every sample, block by block, from rest * w[0]: the exact discretisation's
// recursion x[k+1] = P x[k] + Q0 w[k] + Q1 w[k+1], or CVODE (OdeStream).
class StateSource {
 public:
  struct Recursion {
    Eigen::Matrix4d P;
    Eigen::Vector4d Q0, Q1;
  };
  StateSource(const Recursion& r, const Eigen::Vector4d& rest) : exact_(r), rest_(rest) {}
  StateSource(detail::OdeProblem problem, double rate, const IntegratorOptions& opt)
      : ode_(std::make_unique<detail::OdeStream>(std::move(problem), rate, opt)) {}

  void push(const Eigen::Ref<const Eigen::VectorXd>& w, detail::Sink& sink) {
    if (ode_) return ode_->push(w, sink);
    sink.begin(w.size());
    Eigen::Index first = received_;
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      const Recursion& r = *exact_;
      x_ = received_ == 0 ? Eigen::Vector4d(rest_ * w[i])
                          : Eigen::Vector4d(r.P * x_ + r.Q0 * last_ + r.Q1 * w[i]);
      last_ = w[i];
      ++received_;
      chunk_.add(x_, w[i]);
      if (chunk_.size() == detail::kChunk) {
        chunk_.flush(first, sink);
        first = received_;
      }
    }
    chunk_.flush(first, sink);
  }
  void finish(detail::Sink& sink) {
    if (ode_) return ode_->finish(sink);
    sink.begin(0);
  }
  long steps() const { return ode_ ? ode_->steps() : 0; }

 private:
  std::optional<Recursion> exact_;
  Eigen::Vector4d rest_ = Eigen::Vector4d::Zero();
  Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
  double last_ = 0;
  Eigen::Index received_ = 0;
  detail::ChunkBuffer chunk_;
  std::unique_ptr<detail::OdeStream> ode_;
};

// A kernel of one channel whose output at a sample is a function of the input and the state
// there (write), the states coming from a StateSource.
class StateKernel : public stage::Kernel, private detail::Sink {
 public:
  explicit StateKernel(Eigen::Index cols) : cols_(cols) {}
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    source_->push(x.col(0), *this);
    return std::move(out_);
  }
  Eigen::MatrixXd finish() override {
    source_->finish(*this);
    return std::move(out_);
  }
  long steps() const { return source_->steps(); }

 protected:
  // Rows `at` to at + s.n of `out` from the states.
  virtual void write(const detail::States& s, Eigen::Index at, Eigen::MatrixXd& out) const = 0;
  std::optional<StateSource> source_;

 private:
  void begin(Eigen::Index n) override {
    out_.resize(n, cols_);
    at_ = 0;
  }
  void take(const detail::States& s) override {
    write(s, at_, out_);
    at_ += s.n;
  }
  Eigen::Index cols_, at_ = 0;
  Eigen::MatrixXd out_;
};

// The forward model of eqs. 1-6: profile in, ABA (and the states) out.
class SimulateKernel : public StateKernel {
 public:
  SimulateKernel(const QuarterCarParams& p, double rate, const IntegratorOptions& opt, bool states,
                 Hold hold)
      : StateKernel(states ? 6 : 1), p_(p), d0_(p.hertz_compression()), states_(states) {
    const Eigen::Vector4d rest(0, 0, 1, 1);  // at rest in the static equilibrium on u[0]
    if (opt.method == Method::exact) {
      if (!p.linear())
        throw DataError("--method exact needs the LTI model: c_h, f_c and k_3 must be 0");
      const Discrete d = discretise(state_space(p), 1.0 / rate, hold);
      source_.emplace(StateSource::Recursion{d.Phi, d.G0, d.G1}, rest);
      return;
    }
    detail::OdeProblem problem = detail::quarter_car_problem(p, false);
    problem.rest = rest;
    source_.emplace(std::move(problem), rate, opt);
  }

 private:
  // The wheel's acceleration from the forces of eq. 1 (for the LTI model C x + D u).
  void write(const detail::States& s, Eigen::Index at, Eigen::MatrixXd& out) const override {
    s.each([&](Eigen::Index i, double w, const Eigen::Vector4d& x) {
      const detail::Forces f = detail::forces(p_, d0_, w, x);
      out(at + i, 0) = (f.suspension + f.contact) / p_.m_us;
      if (states_) out.row(at + i).tail<5>() << x[2], x[3], x[0], x[1], f.contact;
    });
  }

  QuarterCarParams p_;
  double d0_;
  bool states_;
};

// The zero-phase high-pass of the drift suppression, streamed: the ZeroPhaseFilter of rtw-filter
// with the odd extension of 3 periods of the cut-off. A signal not longer than that pad is
// filtered whole with the pad shortened to n - 1, as highpass_zero_phase does.
class DriftKernel : public stage::Kernel {
 public:
  DriftKernel(double rate, double cutoff, int threads)
      : sos_(dsp::design_butterworth(2, dsp::BandType::highpass, {cutoff}, rate)),
        rate_(rate),
        cutoff_(cutoff),
        pad_(static_cast<Eigen::Index>(std::ceil(3.0 * rate / cutoff))),
        threads_(threads) {}

  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    if (filter_) return filter_->push(x);
    head_.insert(head_.end(), x.data(), x.data() + x.rows());
    if (static_cast<Eigen::Index>(head_.size()) <= pad_) return Eigen::MatrixXd(0, 1);
    dsp::ZeroPhaseFilter::Options o;
    o.pad = {dsp::PadType::odd, static_cast<int>(pad_)};
    o.threads = threads_;
    // Blocks of one overlap (not rtw-filter's four): at a cut-off of 1 Hz or below the overlap
    // is several seconds, and the frames held back (with the input channels the stage keeps)
    // are the memory; the filter itself is cheap.
    o.block = std::max<Eigen::Index>(65536, dsp::settle_length(sos_));
    filter_ = std::make_unique<dsp::ZeroPhaseFilter>(sos_, 1, o);
    Eigen::MatrixXd out =
        filter_->push(Eigen::Map<const Eigen::MatrixXd>(head_.data(), head_.size(), 1));
    head_ = {};
    return out;
  }

  Eigen::MatrixXd finish() override {
    if (filter_) return filter_->finish();
    const Eigen::Map<const Eigen::VectorXd> x(head_.data(), head_.size());
    return highpass_zero_phase(x, rate_, cutoff_);
  }

 private:
  dsp::Sos sos_;
  double rate_, cutoff_;
  Eigen::Index pad_;
  int threads_;
  std::vector<double> head_;
  std::unique_ptr<dsp::ZeroPhaseFilter> filter_;
};

// The inverse of eqs. 7-8: ABA in, the profile before the drift suppression out. The wheel's
// acceleration is the input (x_us'' = y), the sprung mass follows through the suspension, and the
// contact law inverted gives the profile: u = x_us + contact_inverse(m_us y - F_suspension) (for
// the LTI model the inverse system of eq. 7, u = C* x + D* y).
class InverseKernel : public StateKernel {
 public:
  InverseKernel(const QuarterCarParams& p, double rate, const IntegratorOptions& opt)
      : StateKernel(1), p_(p), d0_(p.hertz_compression()) {
    if (opt.method == Method::exact) {
      // Invert the exact discretisation of the forward model: with u[k] = (y[k] - C x[k]) / D,
      // x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1] becomes an implicit recursion in x[k+1].
      const Discrete d = discretise(state_space(p), 1.0 / rate, Hold::linear);
      const Eigen::Matrix4d M = (Eigen::Matrix4d::Identity() + d.G1 * d.C / d.D).inverse();
      source_.emplace(
          StateSource::Recursion{M * (d.Phi - d.G0 * d.C / d.D), M * d.G0 / d.D, M * d.G1 / d.D},
          Eigen::Vector4d::Zero());
      return;
    }
    detail::OdeProblem problem = detail::quarter_car_problem(p, true, !opt.exact_wheel);
    // At rest at zero: the unknown initial position and velocity of the wheel appear as a
    // constant and a ramp in the result, which the drift suppression removes.
    source_.emplace(std::move(problem), rate, opt);
  }

 private:
  void write(const detail::States& s, Eigen::Index at, Eigen::MatrixXd& out) const override {
    s.each([&](Eigen::Index i, double w, const Eigen::Vector4d& x) {
      const double fs = detail::forces(p_, d0_, 0.0, x).suspension;
      out(at + i, 0) = x[3] + detail::contact_inverse(p_, d0_, p_.m_us * w - fs);
    });
  }

  QuarterCarParams p_;
  double d0_;
};

// One kernel after the other.
class Chain : public stage::Kernel {
 public:
  Chain(std::unique_ptr<stage::Kernel> a, std::unique_ptr<stage::Kernel> b)
      : a_(std::move(a)), b_(std::move(b)) {}
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    return b_->push(a_->push(x));
  }
  const stage::Kernel& first() const { return *a_; }
  Eigen::MatrixXd finish() override {
    Eigen::MatrixXd head = b_->push(a_->finish());
    Eigen::MatrixXd tail = b_->finish();
    Eigen::MatrixXd out(head.rows() + tail.rows(), head.cols());
    out << head, tail;
    return out;
  }

 private:
  std::unique_ptr<stage::Kernel> a_, b_;
};

}  // namespace

std::unique_ptr<stage::Kernel> simulate_kernel(const QuarterCarParams& p, double rate,
                                               const IntegratorOptions& opt, bool states,
                                               Hold hold) {
  return std::make_unique<SimulateKernel>(p, rate, opt, states, hold);
}

std::unique_ptr<stage::Kernel> drift_kernel(double rate, double cutoff, int threads) {
  return std::make_unique<DriftKernel>(rate, cutoff, threads);
}

std::unique_ptr<stage::Kernel> invert_kernel(const QuarterCarParams& p, double rate,
                                             const InvertOptions& opt, int threads) {
  if (opt.regularize) throw std::logic_error("invert_kernel: --regularize is whole-signal");
  check_invertible(p, opt);
  auto inverse = std::make_unique<InverseKernel>(p, rate, opt.integrator);
  if (opt.highpass <= 0) return inverse;
  return std::make_unique<Chain>(std::move(inverse), drift_kernel(rate, opt.highpass, threads));
}

long integrator_steps(const stage::Kernel& k) {
  if (const auto* chain = dynamic_cast<const Chain*>(&k)) return integrator_steps(chain->first());
  const auto* s = dynamic_cast<const StateKernel*>(&k);
  if (!s) throw std::logic_error("integrator_steps: not a quarter-car kernel");
  return s->steps();
}

Simulation simulate(const QuarterCarParams& p, const Eigen::VectorXd& u, double rate,
                    const IntegratorOptions& opt, bool want_states, Hold hold) {
  Simulation sim;
  auto k = simulate_kernel(p, rate, opt, want_states, hold);
  const Eigen::MatrixXd y = stage::run_kernel(*k, u);
  sim.aba = y.col(0);
  if (want_states) sim.states = y.rightCols(5);
  return sim;
}

}  // namespace rtw::qcar
