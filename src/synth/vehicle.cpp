// The vehicle-track model of one wheel, integrated with CVODE (BDF, dense analytic Jacobian).
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>

#include "rtw/error.hpp"
#include "rtw/ode/cvode.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::synth {

double VehicleTrackParams::static_deflection() const {
  return std::pow(static_load() / c_h, 2.0 / 3.0);
}
double VehicleTrackParams::k_lin() const {
  return 1.5 * c_h * std::sqrt(static_deflection());
}

// A request outside the window (never, with the lookahead the caller keeps) is clamped to it
// and counted, so the caller can refuse the result.
double window_sample(const PositionWindow& w, Eigen::Index i, long& missed) {
  if (i < w.first || i >= w.first + w.size) {
    ++missed;
    i = std::clamp(i, w.first, w.first + w.size - 1);
  }
  return w.data[i - w.first];
}

double window_at(const PositionWindow& w, double rate, double t, long& missed) {
  const double s = t * rate;
  const Eigen::Index n = w.total;
  if (!(s > 0)) return window_sample(w, 0, missed);
  auto i = static_cast<Eigen::Index>(s);
  if (i >= n - 1) return window_sample(w, n - 1, missed);
  const double f = s - static_cast<double>(i);
  return window_sample(w, i, missed) +
         f * (window_sample(w, i + 1, missed) - window_sample(w, i, missed));
}

namespace {

struct Model {
  const VehicleTrackParams& p;
  double rate;
  const PositionWindow& position;
  std::function<double(double, double)> input;
  double w, d0, s0, b0, klin;
  mutable long missed = 0;

  double pos(Eigen::Index i) const { return window_sample(position, i, missed); }
  double x_at(double t) const { return window_at(position, rate, t, missed); }
  // Pad stiffness under the wheel: stiffest above a sleeper, softest mid-bay.
  double k_pad(double x) const {
    return p.k_pad *
           (1 + p.support_variation * std::cos(2 * std::numbers::pi * x / p.sleeper_spacing));
  }
  // Contact force and its derivative with respect to the overlap.
  void contact(double delta, double& f, double& df) const {
    if (!p.hertzian) {
      f = w + klin * (delta - d0);
      df = klin;
    } else if (delta > 0) {
      const double r = std::sqrt(delta);
      f = p.c_h * delta * r;
      df = 1.5 * p.c_h * r;
    } else {
      f = 0;  // the wheel has left the rail
      df = 0;
    }
  }
  // y = [z_s z_w z_r z_sl v_s v_w v_r v_sl]; returns the accelerations; force = contact force.
  void accel(double t, const double* y, double* a, double& force, double* kx = nullptr,
             double* dfo = nullptr) const {
    const double x = x_at(t), u = input(x, t);
    const double delta = d0 + y[2] + u - y[1];
    double f, df;
    contact(delta, f, df);
    force = f;
    const double q = p.k_p * (y[0] - y[1]) + p.c_p * (y[4] - y[5]);
    a[0] = -q / p.m_s;
    a[1] = (q + f - w) / p.m_w;
    const double k = k_pad(x);
    if (p.flexible_track) {
      const double pad = k * (s0 + y[3] - y[2]) + p.c_pad * (y[7] - y[6]);
      const double ballast = p.k_b * (b0 - y[3]) - p.c_b * y[7];
      a[2] = (pad - f) / p.m_r;
      a[3] = (ballast - pad) / p.m_sl;
    } else {
      a[2] = a[3] = 0;
    }
    if (kx) *kx = k;
    if (dfo) *dfo = df;
  }
};

int rhs(sunrealtype t, N_Vector yv, N_Vector ydot, void* data) {
  const auto& m = *static_cast<const Model*>(data);
  const double* y = N_VGetArrayPointer(yv);
  double* d = N_VGetArrayPointer(ydot);
  for (int i = 0; i < 4; ++i) d[i] = y[4 + i];
  double f;
  m.accel(t, y, d + 4, f);
  return 0;
}

int jac(sunrealtype t, N_Vector yv, N_Vector, SUNMatrix j, void* data, N_Vector, N_Vector,
        N_Vector) {
  const auto& m = *static_cast<const Model*>(data);
  const auto& p = m.p;
  const double* y = N_VGetArrayPointer(yv);
  double a[4], f, k, kf;
  m.accel(t, y, a, f, &k, &kf);
  SUNMatZero(j);
  auto set = [&](int r, int c, double v) { SM_ELEMENT_D(j, r, c) = v; };
  for (int i = 0; i < 4; ++i) set(i, 4 + i, 1.0);
  set(4, 0, -p.k_p / p.m_s), set(4, 1, p.k_p / p.m_s);
  set(4, 4, -p.c_p / p.m_s), set(4, 5, p.c_p / p.m_s);
  set(5, 0, p.k_p / p.m_w), set(5, 1, (-p.k_p - kf) / p.m_w), set(5, 2, kf / p.m_w);
  set(5, 4, p.c_p / p.m_w), set(5, 5, -p.c_p / p.m_w);
  if (p.flexible_track) {
    set(6, 1, kf / p.m_r), set(6, 2, (-k - kf) / p.m_r), set(6, 3, k / p.m_r);
    set(6, 6, -p.c_pad / p.m_r), set(6, 7, p.c_pad / p.m_r);
    set(7, 2, k / p.m_sl), set(7, 3, (-p.k_b - k) / p.m_sl);
    set(7, 6, p.c_pad / p.m_sl), set(7, 7, (-p.c_b - p.c_pad) / p.m_sl);
  }
  return 0;
}

}  // namespace

