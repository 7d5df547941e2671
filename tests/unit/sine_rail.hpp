// A rail-like profile with an exact formula for the alignment tests: sines of wavelengths
// 0.1-3 m (log-uniform) with random phases and amplitudes proportional to the wavelength, so a
// shifted copy and its derivatives can be evaluated exactly at any position.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

namespace rtw::test {

struct SineRail {
  std::vector<double> amplitude, wavenumber, phase;
  SineRail(unsigned seed, int sines, double amplitude_per_metre) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < sines; ++i) {
      const double wavelength = 0.1 * std::pow(30.0, u(rng));
      wavenumber.push_back(2 * M_PI / wavelength);
      amplitude.push_back(amplitude_per_metre * wavelength);
      phase.push_back(2 * M_PI * u(rng));
    }
  }
  // The height at x (m), or its first or second derivative along x.
  double height(double x, int derivative = 0) const {
    double v = 0;
    for (std::size_t i = 0; i < amplitude.size(); ++i) {
      const double arg = wavenumber[i] * x + phase[i], k = wavenumber[i];
      v += derivative == 0   ? amplitude[i] * std::sin(arg)
           : derivative == 1 ? amplitude[i] * k * std::cos(arg)
                             : -amplitude[i] * k * k * std::sin(arg);
    }
    return v;
  }
  // Samples every `spacing` m from x0 at positions x - shift (the signal reported at x saw the
  // rail at x - shift), plus white noise of the given RMS.
  Eigen::VectorXd sample(double x0, double spacing, int n, double shift, double noise,
                         unsigned seed) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0, 1);
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) out[i] = height(x0 + i * spacing - shift) + noise * g(rng);
    return out;
  }
};

}  // namespace rtw::test
