// State-space form of the quarter car (eqs. 2-7), its exact discretisation and the stability
// check of the inverse.
#include <Eigen/Eigenvalues>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "rtw/qcar/qcar.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar {

StateSpace state_space(const QuarterCarParams& p) {
  StateSpace s;
  const double ms = p.m_s, mus = p.m_us;
  // eq. 3
  s.A << -p.c / ms, p.c / ms, -p.k_s / ms, p.k_s / ms,              //
      p.c / mus, -p.c / mus, p.k_s / mus, -(p.k_s + p.k_us) / mus,  //
      1, 0, 0, 0,                                                   //
      0, 1, 0, 0;
  s.B << 0, p.k_us / mus, 0, 0;  // eq. 4
  s.C = s.A.row(1);              // eq. 5: y = x_us''
  s.D = p.k_us / mus;            // eq. 6
  return s;
}

StateSpace inverse(const StateSpace& s) {
  StateSpace i;  // eq. 7
  i.D = 1.0 / s.D;
  i.C = -i.D * s.C;
  i.B = s.B * i.D;
  i.A = s.A - i.B * s.C;
  return i;
}

Discrete discretise(const StateSpace& s, double T, Hold hold) {
  // exp of [[A T, B T, 0], [0, 0, 1], [0, 0, 0]] = [[Phi, Q1, Q2], [0, 1, 1], [0, 0, 1]] with
  // Q1 = int_0^T e^{A s} ds B and Q2 = (1/T) int_0^T e^{A (T - t)} t dt B: the response to an
  // input linear over the interval is Phi x + Q1 u[k] + Q2 (u[k+1] - u[k]).
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  M.topLeftCorner<4, 4>() = s.A * T;
  M.block<4, 1>(0, 4) = s.B * T;
  M(4, 5) = 1;
  Eigen::Matrix<double, 6, 6> E = M.exp();
  Discrete d;
  d.Phi = E.topLeftCorner<4, 4>();
  Eigen::Vector4d q1 = E.block<4, 1>(0, 4), q2 = E.block<4, 1>(0, 5);
  if (hold == Hold::linear) {
    d.G0 = q1 - q2;
    d.G1 = q2;
  } else {
    d.G0 = q1;
    d.G1.setZero();
  }
  d.C = s.C;
  d.D = s.D;
  return d;
}

InverseCheck check_inverse(const QuarterCarParams& p, double zero_tol) {
  StateSpace inv = inverse(state_space(p));
  InverseCheck c;
  c.eigenvalues = Eigen::EigenSolver<Eigen::Matrix4d>(inv.A, false).eigenvalues();
  const double tol = zero_tol * inv.A.norm();
  for (const auto& l : c.eigenvalues) {
    if (std::abs(l) <= tol) {
      ++c.zeros;
    } else if (l.real() > tol) {
      c.stable = false;
      c.unstable.push_back(l);
    }
  }
  return c;
}

namespace {
std::string complex_text(std::complex<double> l) {
  std::ostringstream o;
  o.precision(6);
  o << l.real();
  if (l.imag() != 0) o << (l.imag() < 0 ? "-" : "+") << std::abs(l.imag()) << "i";
  return o.str();
}
}  // namespace

std::string InverseCheck::describe() const {
  std::string s = stable ? "stable" : "unstable";
  s += " (" + std::to_string(zeros) + " zero eigenvalues); eigenvalues of A*:";
  for (const auto& l : eigenvalues) s += " " + complex_text(l);
  if (!stable) {
    s += "; with positive real part:";
    for (const auto& l : unstable) s += " " + complex_text(l);
  }
  return s;
}

}  // namespace rtw::qcar
