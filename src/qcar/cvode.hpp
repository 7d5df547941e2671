// The one CVODE integration loop shared by simulate and invert: a 4-state ODE driven by an input
// sampled at a fixed rate, streamed in blocks (the state carries over from one block to the
// next). Two interpolants of the input between samples:
// - cubic (default): the C1 cubic Hermite (Catmull-Rom) interpolant through the samples. The
//   right-hand side has no kink at a sample, so CVODE steps across many samples, and the state
//   at each sample comes from the step's Nordsieck polynomial (CVODE's dense output) rather than
//   from a stop there. It needs two samples ahead: a sample's state is ready two samples later.
// - linear: linear between samples and a stop at every sample, so that the kink never lies
//   inside a step (exact for the first-order hold of --method exact, but slow: many short steps
//   per sample).
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "rtw/qcar/qcar.hpp"

namespace rtw::ode {
class Cvode;
}

namespace rtw::qcar::detail {

struct OdeProblem {
  // dx = f(t, x, w): w is the input at t.
  std::function<void(double w, const Eigen::Vector4d& x, Eigen::Vector4d& dx)> rhs;
  // df/dx at (w, x); none = CVODE's difference quotients.
  std::function<void(double w, const Eigen::Vector4d& x, Eigen::Matrix4d& J)> jacobian;
  // The states' scales for the absolute tolerance, x = [x_s', x_us', x_s, x_us]: atol_i =
  // atol * scale_i (velocities are positions times a frequency of the model).
  Eigen::Vector4d scale = Eigen::Vector4d::Ones();
  // The initial state is rest * w[0] (at rest in the static equilibrium on the first sample).
  Eigen::Vector4d rest = Eigen::Vector4d::Zero();
  // The input is the wheel's acceleration (the inverse, eq. 8): x_us' and x_us are the first and
  // second integrals of the input's interpolant, computed exactly sample by sample (the integral
  // of a cubic), and CVODE integrates only the suspension's relative states
  // [x_s' - x_us', x_s - x_us] (rhs then sees x = [x_s' - x_us', 0, x_s - x_us, 0] and the
  // scales apply to those two). The Sink still receives x = [x_s', x_us', x_s, x_us], from rest
  // at zero.
  bool wheel_input = false;
};

// Consecutive samples of an input and their states: sample first + i has the input w(i) and the
// state x.col(i). The pointers stay valid during the call that receives them.
struct States {
  Eigen::Index first = 0, n = 0;
  const double* x_data = nullptr;  // 4 n, column by column
  const double* w_data = nullptr;
  Eigen::Map<const Eigen::Matrix<double, 4, Eigen::Dynamic>> x() const { return {x_data, 4, n}; }
  Eigen::Map<const Eigen::VectorXd> w() const { return {w_data, n}; }
  // f(i, w(i), x.col(i)) for every sample.
  template <class F>
  void each(F f) const {
    for (Eigen::Index i = 0; i < n; ++i)
      f(i, w_data[i], Eigen::Vector4d(Eigen::Map<const Eigen::Vector4d>(x_data + 4 * i)));
  }
};

// Receives the samples a call makes known: first how many, then their states, in order, in
// chunks of at most kChunk samples (the buffers stay small and are reused: no fresh pages per
// block).
inline constexpr Eigen::Index kChunk = 4096;
class Sink {
 public:
  virtual ~Sink() = default;
  virtual void begin(Eigen::Index n) = 0;
  virtual void take(const States& s) = 0;
};

// Collects chunks of states and hands them to a Sink.
class ChunkBuffer {
 public:
  void add(const Eigen::Vector4d& x, double w) {
    x_.insert(x_.end(), x.data(), x.data() + 4);
    w_.push_back(w);
  }
  Eigen::Index size() const { return static_cast<Eigen::Index>(w_.size()); }
  // Hands the chunk (samples from first on) to the sink and empties it.
  void flush(Eigen::Index first, Sink& sink) {
    if (w_.empty()) return;
    sink.take({first, size(), x_.data(), w_.data()});
    x_.clear();
    w_.clear();
  }

 private:
  std::vector<double> x_, w_;
};

class OdeStream {
 public:
  OdeStream(OdeProblem problem, double rate, const IntegratorOptions& opt);
  ~OdeStream();
  OdeStream(const OdeStream&) = delete;
  OdeStream& operator=(const OdeStream&) = delete;