struct WheelSimulator::Impl {
  Impl(Model model, const IntegratorSettings& settings) : m(std::move(model)), s(settings) {}
  Model m;
  IntegratorSettings s;
  ode::Cvode cv{8};
  Eigen::Index next = 0;
};

WheelSimulator::WheelSimulator(const VehicleTrackParams& p, const IntegratorSettings& s,
                               double rate, const PositionWindow& position,
                               std::function<double(double x, double t)> input)
    : impl_(std::make_unique<Impl>(
          Model{p, rate, position, std::move(input), p.static_load(), p.static_deflection(),
                p.static_load() / p.k_pad, p.static_load() / p.k_b, p.k_lin()},
          s)) {
  Model& m = impl_->m;
  ode::Cvode& cv = impl_->cv;
  double* y = N_VGetArrayPointer(cv.y());
  // Start in the static equilibrium at the first position: the pad carries W at its local
  // stiffness and the contact overlap is the static deflection.
  const double x0 = m.pos(0), u0 = m.input(x0, 0.0);
  y[3] = 0;
  y[2] = p.flexible_track ? m.s0 - m.w / m.k_pad(x0) : 0.0;
  y[1] = y[2] + u0;
  y[0] = y[1];
  for (int i = 4; i < 8; ++i) y[i] = 0;

  void* mem = cv.mem();
  cv.init(rhs, 0.0, &m);
  N_Vector atol = N_VClone(cv.y());
  double* at = N_VGetArrayPointer(atol);
  for (int i = 0; i < 4; ++i) at[i] = s.atol_displacement, at[4 + i] = s.atol_velocity;
  const int tol_flag = CVodeSVtolerances(mem, s.rtol, atol);
  N_VDestroy(atol);
  cv.check(tol_flag, "tolerances");
  cv.check(CVodeSetJacFn(mem, jac), "Jacobian");
  cv.check(CVodeSetMaxNumSteps(mem, 1000000), "max steps");
  // A bounded step, so a short defect under a quiet wheel is never stepped over.
  cv.check(CVodeSetMaxStep(mem, s.max_step_samples / rate), "max step");
}

WheelSimulator::~WheelSimulator() = default;

WheelSimulator::Sample WheelSimulator::next() {
  Impl& q = *impl_;
  double* y = N_VGetArrayPointer(q.cv.y());
  const Eigen::Index i = q.next++;
  const double tout = static_cast<double>(i) / q.m.rate;
  if (i > 0) {
    // CV_NORMAL steps past tout and interpolates back, so the path does not depend on where a
    // caller's blocks end.
    double t = 0;
    const int flag = CVode(q.cv.mem(), tout, q.cv.y(), &t, CV_NORMAL);
    if (flag < 0) q.cv.check(flag, "at t = " + format_number(tout) + " s");
  }
  double a[4], f;
  q.m.accel(i > 0 ? tout : 0.0, y, a, f);
  return {a[1], f};
}

long WheelSimulator::steps() const {
  long steps = 0;
  CVodeGetNumSteps(impl_->cv.mem(), &steps);
  return steps;
}

long WheelSimulator::missed() const {
  return impl_->m.missed;
}

SimulationResult simulate_wheel(const VehicleTrackParams& p, const IntegratorSettings& s,
                                double rate, const Eigen::VectorXd& position,
                                const std::function<double(double x, double t)>& input) {
  const Eigen::Index n = position.size();
  SimulationResult r;
  r.aba.resize(n);
  r.contact_force.resize(n);
  if (n == 0) return r;
  const PositionWindow window{position.data(), 0, n, n};
  WheelSimulator sim(p, s, rate, window, input);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto [aba, force] = sim.next();
    r.aba[i] = aba;
    r.contact_force[i] = force;
    if (i > 0 && force <= 0) ++r.lost_contact_samples;
  }
  r.steps = sim.steps();
  return r;
}

}  // namespace rtw::synth
