// The model-based twin without trained weights: a Kalman filter and Rauch-Tung-Striebel smoother
// on the quarter car (eqs. 1-6) with the accelerometer's high-passes in the model and the profile
// given a prior (rtw/qcar/prior.hpp) that follows the speed sample by sample. The posterior mean
// of the profile is the estimate, the posterior standard deviation its error bar.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "rtw/dsp/sensor.hpp"
#include "rtw/qcar/prior.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {

struct SmootherModel {
  QuarterCarParams vehicle;  // the LTI parameters (the nonlinear ones are not used)
  ProfilePrior prior;
  dsp::SensorResponse sensor;
  SupportModel support;
  double noise_density = Stochastics{}.noise_density;  // (m/s^2)^2/Hz, one-sided, white
};

// The same model with every noise intensity scaled by alpha (the prior's a_v and a_r, the
// support's level squared, the noise density): the Kalman gain, and so the estimate, unchanged,
// the posterior variance scaled by alpha.
SmootherModel scale_intensities(SmootherModel m, double alpha);

// The augmented continuous system at speed v: x' = A x + L w, w white with two-sided
// intensities `intensity`, the recorded ABA y = H x (+ noise), the profile u = profile x.
// States: the prior's shaping filter (the German spectrum's two, the roughness term's one when
// a_r > 0), the band's high-pass (two 2nd-order Butterworth sections when band_low > 0), the
// quarter car (relative: x_s' - x_us', x_us' - u', x_s - x_us, x_us - u), one per sensor
// high-pass, two per support harmonic.
struct AugmentedSystem {
  Eigen::MatrixXd A, L;
  Eigen::VectorXd intensity;
  Eigen::RowVectorXd H, profile;
};
AugmentedSystem augmented_system(const SmootherModel& m, double speed);

struct SmootherOptions {
  // s: the smoother's lag. Each sample is smoothed with at least this much of the record after
  // it (the RTS pass runs back from `lag` + `block` ahead); a record no longer than lag + block
  // is smoothed exactly.
  double lag = 4;
  double block = 2;  // s: samples finished per backward pass
  // Relative step of the speeds at which the model is discretised from 1 m/s up (the speed
  // rounded to it; below 1 m/s, steps of 0.1 m/s).
  double speed_step = 1e-2;
  // The covariances recursed sample by sample (the exact conditional moments of the model, from
  // the record's first sample on), or, by default, the filter and smoother in their steady state
  // at each sample's speed: the state alone carried, memory and time a small fraction of the
  // exact form's, the same away from the record's ends where the speed changes slowly
  // (tests/unit/test_qcar_smoother.cpp).
  bool exact = false;
};

// The smoothed profile and its posterior SD, sample by sample, streaming: ABA (m/s^2) and speed
// (m/s) in; (profile, sd) rows out, as many over the stream as went in, in order. Memory follows
// lag + block, not the record's length.
class KalmanSmoother {
 public:
  KalmanSmoother(const SmootherModel& m, double rate, const SmootherOptions& o = {});
  ~KalmanSmoother();
  KalmanSmoother(KalmanSmoother&&) noexcept;
  KalmanSmoother& operator=(KalmanSmoother&&) noexcept;
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::VectorXd>& aba,
                       const Eigen::Ref<const Eigen::VectorXd>& speed);
  Eigen::MatrixXd finish();
  // The innovations' Gaussian log-likelihood of the samples filtered so far.
  double log_likelihood() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct Smoothed {
  Eigen::VectorXd profile, sd;  // m
  double log_likelihood = 0;
};
// The whole record through KalmanSmoother.
Smoothed smooth(const SmootherModel& m, const Eigen::VectorXd& aba, const Eigen::VectorXd& speed,
                double rate, const SmootherOptions& o = {});

// The common scale of m's noise intensities from ABA and speed alone (method of moments): under
// the model the estimate's mean square is the prior's variance minus the posterior's,
// E[u_hat^2] = E[V(v)] - E[sd^2] (V = prior_variance), and scaling every intensity by alpha
// leaves u_hat unchanged and scales the right side by alpha, so
// alpha = sum u_hat^2 / sum (V(v) - sd^2) over the samples at 1 m/s or more, the first and last
// `edge` samples of each record left out. DataError when no sample is left or the sum is not
// positive.
struct AbaRecord {
  Eigen::VectorXd aba, speed;
};
double moment_scale(const SmootherModel& m, const std::vector<AbaRecord>& records, double rate,
                    Eigen::Index edge, const SmootherOptions& o = {});

// Fits the vehicle of `start` (its free keys as in fit(), the same global search and
// Levenberg-Marquardt) so that the smoother's profile from (aba, speed) matches `profile`, the
// reference of a training pair: the parameters that serve the smoother best, whatever the ABA's
// own misfit. The first and last second (the smoother settling) are left out. FitResult's unit
// is m. opt.sensor is not used: the sensor is start.sensor.
FitResult fit_smoother(const Eigen::VectorXd& profile, const Eigen::VectorXd& aba,
                       const Eigen::VectorXd& speed, double rate, const SmootherModel& start,
                       const FitOptions& opt, const SmootherOptions& so = {});

}  // namespace rtw::qcar
