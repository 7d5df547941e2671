// The vehicle-track model of one wheel, integrated with CVODE (BDF, dense analytic Jacobian).
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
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

namespace {

struct Model {
  const VehicleTrackParams& p;
  double rate;
  const Eigen::VectorXd& position;
  const std::function<double(double, double)>& input;
  double w, d0, s0, b0, klin;

  double x_at(double t) const {
    const double s = t * rate;
    const Eigen::Index n = position.size();
    if (!(s > 0)) return position[0];
    auto i = static_cast<Eigen::Index>(s);
    if (i >= n - 1) return position[n - 1];
    const double f = s - static_cast<double>(i);
    return position[i] + f * (position[i + 1] - position[i]);
  }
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

SimulationResult simulate_wheel(const VehicleTrackParams& p, const IntegratorSettings& s,
                                double rate, const Eigen::VectorXd& position,
                                const std::function<double(double x, double t)>& input) {
  const Eigen::Index n = position.size();
  SimulationResult r;
  r.aba.resize(n);
  r.contact_force.resize(n);
  if (n == 0) return r;
  Model m{p,
          rate,
          position,
          input,
          p.static_load(),
          p.static_deflection(),
          p.static_load() / p.k_pad,
          p.static_load() / p.k_b,
          p.k_lin()};

  ode::Cvode cv(8);
  double* y = N_VGetArrayPointer(cv.y());
  // Start in the static equilibrium at the first position: the pad carries W at its local
  // stiffness and the contact overlap is the static deflection.
  const double x0 = position[0], u0 = input(x0, 0.0);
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

  double a[4], f;
  m.accel(0.0, y, a, f);
  r.aba[0] = a[1];
  r.contact_force[0] = f;
  for (Eigen::Index i = 1; i < n; ++i) {
    const double tout = static_cast<double>(i) / rate;
    double t = 0;
    const int flag = CVode(mem, tout, cv.y(), &t, CV_NORMAL);
    if (flag < 0) cv.check(flag, "at t = " + format_number(tout) + " s");
    m.accel(tout, y, a, f);
    r.aba[i] = a[1];
    r.contact_force[i] = f;
    if (f <= 0) ++r.lost_contact_samples;
  }
  long steps = 0;
  CVodeGetNumSteps(mem, &steps);
  r.steps = steps;
  return r;
}

}  // namespace rtw::synth
