// The quarter-car model of the vehicle-track interaction (paper section 2.1): forward simulation
// (profile u -> axle-box acceleration y, eqs. 1-6), its inverse (eqs. 7-8) and the fit of its
// parameters to paired profile and acceleration data.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "rtw/dsp/sensor.hpp"
#include "rtw/stage/stage.hpp"

namespace rtw::qcar {

inline constexpr double kGravity = 9.81;  // m/s^2

// Parameters in SI units. The five LTI parameters are required; the nonlinear constants are off
// (zero) by default.
struct QuarterCarParams {
  double m_s = 0;   // sprung mass (axle frame share), kg
  double m_us = 0;  // unsprung mass (wheel), kg
  double k_s = 0;   // primary suspension stiffness, N/m
  double c = 0;     // primary suspension damping, N s/m
  double k_us = 0;  // linear wheel-rail contact stiffness, N/m
  // Hertzian contact: F = c_h max(0, d0 + u - x_us)^(3/2), d0 the static compression under
  // static_load. 0 = linear contact k_us.
  double c_h = 0;          // N/m^1.5
  double static_load = 0;  // N; 0 = (m_s + m_us) g
  // Coulomb friction in the suspension, smoothed: F_c = f_c tanh((x_s' - x_us') / v_c).
  double f_c = 0;     // N
  double v_c = 1e-3;  // m/s
  // Cubic spring term: F_k = k_3 (x_s - x_us)^3.
  double k_3 = 0;  // N/m^3

