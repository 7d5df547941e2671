// The accuracy rtw-qcar's CVODE reaches at its default tolerances, per model, against a
// reference solution of the same problem (the C1 cubic interpolant of the input between
// samples), on a rail-like red profile at the ABA rate of 20 625 Hz: for the LTI model the exact
// response to that interpolant (matrix exponentials, tests/unit/qcar_test_util.hpp), for the
// nonlinear models a CVODE solve at tight tolerances that is shown to have converged. docs/qcar.md
// states these bounds.
#include <gtest/gtest.h>

#include <cstdio>

#include "qcar_test_util.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {
namespace {

constexpr double kRate = 20625;
const Eigen::Index kN = static_cast<Eigen::Index>(1.0 * kRate);
// The error is measured after the first 0.25 s: the start from rest is a large transient of the
// ABA that would flatter a relative error.
const Eigen::Index kSkip = static_cast<Eigen::Index>(0.25 * kRate);
double err(const Eigen::VectorXd& a, const Eigen::VectorXd& ref) {
  return rel_rms(a.tail(kN - kSkip), ref.tail(kN - kSkip));
}

IntegratorOptions tight(double rtol = 1e-11, double atol = 1e-16) {
  IntegratorOptions o;
  o.rtol = rtol;
  o.atol = atol;
  return o;
}

// The raw inverse (no drift suppression): the integrator's error alone.
Eigen::VectorXd raw_inverse(const QuarterCarParams& p, const Eigen::VectorXd& y,
                            const IntegratorOptions& o) {
  InvertOptions io;
  io.integrator = o;
  io.highpass = 0;
  return invert(p, y, kRate, io);
}

TEST(Accuracy, LinearModelAgainstTheExactCubicResponse) {
  const QuarterCarParams p = example();
  const Eigen::VectorXd u = red_profile(kN, kRate);
  const Eigen::VectorXd y = exact_cubic_response(p, u, kRate);
  const double e_sim = err(simulate(p, u, kRate).aba, y);
  const Eigen::VectorXd inv = exact_cubic_inverse(p, y, kRate);
  const double e_inv = err(raw_inverse(p, y, inverse_integrator()), inv);
  // The four-state inverse (IntegratorOptions::exact_wheel false) at the forward model's
  // tolerances: the formulation and defaults before.
  IntegratorOptions four;
  four.exact_wheel = false;
  const double e_four = err(raw_inverse(p, y, four), inv);
  RecordProperty("simulate", std::to_string(e_sim));
  RecordProperty("invert", std::to_string(e_inv));
  RecordProperty("invert_four_states", std::to_string(e_four));
  std::printf("linear: simulate %.2g, invert %.2g (four states %.2g)\n", e_sim, e_inv, e_four);
  EXPECT_LT(e_sim, 3e-4);   // measured 1.5e-4
  EXPECT_LT(e_inv, 6e-5);   // measured 3.8e-7 (the wheel integrated exactly)
  EXPECT_LT(e_four, 6e-5);  // measured 3.0e-5
}

// The nonlinear options at the strength of bench/bench_qcar.cpp, with the bounds of the
// relative RMS error of the ABA (simulate) and of the raw profile (invert), about twice the
// measured values of the formulations before (the four-state inverse). The ABA's error is CVODE's
// relative error of the wheel's position divided by the contact deflection (ABA m_us / k): the
// Hertz contact's tangent stiffness (1.2e9 N/m against k_us = 1e8) makes that deflection ten times
// smaller, and the error ten times larger.
struct Model {
  const char* name;
  QuarterCarParams p;
  double simulate, invert;
};
std::vector<Model> nonlinear() {
  QuarterCarParams h = example(), f = example(), k = example(), all = example();
  h.c_h = all.c_h = 1e11;
  f.f_c = all.f_c = 200;
  k.k_3 = all.k_3 = 1e12;
  // Measured: simulate; invert (the exact wheel at invert's defaults); invert with four states at
  // the forward model's tolerances (the formulation and defaults before).
  return {{"hertz", h, 5e-3, 2e-4},     // measured 2.7e-3; 4.3e-6; 1.1e-5
          {"friction", f, 3e-4, 2e-4},  // 4.8e-5; 2.9e-7; 8.5e-6
          {"cubic", k, 8e-4, 3e-5},     // 1.4e-4; 1.3e-6; 6.4e-6
          {"all", all, 2e-3, 3e-4}};    // 1.0e-3; 2.1e-7; 2.3e-5
}

TEST(Accuracy, NonlinearModelsAgainstATightSolve) {
  const Eigen::VectorXd u = red_profile(kN, kRate);
  for (const Model& m : nonlinear()) {
    const Eigen::VectorXd ref = simulate(m.p, u, kRate, tight()).aba;
    // The reference has converged: ten times tighter changes it by far less than the bound.
    const double e_ref = err(simulate(m.p, u, kRate, tight(1e-12, 1e-17)).aba, ref);
    const double e_sim = err(simulate(m.p, u, kRate).aba, ref);
    // The inverse's reference is the four-state formulation at tight tolerances, an integration
    // independent of the exact wheel's; the two agree at tight tolerances.
    IntegratorOptions four = tight();
    four.exact_wheel = false;
    const Eigen::VectorXd inv_ref = raw_inverse(m.p, ref, four);
    const double e_inv_ref = err(raw_inverse(m.p, ref, tight()), inv_ref);
    const double e_inv = err(raw_inverse(m.p, ref, inverse_integrator()), inv_ref);
    four.rtol = IntegratorOptions{}.rtol;
    four.atol = IntegratorOptions{}.atol;
    const double e_four = err(raw_inverse(m.p, ref, four), inv_ref);
    RecordProperty(std::string(m.name) + "_simulate", std::to_string(e_sim));
    RecordProperty(std::string(m.name) + "_invert", std::to_string(e_inv));
    RecordProperty(std::string(m.name) + "_invert_four_states", std::to_string(e_four));
    std::printf("%s: simulate %.2g, invert %.2g (four states %.2g; tight solves %.2g apart)\n",
                m.name, e_sim, e_inv, e_four, e_inv_ref);
    EXPECT_LT(e_ref, 1e-6) << m.name;
    EXPECT_LT(e_inv_ref, 1e-6) << m.name;
    EXPECT_LT(e_sim, m.simulate) << m.name;
    EXPECT_LT(e_inv, m.invert) << m.name;
    EXPECT_LT(e_four, m.invert) << m.name;
  }
}

// The exact wheel with the input linear between samples (--input linear: the velocity gains
// T (y_k + y_k+1) / 2, the position T v_k + T^2 (2 y_k + y_k+1) / 6) against the four states in
// CVODE on the same problem, all three nonlinear options, at tight tolerances (measured 8.9e-9;
// the four states ten times tighter move by 4.4e-9).
TEST(Accuracy, ExactWheelWithLinearInputEqualsFourStates) {
  QuarterCarParams p = nonlinear().back().p;
  const Eigen::Index n = static_cast<Eigen::Index>(0.3 * kRate);
  const Eigen::VectorXd y = simulate(p, red_profile(n, kRate), kRate).aba;
  IntegratorOptions o = tight();
  o.interpolant = Interpolant::linear;
  IntegratorOptions four = o;
  four.exact_wheel = false;
  const Eigen::VectorXd a = raw_inverse(p, y, o), b = raw_inverse(p, y, four);
  four.rtol = 1e-12, four.atol = 1e-17;
  const Eigen::VectorXd c = raw_inverse(p, y, four);
  const Eigen::Index skip = static_cast<Eigen::Index>(0.05 * kRate);
  auto d = [&](const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
    return rel_rms(u.tail(n - skip), v.tail(n - skip));
  };
  std::printf("linear input: exact wheel and four states %.2g apart, four states tighter %.2g\n",
              d(a, b), d(a, c));
  EXPECT_LT(d(a, b), 1e-6);
}

}  // namespace
}  // namespace rtw::qcar
