// The accelerometer chain's linear response as a user knows it from the datasheets: first-order
// analog high-passes (an IEPE sensor's discharge time constant, the acquisition's AC coupling)
// and a gain. The file format is rtw-sensor(5); rtw-synth(1) writes the one it simulates.
#pragma once

#include <complex>
#include <string>
#include <string_view>
#include <vector>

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

}  // namespace rtw::dsp