  bool linear() const { return c_h == 0 && f_c == 0 && k_3 == 0; }
  double load() const { return static_load > 0 ? static_load : (m_s + m_us) * kGravity; }
  // Static compression of the Hertzian contact, d0 = (load / c_h)^(2/3).
  double hertz_compression() const;
};

// The keys of a params file, in the order format_params writes them.
const std::vector<std::string>& param_keys();
// The five parameters of the LTI model of eqs. 1-6 (m_s, m_us, k_s, c, k_us), a prefix of them.
const std::vector<std::string>& lti_keys();
double& param(QuarterCarParams& p, std::string_view key);
double param(const QuarterCarParams& p, std::string_view key);

// Reads `key: value` lines ('#' starts a comment). Missing LTI keys, unknown or repeated keys,
// malformed, non-finite or negative values are DataErrors naming `source` and the line.
// allow_negative lets the five LTI parameters be negative (nonphysical: for studying unstable
// inverses).
QuarterCarParams parse_params(std::string_view text, const std::string& source,
                              bool allow_negative = false);
QuarterCarParams read_params(const std::string& path, bool allow_negative = false);
// The params file text; nonlinear keys only where they differ from the defaults.
std::string format_params(const QuarterCarParams& p);
// A documented starting set for a shunting-locomotive wheel (params file text).
std::string example_params();
QuarterCarParams example();

// Continuous state space, x = [x_s', x_us', x_s, x_us] (eqs. 2-6).
struct StateSpace {
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  Eigen::RowVector4d C;
  double D = 0;
};
StateSpace state_space(const QuarterCarParams& p);
// The inverse system, input y and output u (eq. 7).
StateSpace inverse(const StateSpace& s);

// Exact discretisation with sample interval T: x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1], the
// input held (G1 = 0) or linear between samples (first-order hold), via one matrix exponential.
enum class Hold { zero_order, linear };
struct Discrete {
  Eigen::Matrix4d Phi;
  Eigen::Vector4d G0, G1;
  Eigen::RowVector4d C;
  double D = 0;
};
Discrete discretise(const StateSpace& s, double T, Hold hold = Hold::linear);

// The eigenvalues of A* (eq. 7). An eigenvalue counts as zero when |lambda| <= zero_tol ||A*||_F
// (the double integrator comes out as tiny nonzero values); unstable when any other has a real
// part > zero_tol ||A*||_F.
inline constexpr double kZeroTolerance = 1e-5;
struct InverseCheck {
  Eigen::VectorXcd eigenvalues;
  int zeros = 0;
  bool stable = true;
  std::vector<std::complex<double>> unstable;
  std::string describe() const;  // "stable; eigenvalues of A*: ..."
};
InverseCheck check_inverse(const QuarterCarParams& p, double zero_tol = kZeroTolerance);

enum class Method { cvode, exact };
enum class Multistep { bdf, adams };
// fixed_point: CVODE's functional iteration, no linear solver (non-stiff problems).
enum class LinearSolver { dense, band, fixed_point };
// The input between samples for CVODE: a C1 cubic (Catmull-Rom) through the samples, across
// which CVODE steps freely, or linear with a stop at every sample (the first-order hold).
enum class Interpolant { cubic, linear };
struct IntegratorOptions {
  Method method = Method::cvode;
  // Adams with fixed-point iteration measured fastest and most accurate on every model
  // (bench/bench_qcar.cpp); BDF with a linear solver is for stiff parameter sets.
  Multistep multistep = Multistep::adams;
  LinearSolver solver = LinearSolver::fixed_point;
  Interpolant interpolant = Interpolant::cubic;
  // The ABA is the small contact deflection u - x_us times k / m_us, so the wheel's position
  // needs an error far below the profile's own size: at rtol 1e-6, atol 1e-11 the Hertz
  // contact's ABA was 2.5 % off (its deflection is ten times smaller than the LTI model's); these
  // keep it within 0.3 % and the other models within 0.1 % (tests/unit/test_qcar_accuracy.cpp),
  // for 1.4-1.8 times the steps.
  double rtol = 1e-7;
  // On positions (m); on velocities times the wheel-on-track mode's angular frequency.
  double atol = 1e-12;
  long max_steps = 100000;  // per output sample
  int max_order = 0;        // CVODE's maximum order; 0 = its default (12 Adams, 5 BDF)
  // invert: the wheel's velocity and position as the exact integrals of the acceleration's
  // interpolant, CVODE integrating only the suspension's deflection and its rate, with atol on
  // the profile (the deflection's tolerance weighted by its effect on the profile): half the
  // steps of the four-state system, and a smaller error (tests/unit/test_qcar_accuracy.cpp).
  // false: the four states [x_s', x_us', x_s, x_us] in CVODE, atol as for simulate.
  bool exact_wheel = true;
};

// States and contact force per sample, for simulate --states.
struct Simulation {
  Eigen::VectorXd aba;     // y = x_us'' (m/s^2)
  Eigen::MatrixXd states;  // n x 5: x_s, x_us, x_s', x_us', dynamic contact force (N); empty
                           // unless requested
};
// Forward model: profile u (m) sampled at `rate` -> acceleration. Starts at rest in the static
// equilibrium on u[0]; u linear between samples (CVODE) or as `hold` says (exact).
Simulation simulate(const QuarterCarParams& p, const Eigen::VectorXd& profile, double rate,
                    const IntegratorOptions& opt = {}, bool states = false,
                    Hold hold = Hold::linear);

// Drift suppression of the inverse: a zero-phase (forward-backward) 2nd-order Butterworth
// high-pass at `cutoff` Hz, odd-extended at both ends by 3 periods of the cut-off (the dsp
// library's filtfilt). The odd extension continues a constant and a ramp (the unknown initial
// position and velocity of the wheel) exactly, and forward-backward the filter has four zeros at
// DC, so polynomials up to the cubic (a constant acceleration offset) are removed inside the
// record. It streams (drift_kernel); this is the whole-signal form.
Eigen::VectorXd suppress_drift(const Eigen::VectorXd& x, double rate, double cutoff);
// The high-pass alone (= scipy.signal.filtfilt(*butter(2, cutoff, 'high', fs=rate), x,
// padtype='odd', padlen=ceil(3 rate / cutoff)), at most n - 1).
Eigen::VectorXd highpass_zero_phase(const Eigen::VectorXd& x, double rate, double cutoff);

// The inverse's default tolerances: rtol 1e-6, atol 1e-10 m on the profile (the suspension's
// states weighted by their effect on it, IntegratorOptions::exact_wheel). The profile's error is
// then below 4e-6 of its RMS on every model (tests/unit/test_qcar_accuracy.cpp: 2 nm of the red
// profile's 0.5 mm, where the profile is wanted to 0.1 mm), for a third of the steps of the
// forward model's tolerances.
inline IntegratorOptions inverse_integrator() {
  IntegratorOptions o;
  o.rtol = 1e-6;
  o.atol = 1e-10;
  return o;
}

struct InvertOptions {
  IntegratorOptions integrator = inverse_integrator();
  // Hz, drift suppression cut-off; 0 = none. A quarter of the band edge: the inverse then keeps
  // the band's gain to 0.001 dB from 2 Hz (tests/programs/one_band.sh).
  double highpass = 0.25;
  double zero_tol = kZeroTolerance;
  bool regularize = false;  // Tikhonov deconvolution instead of integrating the inverse
  double lambda = 1e-6;     // regularisation, relative to |H|^2 at the high-pass cut-off
};
// Inverse model: acceleration (m/s^2) -> profile (m), eq. 8, the result drift-suppressed. Throws
// DataError (source "") if the inverse is unstable and !regularize.
Eigen::VectorXd invert(const QuarterCarParams& p, const Eigen::VectorXd& aba, double rate,
                       const InvertOptions& opt = {});
// The Tikhonov-regularised deconvolution used by invert --regularize:
// argmin |H u - y|^2 + lambda |H(reference_hz)|^2 |u|^2, H the exact (first-order hold)
// discretisation, solved per frequency on the signal zero-padded to a power of two >= 2n.
Eigen::VectorXd deconvolve(const QuarterCarParams& p, const Eigen::VectorXd& aba, double rate,
                           double lambda, double reference_hz);

// The throw of invert() for an unstable inverse (unless opt.regularize) and for options the
// nonlinear model cannot have: DataError (source "").
void check_invertible(const QuarterCarParams& p, const InvertOptions& opt);

// Streaming forms: stage kernels of one channel (frames in, as many out, in order), in bounded
// memory. The recursions (the exact discretisation, CVODE) carry their state across blocks.
// simulate_kernel: the profile in, the ABA (and with states the five columns of
// Simulation::states) out, as simulate(); CVODE's cubic input holds back two samples.
std::unique_ptr<stage::Kernel> simulate_kernel(const QuarterCarParams& p, double rate,
                                               const IntegratorOptions& opt, bool states,
                                               Hold hold = Hold::linear);
// invert_kernel: the ABA in, the drift-suppressed profile out, as invert() (not --regularize,
// a whole-signal deconvolution). The drift suppression holds back about 3 / highpass seconds
// plus the ZeroPhaseFilter's blocks; `threads` for its blocks (0 one per core).
std::unique_ptr<stage::Kernel> invert_kernel(const QuarterCarParams& p, double rate,
                                             const InvertOptions& opt, int threads = 0);
// CVODE's internal steps so far in a kernel of simulate_kernel or invert_kernel (0 with --method
// exact): steps per sample are the integrator's cost.
long integrator_steps(const stage::Kernel& k);
// drift_kernel: suppress_drift streamed (rtw-filter's ZeroPhaseFilter); equal to it to ~1e-12.
std::unique_ptr<stage::Kernel> drift_kernel(double rate, double cutoff, int threads = 0);

struct Bounds {
  double lo, hi;
};
struct FitOptions {
  std::vector<std::string> fixed = {"m_us"};
  bool free_scale = false;  // fit the four identifiable ratios (nothing fixed)
  std::vector<std::pair<std::string, Bounds>> bounds;  // overrides of default_bounds()
  int global_evals = 3000;                             // NLopt stage
  Eigen::Index global_samples = 20000;  // samples the global stage uses (the first ones)
  int max_iterations = 200;             // Ceres stage
  unsigned long seed = 1;               // of the global search: the same data give the same fit
  // The accelerometer chain in the forward model: the simulated ABA through its high-passes
  // (dsp::SensorFilter, the first-order hold's exact discretisation, as the quarter car's),
  // so that the measured ABA is compared with what the sensor would have recorded.
  dsp::SensorResponse sensor;
  std::function<void(const std::string&)> progress;  // null = quiet
};
std::vector<std::pair<std::string, Bounds>> default_bounds();
struct FitResult {
  QuarterCarParams params;
  std::vector<std::string> free;  // keys fitted
  std::string unit = "m/s^2";     // of the residual: the objective's
  double cost = 0;                // 0.5 sum r^2 (unit^2)
  double rmse = 0;                // unit
  double global_rmse = 0;         // after the NLopt stage, on its samples
  // Keys fitted beside the vehicle's (fit_smoother: the prior's a_v, a_r, support_level and
  // noise_density, after the SD's calibration).
  std::vector<std::pair<std::string, double>> extra;
  double sd_scale = 0;  // fit_smoother: the factor its calibration scaled the posterior SD by
  std::vector<std::pair<std::string, double>> sigma;   // 1-sigma per free key (or ratio)
  std::vector<std::pair<std::string, double>> ratios;  // the four identifiable ratios
  std::vector<std::pair<std::string, double>> ratio_sigma;
  InverseCheck inverse;
  double zero_rmse = 0;  // RMSE of predicting zero (the RMS of the measured acceleration)
  // Why the fit may mean nothing: no better than predicting zero, a parameter at its bound, a
  // singular covariance (rtw-qcar prints them, --strict makes them an error).
  std::vector<std::string> warnings;
  std::string report() const;  // for stderr
};
// Fits the LTI parameters so that simulate(profile) (through opt.sensor) matches aba (exact
// discretisation).
FitResult fit(const Eigen::VectorXd& profile, const Eigen::VectorXd& aba, double rate,
              const QuarterCarParams& start, const FitOptions& opt = {});
// The identifiable ratios: k_s/m_s, c/m_s, k_us/m_us, m_s/m_us.
std::vector<std::pair<std::string, double>> ratios(const QuarterCarParams& p);

}  // namespace rtw::qcar
