// The quarter car against exact solutions and SciPy golden vectors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "qcar_test_util.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {
namespace {

TEST(Params, ExampleParsesAndRoundTrips) {
  QuarterCarParams p = example();
  EXPECT_EQ(p.m_us, 750);
  EXPECT_EQ(p.k_us, 1e8);
  EXPECT_TRUE(p.linear());
  QuarterCarParams q = parse_params(format_params(p), "x");
  for (const auto& k : param_keys()) EXPECT_EQ(param(q, k), param(p, k)) << k;
}

void expect_bad_params(const std::string& text, const std::string& what) {
  try {
    parse_params(text, "p.txt");
    FAIL() << "no error for " << text;
  } catch (const DataError& e) {
    EXPECT_EQ(e.source(), "p.txt");
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Params, BadFilesAreClearErrors) {
  const std::string base = "m_s: 4000\nm_us: 750\nk_s: 1.5e6\nc: 2e4\n";
  expect_bad_params(base, "parameter 'k_us' missing");
  expect_bad_params(base + "k_us: -1e9\n", "line 5: parameter 'k_us' is negative");
  expect_bad_params(base + "k_us: 1e9\nmass: 3\n", "line 6: unknown parameter 'mass'");
  expect_bad_params(base + "k_us: 1e9\nc: 3\n", "parameter 'c' repeated (first on line 4)");
  expect_bad_params(base + "k_us: lots\n", "'lots' is not a number");
  expect_bad_params(base + "k_us 1e9\n", "expected 'key: value'");
  EXPECT_EQ(parse_params(base + "k_us: 1e9 # comment\n", "p").k_us, 1e9);
  EXPECT_EQ(parse_params("m_s: 1\nm_us: 1\nk_s: 1\nc: -3\nk_us: 1\n", "p", true).c, -3);
}

TEST(StateSpace, MatchesEquations3To7) {
  QuarterCarParams p = example();
  StateSpace s = state_space(p);
  EXPECT_DOUBLE_EQ(s.A(0, 0), -p.c / p.m_s);
  EXPECT_DOUBLE_EQ(s.A(1, 3), -(p.k_s + p.k_us) / p.m_us);
  EXPECT_DOUBLE_EQ(s.D, p.k_us / p.m_us);
  StateSpace i = inverse(s);
  // A* = A - B C / D: the wheel row vanishes (x_us'' = y), the inverse integrates twice.
  EXPECT_NEAR(i.A.row(1).norm(), 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(i.D, p.m_us / p.k_us);
  // u = x_us + (m_us y - k_s (x_s - x_us) - c (x_s' - x_us')) / k_us
  EXPECT_NEAR(i.C(3), 1.0 + p.k_s / p.k_us, 1e-12);
}

TEST(InverseCheck, PhysicalParamsGiveZeroPairAndSuspensionRoots) {
  QuarterCarParams p = example();
  InverseCheck c = check_inverse(p);
  EXPECT_TRUE(c.stable);
  EXPECT_EQ(c.zeros, 2);
  // Suspension roots of m_s s^2 + c s + k_s = 0: -c/(2 m_s) +- i sqrt(k_s/m_s - (c/2m_s)^2).
  double re = -p.c / (2 * p.m_s), im = std::sqrt(p.k_s / p.m_s - re * re);
  int found = 0;
  for (auto l : c.eigenvalues)
    if (std::abs(l.real() - re) < 1e-9 && std::abs(std::abs(l.imag()) - im) < 1e-9) ++found;
  EXPECT_EQ(found, 2) << c.describe();
  p.c = -2e4;
  c = check_inverse(p);
  EXPECT_FALSE(c.stable);
  ASSERT_EQ(c.unstable.size(), 2u);
  EXPECT_NEAR(c.unstable[0].real(), 2.5, 1e-9);
}

TEST(Discretise, ZeroOrderHoldMatchesClosedFormOscillator) {
  // A 1x1 check through the 4x4 path: with k_s = c = 0 the sprung mass is free (Phi block is
  // [[1, 0], [T, 1]]) and the wheel is an undamped oscillator of w^2 = k_us/m_us.
  QuarterCarParams p{1, 2, 0, 0, 8};
  double T = 0.1, w = 2;
  Discrete d = discretise(state_space(p), T, Hold::zero_order);
  EXPECT_NEAR(d.Phi(0, 0), 1, 1e-14);
  EXPECT_NEAR(d.Phi(2, 0), T, 1e-14);
  EXPECT_NEAR(d.Phi(1, 1), std::cos(w * T), 1e-14);
  EXPECT_NEAR(d.Phi(1, 3), -w * std::sin(w * T), 1e-14);
  EXPECT_NEAR(d.G0(3), 1 - std::cos(w * T), 1e-14);  // x_us step response
}

// A golden file of tools/dev/make_golden_qcar.py: a header line, then "input,output" rows.
std::pair<std::vector<double>, std::vector<double>> read_golden(const std::string& name) {
  std::ifstream f(std::string(RTW_TEST_DATA) + "/" + name);
  EXPECT_TRUE(f) << "missing golden file " << name;
  std::string line;
  std::getline(f, line);
  std::vector<double> in, out;
  while (std::getline(f, line)) {
    auto comma = line.find(',');
    in.push_back(std::stod(line.substr(0, comma)));
    out.push_back(std::stod(line.substr(comma + 1)));
  }
  return {in, out};
}

struct RateCase {
  double rate;
};

TEST(Simulate, ExactMatchesScipyLsim) {
  // tests/data/qcar_lsim.csv from tools/dev/make_golden_qcar.py: scipy.signal.lsim of eqs. 2-6 with
  // the input linear between samples, from the equilibrium on u[0].
  auto [u, want] = read_golden("qcar_lsim.csv");
  ASSERT_EQ(u.size(), 2000u);
  IntegratorOptions ex;
  ex.method = Method::exact;
  Eigen::VectorXd got =
      simulate(example(), Eigen::Map<Eigen::VectorXd>(u.data(), u.size()), 2667, ex).aba;
  EXPECT_LT(rel_rms(got, Eigen::Map<Eigen::VectorXd>(want.data(), want.size())), 1e-9);
}

// The first-order hold: CVODE with the linear interpolant and a stop at every sample at tight
// tolerances solves the same problem as --method exact.
IntegratorOptions linear_input_tight(Multistep lmm = Multistep::bdf,
                                     LinearSolver ls = LinearSolver::dense) {
  IntegratorOptions o;
  o.interpolant = Interpolant::linear;
  o.multistep = lmm;
  o.solver = ls;
  o.rtol = 1e-10;
  o.atol = 1e-14;
  return o;
}

TEST(Simulate, CvodeWithLinearInputMatchesExactDiscretisationOnSines) {
  QuarterCarParams p = example();
  for (double rate : {2667.0, 20625.0}) {
    Eigen::VectorXd u = sines(static_cast<Eigen::Index>(rate * 1.0), rate);
    IntegratorOptions ex;
    ex.method = Method::exact;
    Eigen::VectorXd ref = simulate(p, u, rate, ex).aba;
    Eigen::VectorXd got = simulate(p, u, rate, linear_input_tight()).aba;
    EXPECT_LT(rel_rms(got, ref), 1e-6) << rate;
  }
}

TEST(Simulate, CvodeWithLinearInputMatchesExactDiscretisationOnRandomProfiles) {
  QuarterCarParams p = example();
  const double rate = 2667;
  Eigen::VectorXd u = random_profile(static_cast<Eigen::Index>(rate * 0.5), 7);
  IntegratorOptions ex;
  ex.method = Method::exact;
  Eigen::VectorXd ref = simulate(p, u, rate, ex).aba;
  for (auto lmm : {Multistep::bdf, Multistep::adams})
    for (auto ls : {LinearSolver::dense, LinearSolver::band})
      EXPECT_LT(rel_rms(simulate(p, u, rate, linear_input_tight(lmm, ls)).aba, ref), 1e-6);
}

// The default (cubic interpolant, CVODE stepping across samples) against the exact response to
// the same interpolant: the accuracy README and docs/qcar.md state, 2e-3 relative RMS of the
// ABA, for every method and solver.
TEST(Simulate, CvodeMatchesExactCubicResponse) {
  QuarterCarParams p = example();
  for (double rate : {2667.0, 20625.0}) {
    const Eigen::Index n = static_cast<Eigen::Index>(rate * 0.5);
    Eigen::VectorXd u = random_profile(n, 7) + sines(n, rate);
    Eigen::VectorXd ref = exact_cubic_response(p, u, rate);
    for (auto lmm : {Multistep::bdf, Multistep::adams})
      for (auto ls : {LinearSolver::dense, LinearSolver::band, LinearSolver::fixed_point}) {
        if (rate != 20625.0 && (lmm != Multistep::adams || ls != LinearSolver::fixed_point))
          continue;  // every combination at the ABA rate, the default at both
        IntegratorOptions o;
        o.multistep = lmm;
        o.solver = ls;
        const double e = rel_rms(simulate(p, u, rate, o).aba, ref);
        EXPECT_LT(e, 2e-3) << rate << " " << int(lmm) << " " << int(ls);
      }
    // Tight tolerances converge to it: the reference is the problem CVODE solves.
    IntegratorOptions tight;
    tight.rtol = 1e-11;
    tight.atol = 1e-16;
    EXPECT_LT(rel_rms(simulate(p, u, rate, tight).aba, ref), 1e-6) << rate;
  }
}

TEST(SuppressDrift, RemovesConstantRampAndQuadratic) {
  // The odd extension continues a constant and a ramp exactly, and the forward-backward
  // high-pass has four zeros at DC: what is left of a + b t is the start transient of the
  // filter's steady state for a constant (it decays over the 3 s pad); a quadratic goes in the
  // interior, 3 / cutoff from either end.
  const double rate = 1000, fc = 1;
  Eigen::VectorXd u = random_profile(20000, 3), ramp(20000), quad(20000);
  for (int i = 0; i < 20000; ++i) {
    const double t = i / rate;
    ramp[i] = 0.2 - 3e-3 * t;
    quad[i] = 4e-3 * t * t;
  }
  const Eigen::VectorXd a = suppress_drift(u, rate, fc);
  EXPECT_LT((suppress_drift(u + ramp, rate, fc) - a).cwiseAbs().maxCoeff(), 1e-5 * 0.2);
  const Eigen::VectorXd dq = suppress_drift(u + quad, rate, fc) - a;
  EXPECT_LT(dq.segment(3000, 14000).cwiseAbs().maxCoeff(), 1e-5 * quad.maxCoeff());
  EXPECT_GT((a - u).norm(), 1e-3 * u.norm());  // it does change the signal
}

TEST(Nonlinear, HertzContactLinearisesToItsTangentStiffness) {
  // Small inputs about the static load: the Hertzian force c_h d^1.5 acts like the tangent
  // stiffness 1.5 c_h d0^0.5; the linear model with that k_us is the reference.
  QuarterCarParams h = example();
  h.c_h = 1e11;
  const double d0 = h.hertz_compression();
  EXPECT_NEAR(h.c_h * std::pow(d0, 1.5), (h.m_s + h.m_us) * kGravity, 1e-6);
  QuarterCarParams l = example();
  l.k_us = 1.5 * h.c_h * std::sqrt(d0);
  const double rate = 2667;
  Eigen::VectorXd u = 1e-4 * sines(2667, rate);  // 0.1 um against d0 = 60 um: nearly linear
  IntegratorOptions o;
  o.atol = 1e-17;  // the input is 0.1 um: the absolute tolerance scaled with it
  Eigen::VectorXd yh = simulate(h, u, rate, o).aba, yl = simulate(l, u, rate, o).aba;
  EXPECT_LT(rel_rms(yh, yl), 3e-4);
  Eigen::VectorXd big = 1e2 * sines(2667, rate);  // 0.1 m: far from linear
  EXPECT_GT(rel_rms(simulate(h, big, rate).aba, simulate(l, big, rate).aba), 1e-2);
}

TEST(Nonlinear, WheelMayLeaveTheRail) {
  // A 5 mm, 150 Hz profile lifts the wheel: the contact force never pulls (>= -static load),
  // reaches it, and the linear contact would have pulled.
  QuarterCarParams h = example();
  h.c_h = 1e11;
  const double rate = 20625;
  Eigen::VectorXd u(2000);
  for (int i = 0; i < 2000; ++i) u[i] = 5e-3 * std::sin(2 * M_PI * 150 * i / rate);
  Simulation s = simulate(h, u, rate, {}, true);
  const double load = (h.m_s + h.m_us) * kGravity;
  EXPECT_GE(s.states.col(4).minCoeff(), -load - 1e-6);
  EXPECT_NEAR(s.states.col(4).minCoeff(), -load, 1e-6);
  Simulation lin = simulate(example(), u, rate, {}, true);
  EXPECT_LT(lin.states.col(4).minCoeff(), -2 * load);
}

TEST(Nonlinear, CubicSpringAndFrictionChangeTheResponse) {
  QuarterCarParams p = example();
  const double rate = 2667;
  Eigen::VectorXd u = sines(2667, rate);
  Eigen::VectorXd y0 = simulate(p, u, rate).aba;
  QuarterCarParams f = p;
  f.f_c = 500;  // N: of the order of the damping force c v
  EXPECT_GT(rel_rms(simulate(f, u, rate).aba, y0), 1e-4);
  QuarterCarParams k = p;
  k.k_3 = 1e12;  // N/m^3: k_3 d^2 ~ k_s at d = 1.2 mm
  EXPECT_GT(rel_rms(simulate(k, u, rate).aba, y0), 1e-4);
  IntegratorOptions ex;
  ex.method = Method::exact;
  EXPECT_THROW(simulate(k, u, rate, ex), DataError);
}

TEST(Nonlinear, InvertRecoversTheProfileThroughTheHertzContact) {
  // Hertz contact, friction and a cubic spring: invert(simulate(u)) with CVODE at 20 625 Hz.
  QuarterCarParams p = example();
  p.c_h = 1e11, p.f_c = 200, p.k_3 = 1e12;
  const double rate = 20625;
  // 2 mm at 2.5 Hz, 10 um at 40 Hz, 2 um at 150 Hz: dynamic compression about 10 um against the
  // static 60 um, so the contact is nonlinear but never lost.
  Eigen::VectorXd u(static_cast<Eigen::Index>(2 * rate));
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double t = i / rate;
    u[i] = 2e-3 * std::sin(2 * M_PI * 2.5 * t) + 1e-5 * std::sin(2 * M_PI * 40 * t) +
           2e-6 * std::sin(2 * M_PI * 150 * t + 1);
  }
  Simulation s = simulate(p, u, rate, {}, true);
  ASSERT_GT(s.states.col(4).minCoeff(), -p.load());  // in contact all the time
  // A 1 Hz drift high-pass (not the 0.25 Hz default): this 2 s signal is shorter than its period.
  InvertOptions one_hz;
  one_hz.highpass = 1.0;
  Eigen::VectorXd got = invert(p, s.aba, rate, one_hz);
  Eigen::VectorXd ref = suppress_drift(u, rate, 1.0);
  const double e = rel_rms_middle(got, ref, rate, 0.6);
  RecordProperty("nonlinear_round_trip", std::to_string(e));
  EXPECT_LT(e, 2e-3);
  // The LTI inverse with the tangent stiffness is worse: the contact is nonlinear here.
  QuarterCarParams l = example();
  l.k_us = 1.5 * p.c_h * std::sqrt(p.hertz_compression());
  IntegratorOptions ex;
  ex.method = Method::exact;
  InvertOptions io = one_hz;
  io.integrator = ex;
  const double e_lti = rel_rms_middle(invert(l, s.aba, rate, io), ref, rate, 0.6);
  RecordProperty("tangent_lti_round_trip", std::to_string(e_lti));
  EXPECT_GT(e_lti, 2 * e);
}

TEST(Invert, ExactRoundTripAtAnyRate) {
  for (double rate : {500.0, 2667.0, 20625.0})
    EXPECT_LT(round_trip(rate, Method::exact, Method::exact), 1e-4) << rate;
}

TEST(Invert, UnstableInverseIsAClearErrorAndRegularizeIsBounded) {
  QuarterCarParams p = example();
  p.c = -2e4;  // negative damping: A* has eigenvalues 2.5 +- 19.2i
  const double rate = 2667;
  Eigen::VectorXd u = random_profile(4 * 2667, 5);
  IntegratorOptions so;
  so.method = Method::exact;
  Eigen::VectorXd y = simulate(example(), u, rate, so).aba;
  try {
    invert(p, y, rate);
    FAIL() << "no error";
  } catch (const DataError& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("unstable"), std::string::npos) << m;
    EXPECT_NE(m.find("2.5"), std::string::npos) << m;
    EXPECT_NE(m.find("--regularize"), std::string::npos) << m;
  }
  InvertOptions io;
  io.regularize = true;
  io.highpass = 1.0;  // the reference below: 1 Hz, not the 0.25 Hz default, on this 4 s signal
  Eigen::VectorXd r = invert(p, y, rate, io);
  ASSERT_TRUE(r.allFinite());
  Eigen::VectorXd ref = suppress_drift(u, rate, 1.0);
  const double bounded = r.norm() / ref.norm();
  RecordProperty("unstable_regularized_norm_ratio", std::to_string(bounded));
  EXPECT_LT(bounded, 10);  // bounded: of the order of the true profile
  // With the right (stable) parameters the regularised deconvolution recovers the profile.
  Eigen::VectorXd good = invert(example(), y, rate, io);
  EXPECT_LT(rel_rms_middle(good, ref, rate, 1.0), 1e-3);
}

TEST(HighpassZeroPhase, MatchesScipyFiltfilt) {
  // tests/data/qcar_highpass.csv from tools/dev/make_golden_qcar.py: x, then
  // scipy.signal.filtfilt(*butter(2, 1.0, 'high', fs=100), x, padtype='odd', padlen=300).
  auto [x, want] = read_golden("qcar_highpass.csv");
  ASSERT_EQ(x.size(), 1000u);
  Eigen::VectorXd got =
      highpass_zero_phase(Eigen::Map<Eigen::VectorXd>(x.data(), x.size()), 100, 1.0);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-10) << i;
}

