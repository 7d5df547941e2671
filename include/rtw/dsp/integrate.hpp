// Integration of acceleration to velocity and displacement with drift suppression: the paper's
// first approach (section 2.1) and its alignment step (section 3.2) double integrate the ABA,
// "adequately filtered to avoid drift effects".
#pragma once

#include <Eigen/Core>
#include <complex>
#include <memory>
#include <string>
#include <vector>

#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/sensor.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

// How to integrate: the trapezoidal rule (scipy's cumulative_trapezoid) with a zero-phase
// Butterworth high-pass after each integration, or the spectral integrator, the exact integral
// 1 / (i 2 pi f) as a frequency response with the same zero-phase high-pass magnitude (an FIR
// by overlap-save). The trapezoid's gain falls as (pi f / rate) / tan(pi f / rate): -1.1 dB per
// integration at 500 Hz and 2667 Hz; the spectral integrator is exact over the whole band.
enum class IntegrationMethod { trapezoid, spectral };

// Default drift-suppression cut-off. Trapezoid: 1 Hz in the time domain (the lower band edge
// of the paper's pre-processing), 0.3 cycles per metre in the space domain (wavelengths up to
// ~3 m). Spectral: a quarter of those, 0.25 Hz and 0.075 cycles/m, far enough below the band
// edge that the in-band content is kept (-0.0003 dB at 2 Hz for --times 2), the band-pass
// before the integration doing the band limiting once.
double default_drift_cutoff(Domain d, IntegrationMethod m = IntegrationMethod::trapezoid);

// scipy.integrate.cumulative_trapezoid(x, dx=1/rate, initial=0).
Eigen::VectorXd cumulative_trapezoid(Eigen::Ref<const Eigen::VectorXd> x, double rate);

struct IntegrateOptions {
  int times = 1;       // 1: velocity, 2: displacement
  double cutoff = -1;  // high-pass after each integration; -1: default_drift_cutoff, 0: none
  int order = 2;       // Butterworth order of that high-pass
  PadOptions pad;      // its padding (sosfiltfilt's defaults)
  IntegrationMethod method = IntegrationMethod::trapezoid;
  // The accelerometer chain to undo before integrating (spectral only): the integral of a / H.
  SensorResponse sensor;
};
// The drift-suppression high-pass for a stream of `rate` (empty Sos if cutoff is 0).
Sos drift_highpass(double rate, Domain d, const IntegrateOptions& o);

// Whole-signal reference: `times` x (cumulative_trapezoid, then filtfilt with the high-pass).
Eigen::VectorXd integrate(Eigen::Ref<const Eigen::VectorXd> x, double rate, Domain d,
                          const IntegrateOptions& o = {});

// Unit after one integration over the axis unit u ("s" or "m"): "A/u^2" -> "A/u", "A/u" -> "A",
// "-" -> u, otherwise "A*u". So m/s^2 -> m/s -> m.
std::string integrated_unit(const std::string& unit, const std::string& axis_unit);

// Streaming version of integrate() for several channels in bounded memory (the high-passes
// are ZeroPhaseFilter stages); equal to integrate() of the whole signal to ~1e-15 of the peak.
class Integrator : public stage::Kernel {
 public:
  Integrator(double rate, Domain d, int channels, const IntegrateOptions& o = {}, int threads = 0);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  struct Pass {
    Eigen::VectorXd last, sum;  // trapezoid state per channel
    bool started = false;
    std::unique_ptr<ZeroPhaseFilter> hp;
  };
  Eigen::MatrixXd feed(std::size_t stage, Eigen::MatrixXd x, bool final);
  double dx_;
  int channels_;
  std::vector<Pass> passes_;
};

// The spectral integrator's response at frequency f: (1 / (i 2 pi f))^times times the zero-phase
// drift high-pass (r^2N / (1 + r^2N))^times, r = f / cutoff, N = order (what filtfilt with an
// analog Butterworth high-pass after each integration gives), divided by the sensor's H(f)
// (o.sensor); 0 at f = 0. 1 / H grows as 1 / f below a sensor corner, but the drift high-pass
// falls as f^(2 N times) there, so the product stays bounded and the FIR's length is the drift
// high-pass's (spectral_taps): the deconvolution is well conditioned above the drift cut-off.
std::complex<double> spectral_response(double f, double cutoff, const IntegrateOptions& o);
// Its FIR length at `rate`: the power of two of at least 8 / cutoff seconds (the high-pass's
// memory decays to ~1e-6 well inside it, so the sampled response is the response).
int spectral_taps(double rate, double cutoff);
// The spectral integrator on several channels, bounded memory (an OverlapSave FIR).
std::unique_ptr<stage::Kernel> spectral_integrator(double rate, Domain d, int channels,
                                                   const IntegrateOptions& o);

// The inverse of integration, for the forward direction's simplest model (eq. 9's physics: the
// ABA is the second time derivative of the profile): the central difference, times 1:
// (x[n+1] - x[n-1]) rate / 2, times 2: (x[n+1] - 2 x[n] + x[n-1]) rate^2, the signal extended
// by odd reflection about its end samples (so the ends get the one-sided first difference, as
// numpy.gradient, and a second difference of 0). Exact for polynomials of degree times + 1;
// its response is i sin(w) rate (times 1), -(2 sin(w / 2) rate)^2 (times 2), w = 2 pi f / rate.
class CentralDifference : public stage::Kernel {
 public:
  CentralDifference(double rate, int times, int channels);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  Eigen::MatrixXd centres(const Eigen::MatrixXd& b) const;  // rows 1..b.rows() - 2
  double rate_;
  int times_;
  Eigen::MatrixXd carry_;  // the last two frames (fewer before two have come)
  bool started_ = false;
};
// Unit after one differentiation over the axis unit u: "A/u" -> "A/u^2", "A*u" -> "A",
// "-" -> "1/u", otherwise "A/u". So m -> m/s -> m/s^2.
std::string differentiated_unit(const std::string& unit, const std::string& axis_unit);

}  // namespace rtw::dsp
