// Forward simulation of the quarter car: CVODE on eq. 1 (with the nonlinear options), or the
// exact discretisation of the LTI model.
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <memory>

#include "cvode.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar.hpp"

namespace rtw::qcar {

namespace detail {

namespace {

struct ContextFree {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorFree {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixFree {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct SolverFree {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct CvodeFree {
  void operator()(void* mem) const { CVodeFree(&mem); }
};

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

void check(int flag, const char* what) {
  if (flag < 0)
    throw DataError(std::string("CVODE: ") + what + " failed (flag " + std::to_string(flag) + ")");
}

}  // namespace

void integrate(const OdeProblem& problem, const Eigen::Vector4d& x0, const Eigen::VectorXd& input,
               double rate, const IntegratorOptions& opt,
               const std::function<void(Eigen::Index, const Eigen::Vector4d&)>& at) {
  at(0, x0);
  const Eigen::Index n = input.size();
  if (n < 2) return;
  SUNContext raw_ctx = nullptr;
  check(SUNContext_Create(nullptr, &raw_ctx), "SUNContext_Create");
  std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextFree> ctx(raw_ctx);
  std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorFree> y(N_VNew_Serial(4, ctx.get()));
  Eigen::Map<Eigen::Vector4d>(N_VGetArrayPointer(y.get())) = x0;
  std::unique_ptr<void, CvodeFree> mem(
      CVodeCreate(opt.multistep == Multistep::bdf ? CV_BDF : CV_ADAMS, ctx.get()));
  if (!mem) throw DataError("CVODE: CVodeCreate failed");
  Interval iv{&problem, 0.0, input[0], (input[1] - input[0]) * rate};
  check(CVodeInit(mem.get(), rhs, 0.0, y.get()), "CVodeInit");
  check(CVodeSStolerances(mem.get(), opt.rtol, opt.atol), "CVodeSStolerances");
  check(CVodeSetUserData(mem.get(), &iv), "CVodeSetUserData");
  check(CVodeSetMaxNumSteps(mem.get(), opt.max_steps), "CVodeSetMaxNumSteps");
  std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixFree> J(
      opt.solver == LinearSolver::dense ? SUNDenseMatrix(4, 4, ctx.get())
                                        : SUNBandMatrix(4, 3, 2, ctx.get()));
  std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverFree> ls(
      opt.solver == LinearSolver::dense ? SUNLinSol_Dense(y.get(), J.get(), ctx.get())
                                        : SUNLinSol_Band(y.get(), J.get(), ctx.get()));
  check(CVodeSetLinearSolver(mem.get(), ls.get(), J.get()), "CVodeSetLinearSolver");
  if (problem.jacobian) check(CVodeSetJacFn(mem.get(), jac), "CVodeSetJacFn");
  Eigen::Vector4d x;
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    const double t0 = static_cast<double>(k) / rate, t1 = static_cast<double>(k + 1) / rate;
    iv.t0 = t0;
    iv.w0 = input[k];
    iv.slope = (input[k + 1] - input[k]) * rate;
    check(CVodeSetStopTime(mem.get(), t1), "CVodeSetStopTime");
    sunrealtype t = t0;
    int flag = CVode(mem.get(), t1, y.get(), &t, CV_NORMAL);
    if (flag < 0)
      throw DataError("CVODE failed at t = " + std::to_string(t) + " s (flag " +
                      std::to_string(flag) + "; try looser --rtol/--atol)");
    x = Eigen::Map<const Eigen::Vector4d>(N_VGetArrayPointer(y.get()));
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
