// Signals shared by the quarter-car tests.
#pragma once

#include <cmath>
#include <random>

#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {

inline double rel_rms(const Eigen::VectorXd& a, const Eigen::VectorXd& ref) {
  return std::sqrt((a - ref).squaredNorm() / ref.squaredNorm());
}

// Sines across the band of the model (suspension mode 3 Hz, wheel mode 58 Hz), metres.
inline Eigen::VectorXd sines(Eigen::Index n, double rate) {
  Eigen::VectorXd u(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double t = i / rate;
    u[i] = 1e-3 * std::sin(2 * M_PI * 2.5 * t) + 2e-4 * std::sin(2 * M_PI * 40 * t + 0.3) +
           5e-5 * std::sin(2 * M_PI * 210 * t + 1.1) + 1e-5 * std::sin(2 * M_PI * 700 * t);
  }
  return u;
}

// A random profile: white noise, amplitude 0.1 mm, plus a random walk (rail profiles are red).
inline Eigen::VectorXd random_profile(Eigen::Index n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd u(n);
  double walk = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    walk = 0.999 * walk + 2e-5 * g(gen);
    u[i] = walk + 1e-4 * g(gen);
  }
  return u;
}

// Relative RMS difference over the middle of the signals, after the transients of the initial
// state and of the drift suppression at both ends (`skip` seconds each).
inline double rel_rms_middle(const Eigen::VectorXd& a, const Eigen::VectorXd& ref, double rate,
                             double skip) {
  const Eigen::Index s = static_cast<Eigen::Index>(skip * rate), n = a.size() - 2 * s;
  return rel_rms(a.segment(s, n), ref.segment(s, n));
}

// invert(simulate(u)) against u passed through the same drift suppression.
inline double round_trip(double rate, Method sim_method, Method inv_method) {
  QuarterCarParams p = example();
  const Eigen::Index n = static_cast<Eigen::Index>(3 * rate);
  Eigen::VectorXd u = random_profile(n, 11) + sines(n, rate);
  IntegratorOptions so;
  so.method = sim_method;
  Eigen::VectorXd y = simulate(p, u, rate, so).aba;
  InvertOptions io;
  io.integrator.method = inv_method;
  Eigen::VectorXd got = invert(p, y, rate, io);
  Eigen::VectorXd ref = suppress_drift(u, rate, io.highpass);
  return rel_rms_middle(got, ref, rate, 0.8);
}

}  // namespace rtw::qcar
