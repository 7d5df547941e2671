// Output-only identification of the quarter car: the vehicle's parameters, the profile prior's
// level and the sensor's noise density from the axle-box acceleration and the speed alone (no
// profile), by the Whittle likelihood of the ABA's spectrum, the frequency-domain form of the
// Gaussian innovations likelihood of a stationary series.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "rtw/dsp/sensor.hpp"
#include "rtw/qcar/prior.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/qcar/smoother.hpp"

namespace rtw::qcar {

// How a record becomes periodograms, and the band the likelihood sums over.
struct WhittleOptions {
  double window = 4;  // s, Hann; lengthened to the next fast FFT size (dsp::fast_size)
  double overlap = 0.5;
  double f_lo = 2;    // Hz: the likelihood's band; below 2 Hz the IEPE sensor's 1/f noise rises
  double f_hi = 500;  // Hz
  // A window is skipped where its speed varies by more than this fraction of its mean (the
  // prior's density in time assumes one speed) or its mean is below min_speed.
  double max_speed_change = 0.05;
  double min_speed = 1;  // m/s
  // Hz: the pre-processing's zero-phase 2nd-order Butterworth low-pass (|LP|^4 in power on the
  // whole spectrum, noise included); 0: none. Its high-pass is the prior's band_low.
  double lowpass = 0;
};

// The one-sided periodogram of one window, (unit)^2/Hz at the bins k rate / n, k = 0..n/2:
// 2 |DFT(w (x - mean))|^2 / (rate sum w^2) with w the Hann window (the DC and Nyquist bins not
// doubled), so that white noise of one-sided density S gives E[I] = S at every other bin.
Eigen::VectorXd periodogram(const Eigen::Ref<const Eigen::VectorXd>& x, double rate);

// The windows of a record: the bins in [f_lo, f_hi] and each kept window's periodogram there
// (one column per window) and mean speed.
struct Periodograms {
  Eigen::VectorXd f;      // Hz
  Eigen::MatrixXd I;      // bins x windows, (m/s^2)^2/Hz
  Eigen::VectorXd speed;  // m/s, per window
  int skipped = 0;        // windows left out (speed, non-finite samples)
};
Periodograms periodograms(const Eigen::VectorXd& aba, const Eigen::VectorXd& speed, double rate,
                          const WhittleOptions& opt);

// The model's one-sided ABA density at f (Hz) and speed v, (m/s^2)^2/Hz:
//   S_y(f) = LP(f) (|H_sensor(f) H_qcar(f)|^2 prior_density(f, v)
//                   + (S_n + support_density(f, v)) HP(f)),
// H_qcar(f) = C (j w I - A)^-1 B + D (state_space(p)), HP the prior's band high-pass (the
// pre-processing filtered the noise and the support's lines too), LP the options' low-pass.
double aba_density(const QuarterCarParams& p, const ProfilePrior& prior,
                   const dsp::SensorResponse& sensor, double noise, double f, double speed,
                   double lowpass = 0, const SupportModel& support = {});
// -log L = sum_w sum_f (log S_y(f; v_w) + I_w(f) / S_y(f; v_w)), the constant dropped.
double whittle_nll(const Periodograms& data, const QuarterCarParams& p, const ProfilePrior& prior,
                   const dsp::SensorResponse& sensor, double noise, double lowpass = 0,
                   const SupportModel& support = {});

struct OutputOnlyOptions {
  WhittleOptions whittle;
  std::vector<std::string> fixed = {"m_us"};  // vehicle keys held at the start
  bool free_scale = false;                    // m_us held, the four ratios reported
  bool fit_roughness = false;                 // a_r free too (from the start's a_r, or 1e-10)
  // The support's lines (spacing, damping, harmonics as given); with fit_support its level is
  // free (from the start's level, or 0.1 m/s^2), else held (level 0: no lines).
  SupportModel support;
  bool fit_support = false;
  double noise = 0;  // start of S_n, (m/s^2)^2/Hz; 0: the smallest mean periodogram in the band
  // Overrides of the search ranges: the LTI keys (default_bounds()), a_v, a_r and noise.
  std::vector<std::pair<std::string, Bounds>> bounds;
  int global_evals = 2000;  // NLopt CRS2 over the bounds
  int local_evals = 3000;   // NLopt BOBYQA from the global optimum and from the start
  unsigned long seed = 1;
  std::function<void(const std::string&)> progress;  // null = quiet
};
// a_v, a_r, noise, support_level.
std::vector<std::pair<std::string, Bounds>> output_only_bounds();

struct OutputOnlyResult {
  QuarterCarParams params;
  ProfilePrior prior;
  SupportModel support;
  double noise = 0;  // S_n, (m/s^2)^2/Hz
  // keys fitted: vehicle keys, then a_v, [a_r,] noise[, support_level]
  std::vector<std::string> free;
  double nll = 0, global_nll = 0;  // -log L at the end and after the global stage
  int windows = 0, skipped = 0, bins = 0;
  // 1-sigma of each free key from the inverse of the numerical Hessian of -log L in the log
  // parameters. The Hann window's overlapping windows and neighbouring bins are not independent,
  // so these are lower bounds (about 1.4x too small for 50 % overlap).
  std::vector<std::pair<std::string, double>> sigma;
  // As FitResult's four, then c/m_us and k_s/m_us: output-only, the suspension's mode hardly
  // shapes the ABA, and what the spectrum determines is c and k_s relative to m_us (c to ~4 %
  // in 90 s of simulated data, k_s/m_s and c/m_s not at all: tests/unit/test_qcar_identify.cpp).
  std::vector<std::pair<std::string, double>> ratios, ratio_sigma;
  std::vector<std::string> warnings;  // a parameter at its bound, a singular Hessian
  std::string report() const;         // for stderr
};

// Minimises whittle_nll over the free vehicle parameters, a_v (and a_r), S_n (and the support's
// level), in log space:
// NLopt's global search (as fit()), then BOBYQA. Throws DataError when no window is usable.
OutputOnlyResult fit_output_only(const Eigen::VectorXd& aba, const Eigen::VectorXd& speed,
                                 double rate, const QuarterCarParams& start,
                                 const ProfilePrior& start_prior, const dsp::SensorResponse& sensor,
                                 const OutputOnlyOptions& opt = {});
// The same over several records of one rate (journeys of one vehicle, AbaRecord of
// rtw/qcar/smoother.hpp): their windows summed in one likelihood.
OutputOnlyResult fit_output_only(const std::vector<AbaRecord>& records, double rate,
                                 const QuarterCarParams& start, const ProfilePrior& start_prior,
                                 const dsp::SensorResponse& sensor,
                                 const OutputOnlyOptions& opt = {});

}  // namespace rtw::qcar
