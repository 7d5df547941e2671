// Integration of acceleration to velocity and displacement with drift suppression: the paper's
// first approach (section 2.1) and its alignment step (section 3.2) double integrate the ABA,
// "adequately filtered to avoid drift effects".
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "rtw/dsp/filter.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

// Default drift-suppression cut-off: 1 Hz in the time domain (the lower band edge of the
// paper's pre-processing), 0.3 cycles per metre in the space domain (wavelengths up to ~3 m,
// the longest irregularities the paper's chain keeps).
double default_drift_cutoff(Domain d);

// scipy.integrate.cumulative_trapezoid(x, dx=1/rate, initial=0).
Eigen::VectorXd cumulative_trapezoid(Eigen::Ref<const Eigen::VectorXd> x, double rate);

struct IntegrateOptions {
  int times = 1;       // 1: velocity, 2: displacement
  double cutoff = -1;  // high-pass after each integration; -1: default_drift_cutoff, 0: none
  int order = 2;       // Butterworth order of that high-pass
  PadOptions pad;      // its padding (sosfiltfilt's defaults)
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

}  // namespace rtw::dsp
