// The quarter car as a linear operator on a sampled profile, with its adjoint: the forward
// physics a training loss can hold an estimated profile to (ABA ~ QC(profile)), and the gradient
// of such a loss by the transposed recursion rather than by differentiating through time.
#pragma once

#include <Eigen/Core>

#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {

// y = H u: the ABA of profile u (m, sampled at `rate`) by the exact first-order-hold
// discretisation of eqs. 1-6, x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1], y[k] = C x[k] + D u[k],
// from rest in the static equilibrium on u[0] (x[0] = [0, 0, u[0], u[0]]): simulate()'s
// Method::exact. H is linear in u, so the gradient of 1/2 |H u - a|^2 is H^T (H u - a), which
// adjoint() computes by the transposed recursion run backwards (one pass, O(n)).
class QuarterCarOperator {
 public:
  // DataError unless the model is the LTI one (c_h, f_c and k_3 zero).
  QuarterCarOperator(const QuarterCarParams& p, double rate);
  Eigen::VectorXd apply(const Eigen::Ref<const Eigen::VectorXd>& profile) const;
  // H^T r: <H u, r> = <u, H^T r> for every u and r of one length.
  Eigen::VectorXd adjoint(const Eigen::Ref<const Eigen::VectorXd>& residual) const;
  // The samples after which the response to a unit step of the profile stays within `fraction`
  // of its largest value: how long a start from rest takes to be forgotten, to that fraction of
  // the ABA (a start from rest on u[0] differs from the true state by a step).
  Eigen::Index settling(double fraction) const;

  // The same recursion sample by sample: push(u[k]) returns y[k], equal to apply()'s, for a
  // stream read block by block.
  class Stream {
   public:
    explicit Stream(const QuarterCarOperator& op) : d_(&op.d_) {}
    double push(double profile);

   private:
    const Discrete* d_;
    Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
    double previous_ = 0;
    bool started_ = false;
  };

 private:
  Discrete d_;
};

}  // namespace rtw::qcar
