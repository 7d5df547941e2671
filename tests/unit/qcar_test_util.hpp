// Signals shared by the quarter-car tests.
#pragma once

#include <cmath>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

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

// A red random profile (rail-like): 200 sines from 1 to 1000 Hz, amplitude 1 um (10 Hz/f)^2.5,
// random phases: 0.5 mm RMS and an ABA of about 0.3 m/s^2 RMS, the order of rtw-synth's journeys
// (0.65-1 m/s^2 at 25 km/h); the Hertz wheel stays on the rail.
inline Eigen::VectorXd red_profile(Eigen::Index n, double rate, unsigned seed = 1) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < 200; ++j) {
    const double f = std::pow(1000.0, j / 199.0), a = 1e-6 * std::pow(10 / f, 2.5);
    const double ph = phase(gen);
    if (f >= rate / 2) continue;
    for (Eigen::Index i = 0; i < n; ++i) u[i] += a * std::sin(2 * M_PI * f * i / rate + ph);
  }
  return u;
}

// The exact response of an LTI system (x' = A x + B w, y = C x + D w, from x0) to the C1 cubic
// (Catmull-Rom) interpolant of w that CVODE integrates (ends extended along their secants),
// independent of the CVODE code: on each interval the input is a cubic, so the state and the
// input's derivatives (orders 0-3) form one linear system z' = [[A, B e1^T], [0, N]] z (N the
// shift), stepped by its matrix exponential.
inline Eigen::VectorXd exact_cubic_response(const StateSpace& s, const Eigen::VectorXd& u,
                                            double rate, Eigen::Vector4d x) {
  const Eigen::Index n = u.size();
  Eigen::Matrix<double, 8, 8> M = Eigen::Matrix<double, 8, 8>::Zero();
  M.topLeftCorner<4, 4>() = s.A;
  M.block<4, 1>(0, 4) = s.B;
  M(4, 5) = M(5, 6) = M(6, 7) = 1;
  const Eigen::Matrix<double, 8, 8> E = (M / rate).exp();
  auto at = [&](Eigen::Index k) {
    if (k < 0) return u[0] + static_cast<double>(k) * (u[1] - u[0]);
    if (k >= n) return u[n - 1] + static_cast<double>(k - n + 1) * (u[n - 1] - u[n - 2]);
    return u[k];
  };
  Eigen::VectorXd y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    y[k] = s.C * x + s.D * u[k];
    if (k + 1 == n) break;
    const double p0 = at(k - 1), p1 = at(k), p2 = at(k + 1), p3 = at(k + 2);
    // w(s) = p1 + c1 s + c2 s^2 + c3 s^3, s = (t - t_k) rate
    const double c1 = 0.5 * (p2 - p0), c2 = p0 - 2.5 * p1 + 2 * p2 - 0.5 * p3,
                 c3 = 1.5 * (p1 - p2) + 0.5 * (p3 - p0);
    Eigen::Matrix<double, 8, 1> z;
    z << x, p1, c1 * rate, 2 * c2 * rate * rate, 6 * c3 * rate * rate * rate;
    x = (E * z).head<4>();
  }
  return y;
}
// The LTI quarter car's ABA, from rest in the static equilibrium on u[0].
inline Eigen::VectorXd exact_cubic_response(const QuarterCarParams& p, const Eigen::VectorXd& u,
                                            double rate) {
  return exact_cubic_response(state_space(p), u, rate, Eigen::Vector4d(0, 0, u[0], u[0]));
}
// The LTI inverse (eq. 7) of the ABA y, from rest at zero, before the drift suppression.
inline Eigen::VectorXd exact_cubic_inverse(const QuarterCarParams& p, const Eigen::VectorXd& y,
                                           double rate) {
  return exact_cubic_response(inverse(state_space(p)), y, rate, Eigen::Vector4d::Zero());
}

// invert(simulate(u)) against u passed through the same drift suppression.
// highpass: the inverse's drift high-pass (Hz; negative: InvertOptions' default).
inline double round_trip(double rate, Method sim_method, Method inv_method, double highpass = -1) {
  QuarterCarParams p = example();
  const Eigen::Index n = static_cast<Eigen::Index>(3 * rate);
  Eigen::VectorXd u = random_profile(n, 11) + sines(n, rate);
  IntegratorOptions so;
  so.method = sim_method;
  Eigen::VectorXd y = simulate(p, u, rate, so).aba;
  InvertOptions io;
  io.integrator.method = inv_method;
  if (highpass >= 0) io.highpass = highpass;
  Eigen::VectorXd got = invert(p, y, rate, io);
  Eigen::VectorXd ref = suppress_drift(u, rate, io.highpass);
  return rel_rms_middle(got, ref, rate, 0.8);
}

}  // namespace rtw::qcar