// CVODE in bounded work. A wheel at 1e148 Hz (k_us 1e300) is refused before any step, whatever
// the solver; a stiff set within that limit ends at the step budget between two samples
// instead of looping (with CV_ONE_STEP, CVODE's own limit counts within one call).
TEST(Cvode, RefusesAModeFarAboveTheSampling) {
  QuarterCarParams p = example();
  p.k_us = 1e300;
  const Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(100, 0, 1e-4);
  for (auto solver : {LinearSolver::fixed_point, LinearSolver::dense, LinearSolver::band}) {
    IntegratorOptions o;
    o.solver = solver;
    try {
      simulate(p, u, 2000, o);
      FAIL() << "k_us 1e300 integrated";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("fastest mode"), std::string::npos) << e.what();
    }
  }
  p.k_us = 1e8;  // the example's 58 Hz wheel: integrated
  EXPECT_TRUE(simulate(p, u, 2000).aba.allFinite());
}

TEST(Cvode, EndsAtTheStepBudget) {
  QuarterCarParams p = example();
  p.k_us = 1e11;  // the wheel at 1.8 kHz, 1.8 x the sample rate: within the mode limit
  Eigen::VectorXd u(200);
  for (Eigen::Index i = 0; i < u.size(); ++i) u[i] = 1e-4 * std::sin(0.3 * static_cast<double>(i));
  IntegratorOptions o;
  o.max_steps = 3;  // far fewer than this wheel needs between two samples
  try {
    simulate(p, u, 1000, o);
    FAIL() << "no error at a budget of 3 steps a sample";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("steps without reaching sample"), std::string::npos)
        << e.what();
  }
  o.max_steps = 100000;
  EXPECT_TRUE(simulate(p, u, 1000, o).aba.allFinite());
}

}  // namespace
}  // namespace rtw::qcar