  // The next input samples; gives the sink every sample whose state is now known.
  void push(const Eigen::Ref<const Eigen::VectorXd>& w, Sink& sink);
  // The end of the input: the remaining samples.
  void finish(Sink& sink);
  // CVODE's internal steps so far, and the samples visited.
  long steps() const;
  Eigen::Index visited() const { return next_; }
  // The input interpolant at t (s): what the right-hand side sees.
  double input(double t) const;
  // The right-hand side and its Jacobian at time t (for CVODE's callbacks).
  int rhs_at(double t, const double* x, double* dx) const;
  // The Jacobian of CVODE's n states in J's top left; returns n.
  int jacobian_at(double t, const double* x, Eigen::Matrix4d& J) const;

 private:
  void start();
  void advance(Eigen::Index last);            // integrates to sample `last`
  void advance_to(Eigen::Index last);         // ... with no stop before it
  void run(Eigen::Index target, Sink& sink);  // visits the samples up to `target`
  void visit(Eigen::Index k, const Eigen::Vector4d& x);
  // The wheel's velocity and position at sample k (wheel_input), visited in order.
  void wheel_at(Eigen::Index k);
  double time(Eigen::Index k) const { return static_cast<double>(k) / rate_; }
  double sample(Eigen::Index k) const;           // w[k], extended linearly beyond both ends
  Eigen::Vector4d state(const double* y) const;  // CVODE's states in x's places

  OdeProblem problem_;
  double rate_;
  IntegratorOptions opt_;
  int n_ = 4;  // CVODE's states: 4, or 2 (wheel_input)
  std::unique_ptr<ode::Cvode> cv_;
  std::array<int, 4> index_{0, 1, 2, 3};  // CVODE's state i is x[index_[i]]
  Eigen::Index wheel_k_ = 0;              // wheel_input: the sample of wheel_v_, wheel_x_
  double wheel_v_ = 0, wheel_x_ = 0;
  bool started_ = false;
  Eigen::Vector4d x0_;
  std::vector<double> w_;                            // input samples from index base_
  Eigen::Index base_ = 0, received_ = 0, next_ = 0;  // next_: the next sample to visit
  bool ended_ = false;
  ChunkBuffer chunk_;  // the visited samples from chunk_first_ on, not yet given to sink_
  Eigen::Index chunk_first_ = 0;
  Sink* sink_ = nullptr;                 // during push and finish
  std::vector<Eigen::Vector4d> taylor_;  // the last step's Nordsieck polynomial about t_n (in
                                         // x's places; unused places 0)
  double tn_ = 0;
  struct Scratch;
  std::unique_ptr<Scratch> scratch_;  // a SUNDIALS vector for the dense output
};

// The quarter car's ODE with its Jacobian and state scales. Forward (eqs. 1-6): the profile w
// drives the contact. Inverse (eq. 8): the wheel's acceleration is the input (x_us'' = w) and the
// sprung mass follows through the suspension; the contact law does not enter. rest is zero.
// The inverse is wheel_input (the wheel integrated exactly, CVODE the suspension's relative
// states) unless `full` (all four states in CVODE, IntegratorOptions::exact_wheel false).
OdeProblem quarter_car_problem(const QuarterCarParams& p, bool inverse, bool full = false);

// Forces of eq. 1 about the static equilibrium, state x = [x_s', x_us', x_s, x_us], profile u.
struct Forces {
  double suspension;  // k_s (x_s - x_us) + c (x_s' - x_us') + F_c + F_k, on the wheel
  double contact;     // dynamic contact force on the wheel
};
Forces forces(const QuarterCarParams& p, double d0, double u, const Eigen::Vector4d& x);
// Their derivatives with respect to the state (rows suspension, contact).
Eigen::Matrix<double, 2, 4> force_jacobian(const QuarterCarParams& p, double d0, double u,
                                           const Eigen::Vector4d& x);
// u - x_us that gives the dynamic contact force `contact` (the inverse contact law).
double contact_inverse(const QuarterCarParams& p, double d0, double contact);
// The states' scales of the model (OdeProblem::scale): 1 for positions, the wheel-on-track
// mode's angular frequency sqrt(k_us / m_us) (or the Hertz contact's tangent) for velocities.
Eigen::Vector4d state_scale(const QuarterCarParams& p);
// The scales of the inverse's relative states [x_s' - x_us', 0, x_s - x_us, 0] (wheel_input):
// an error e in them moves the profile (u = x_us + (m_us y - F_s) / k) by e times the
// suspension's slope over the contact stiffness k, so atol on the profile (m) is atol times
// k / (c + f_c / v_c) on the relative velocity and k / k_s on the deflection (the slopes at rest;
// the cubic spring stiffens away from it).
Eigen::Vector4d inverse_scale(const QuarterCarParams& p);

}  // namespace rtw::qcar::detail
