#include "rtw/qcar/operator.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "rtw/error.hpp"

namespace rtw::qcar {

namespace {
const Eigen::Vector4d kRest(0, 0, 1, 1);  // x[0] = kRest u[0]: at rest on the first sample
}  // namespace

QuarterCarOperator::QuarterCarOperator(const QuarterCarParams& p, double rate) {
  if (!p.linear())
    throw DataError("the quarter-car operator needs the LTI model: c_h, f_c and k_3 must be 0");
  d_ = discretise(state_space(p), 1.0 / rate, Hold::linear);
}

Eigen::VectorXd QuarterCarOperator::apply(const Eigen::Ref<const Eigen::VectorXd>& u) const {
  const Eigen::Index n = u.size();
  Eigen::VectorXd y(n);
  if (n == 0) return y;
  Eigen::Vector4d x = kRest * u[0];
  for (Eigen::Index k = 0; k < n; ++k) {
    y[k] = d_.C.dot(x) + d_.D * u[k];
    if (k + 1 < n) x = d_.Phi * x + d_.G0 * u[k] + d_.G1 * u[k + 1];
  }
  return y;
}

Eigen::VectorXd QuarterCarOperator::adjoint(const Eigen::Ref<const Eigen::VectorXd>& r) const {
  // lambda[k] = dL/dx[k] = C^T r[k] + Phi^T lambda[k + 1]; u[k] enters y[k] (D), x[k + 1] (G0)
  // and x[k] (G1, for k >= 1; the rest state for k = 0).
  const Eigen::Index n = r.size();
  Eigen::VectorXd g = d_.D * r;
  if (n == 0) return g;
  Eigen::Vector4d lambda = d_.C.transpose() * r[n - 1];
  for (Eigen::Index k = n - 1; k >= 1; --k) {
    g[k] += d_.G1.dot(lambda);
    g[k - 1] += d_.G0.dot(lambda);
    lambda = d_.C.transpose() * r[k - 1] + d_.Phi.transpose() * lambda;
  }
  g[0] += kRest.dot(lambda);
  return g;
}

Eigen::Index QuarterCarOperator::settling(double fraction) const {
  // The step response from rest at 0 (u = 1 from sample 1 on, the hold ramping between samples 0
  // and 1), run until its slowest mode (the largest |eigenvalue| of Phi) has decayed a further
  // 1000-fold since the response last exceeded the threshold.
  const double rho = d_.Phi.eigenvalues().cwiseAbs().maxCoeff();
  if (!(rho < 1)) throw DataError("the quarter car is not stable: its response never settles");
  const double forget = std::log(1e-3) / std::log(rho);
  Eigen::Vector4d x = d_.G1;  // x[1]
  double peak = 0;
  Eigen::Index last = 0;
  for (Eigen::Index k = 1; k - last <= forget + 16; ++k) {
    const double y = std::abs(d_.C.dot(x) + d_.D);
    peak = std::max(peak, y);
    if (y > fraction * peak) last = k;
    x = d_.Phi * x + d_.G0 + d_.G1;
  }
  return last;
}

double QuarterCarOperator::Stream::push(double u) {
  if (!started_)
    x_ = kRest * u, started_ = true;
  else
    x_ = d_->Phi * x_ + d_->G0 * previous_ + d_->G1 * u;
  previous_ = u;
  return d_->C.dot(x_) + d_->D * u;
}

}  // namespace rtw::qcar
