// Spectral helpers shared by the synthetic-data tests: a Welch cross spectrum and decibels.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <numbers>
#include <unsupported/Eigen/FFT>
#include <vector>

namespace rtw::synth::test {

// Welch estimate (Hann window, 50 % overlap) of the one-sided cross spectrum of x and y in
// cycles per unit: G_xy(f_k), f_k = k / (seg dx), k = 0..seg/2.
inline std::vector<std::complex<double>> welch(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                               double dx, int seg) {
  Eigen::FFT<double> fft;
  std::vector<double> w(seg);
  double w2 = 0;
  for (int i = 0; i < seg; ++i)
    w[i] = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * i / seg), w2 += w[i] * w[i];
  std::vector<std::complex<double>> g(seg / 2 + 1, 0.0), fx, fy;
  int count = 0;
  for (Eigen::Index s = 0; s + seg <= x.size(); s += seg / 2, ++count) {
    std::vector<double> a(seg), b(seg);
    const double ma = x.segment(s, seg).mean(), mb = y.segment(s, seg).mean();
    for (int i = 0; i < seg; ++i) a[i] = (x[s + i] - ma) * w[i], b[i] = (y[s + i] - mb) * w[i];
    fft.fwd(fx, a);
    fft.fwd(fy, b);
    for (int k = 0; k <= seg / 2; ++k) g[k] += fx[k] * std::conj(fy[k]);
  }
  for (int k = 0; k <= seg / 2; ++k) g[k] *= 2.0 * dx / (w2 * count);
  return g;
}

inline double db(double r) {
  return 10 * std::log10(r);
}

}  // namespace rtw::synth::test
