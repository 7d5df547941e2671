// RAII over the SUNDIALS objects and one integration loop shared by simulate and invert: a
// 4-state ODE driven by an input sampled at a fixed rate, linear between samples, stopped at
// every sample so that the kink of the interpolated input never lies inside a step.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>

#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar::detail {

struct OdeProblem {
  // dx = f(t, x, w): w is the input at t.
  std::function<void(double w, const Eigen::Vector4d& x, Eigen::Vector4d& dx)> rhs;
  std::optional<Eigen::Matrix4d> jacobian;  // constant Jacobian (LTI); none = difference quotients
};

// Integrates from x0 at sample 0 through every sample of `input` (rate samples/s); calls
// at(k, x) with the state at each sample k, including k = 0.
void integrate(const OdeProblem& problem, const Eigen::Vector4d& x0, const Eigen::VectorXd& input,
               double rate, const IntegratorOptions& opt,
               const std::function<void(Eigen::Index, const Eigen::Vector4d&)>& at);

// Forces of eq. 1 about the static equilibrium, state x = [x_s', x_us', x_s, x_us], profile u.
struct Forces {
  double suspension;  // k_s (x_s - x_us) + c (x_s' - x_us') + F_c + F_k, on the wheel
  double contact;     // dynamic contact force on the wheel
};
Forces forces(const QuarterCarParams& p, double d0, double u, const Eigen::Vector4d& x);
// u - x_us that gives the dynamic contact force `contact` (the inverse contact law).
double contact_inverse(const QuarterCarParams& p, double d0, double contact);

}  // namespace rtw::qcar::detail
