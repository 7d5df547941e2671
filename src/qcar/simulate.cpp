// Forward simulation of the quarter car: CVODE on eq. 1 (with the nonlinear options), or the
// exact discretisation of the LTI model.
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <memory>

#include "cvode.hpp"
#include "rtw/error.hpp"
#include "rtw/ode/cvode.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar {

namespace detail {

namespace {

// What the C callbacks see through user_data.
struct Interval {
  const OdeProblem* problem;
  double t0, w0, slope;  // input w(t) = w0 + slope (t - t0) on the current interval
};

int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  const auto* iv = static_cast<const Interval*>(user);
  Eigen::Map<const Eigen::Vector4d> x(N_VGetArrayPointer(y));
  Eigen::Vector4d dx;
  iv->problem->rhs(iv->w0 + iv->slope * (t - iv->t0), x, dx);
  Eigen::Map<Eigen::Vector4d>(N_VGetArrayPointer(ydot)) = dx;
  return 0;
}

int jac(sunrealtype, N_Vector, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  const auto& A = *static_cast<const Interval*>(user)->problem->jacobian;
  const bool band = SUNMatGetID(J) == SUNMATRIX_BAND;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if (band)
        SM_ELEMENT_B(J, i, j) = A(i, j);  // bandwidths 3 and 2 cover all of A
      else
        SM_ELEMENT_D(J, i, j) = A(i, j);
    }
  return 0;
}

}  // namespace

void integrate(const OdeProblem& problem, const Eigen::Vector4d& x0, const Eigen::VectorXd& input,
               double rate, const IntegratorOptions& opt,
               const std::function<void(Eigen::Index, const Eigen::Vector4d&)>& at) {
  at(0, x0);
  const Eigen::Index n = input.size();
  if (n < 2) return;
  ode::Cvode cv(4, {.method = opt.multistep == Multistep::bdf ? ode::Cvode::Method::bdf
                                                              : ode::Cvode::Method::adams,
                    .matrix = opt.solver == LinearSolver::dense ? ode::Cvode::Matrix::dense
                                                                : ode::Cvode::Matrix::band,
                    .upper = 3,
                    .lower = 2});
  void* mem = cv.mem();
  Eigen::Map<Eigen::Vector4d>(N_VGetArrayPointer(cv.y())) = x0;
  Interval iv{&problem, 0.0, input[0], (input[1] - input[0]) * rate};
  cv.init(rhs, 0.0, &iv);
  cv.check(CVodeSStolerances(mem, opt.rtol, opt.atol), "tolerances");
  cv.check(CVodeSetMaxNumSteps(mem, opt.max_steps), "max steps");
  if (problem.jacobian) cv.check(CVodeSetJacFn(mem, jac), "Jacobian");
  Eigen::Vector4d x;
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    const double t0 = static_cast<double>(k) / rate, t1 = static_cast<double>(k + 1) / rate;
    iv.t0 = t0;
    iv.w0 = input[k];
    iv.slope = (input[k + 1] - input[k]) * rate;
    cv.check(CVodeSetStopTime(mem, t1), "stop time");
    sunrealtype t = t0;
    const int flag = CVode(mem, t1, cv.y(), &t, CV_NORMAL);
    if (flag < 0) cv.check(flag, "at t = " + format_number(t) + " s (try looser --rtol/--atol)");
    x = Eigen::Map<const Eigen::Vector4d>(N_VGetArrayPointer(cv.y()));
    at(k + 1, x);
  }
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

double contact_inverse(const QuarterCarParams& p, double d0, double contact) {
  if (p.c_h <= 0) return contact / p.k_us;
  // Hertz: d = ((F + W) / c_h)^(2/3). Out of contact (F + W <= 0) the rail is only known to be
  // at least d0 below the wheel: that bound is returned.
  const double total = contact + p.load();
  return (total > 0 ? std::pow(total / p.c_h, 2.0 / 3.0) : 0.0) - d0;
}

}  // namespace detail

Simulation simulate(const QuarterCarParams& p, const Eigen::VectorXd& u, double rate,
                    const IntegratorOptions& opt, bool want_states, Hold hold) {
  const Eigen::Index n = u.size();
  Simulation sim;
  sim.aba.resize(n);
  if (want_states) sim.states.resize(n, 5);
  if (n == 0) return sim;
  Eigen::Vector4d x0(0, 0, u[0], u[0]);  // at rest in the static equilibrium on u[0]
  if (opt.method == Method::exact) {
    if (!p.linear())
      throw DataError("--method exact needs the LTI model: c_h, f_c and k_3 must be 0");
    const Discrete d = discretise(state_space(p), 1.0 / rate, hold);
    Eigen::Vector4d x = x0;
    for (Eigen::Index k = 0; k < n; ++k) {
      sim.aba[k] = d.C * x + d.D * u[k];
      if (want_states) sim.states.row(k) << x[2], x[3], x[0], x[1], p.k_us * (u[k] - x[3]);
      if (k + 1 < n) x = d.Phi * x + d.G0 * u[k] + d.G1 * u[k + 1];
    }
    return sim;
  }
  const double d0 = p.hertz_compression();
  detail::OdeProblem problem;
  problem.rhs = [&p, d0](double w, const Eigen::Vector4d& x, Eigen::Vector4d& dx) {
    detail::Forces f = detail::forces(p, d0, w, x);
    dx << -f.suspension / p.m_s, (f.suspension + f.contact) / p.m_us, x[0], x[1];
  };
  if (p.linear()) problem.jacobian = state_space(p).A;
  detail::integrate(problem, x0, u, rate, opt, [&](Eigen::Index k, const Eigen::Vector4d& x) {
    detail::Forces f = detail::forces(p, d0, u[k], x);
    sim.aba[k] = (f.suspension + f.contact) / p.m_us;
    if (want_states) sim.states.row(k) << x[2], x[3], x[0], x[1], f.contact;
  });
  return sim;
}

}  // namespace rtw::qcar
