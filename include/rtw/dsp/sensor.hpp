// The accelerometer chain's linear response as a user knows it from the datasheets: first-order
// analog high-passes (an IEPE sensor's discharge time constant, the acquisition's AC coupling)
// and a gain. The file format is rtw-sensor(5); rtw-synth(1) writes the one it simulates.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include "rtw/stage/stage.hpp"

namespace rtw::dsp {

struct SensorResponse {
  std::vector<double> highpass;  // Hz: corners of H_k(s) = s / (s + 2 pi f_k)
  double gain = 1;               // recorded / true acceleration in the pass band
  // H(j 2 pi f) = gain prod_k j f / (j f + f_k).
  std::complex<double> at(double f) const;
  bool ideal() const { return highpass.empty() && gain == 1; }
};

// `key: value` lines ('#' comments): `highpass: F1 [F2 ...]` (Hz, > 0), `gain: G` (> 0, default
// 1). Unknown or repeated keys, malformed or non-positive values are DataErrors naming `source`
// and the line.
SensorResponse parse_sensor(std::string_view text, const std::string& source);
SensorResponse read_sensor(const std::string& path);
std::string format_sensor(const SensorResponse& s);

// The chain run on a sampled signal, causal, from rest. Each high-pass s / (s + w) is the state
// z' = x - w z with output y = x - w z, discretised exactly with the input linear between samples
// (first-order hold: z[k+1] = a z[k] + b0 x[k] + b1 x[k+1], a = exp(-w T)), the same
// discretisation as the quarter car's exact method; then the gain. `inverse` runs that
// recursion's exact inverse, x = y + w z with z[k+1] = z[k] + (b0 y[k] + b1 y[k+1]) / (1 - b1 w):
// its pole at 1 is the integrator of 1 / H = 1 + w / s, whose drift the estimator after it must
// suppress. forward(inverse(y)) = y to rounding.
class SensorFilter : public stage::Kernel {
 public:
  SensorFilter(const SensorResponse& s, double rate, int channels, bool inverse = false);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override { return Eigen::MatrixXd(0, channels_); }
  // The whole signal, one channel.
  static Eigen::VectorXd run(const SensorResponse& s, double rate,
                             const Eigen::Ref<const Eigen::VectorXd>& x, bool inverse = false);

 private:
  struct Section {
    double w, a, b0, b1;
    Eigen::VectorXd z, last;  // per channel: the state and the previous sample (input or output)
  };
  std::vector<Section> sections_;
  double gain_;
  int channels_;
  bool inverse_, started_ = false;
};

}  // namespace rtw::dsp
