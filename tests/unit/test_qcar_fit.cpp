// The slow quarter-car tests (CTest label `slow`): the parameter fit and the CVODE round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "qcar_test_util.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {
namespace {

TEST(Invert, CvodeRoundTripAt20625Hz) {
  // CVODE both ways at the default tolerances: the residual is the tolerance's error integrated
  // twice by the inverse (4e-3 measured; docs/qcar.md), beside the interpolants' own difference.
  // A 1 Hz drift high-pass: with the default 0.25 Hz that error below 1 Hz passes on this 3 s
  // signal and the residual is 5.8e-2 (measured; the default method is exact).
  double e = round_trip(20625.0, Method::cvode, Method::cvode, 1.0);
  RecordProperty("rel_rms", std::to_string(e));
  EXPECT_LT(e, 1e-2);
  EXPECT_GT(e, 1e-6);  // it is not zero: the test can tell
}

// Paired data for the fit: a random profile at 2667 Hz and its simulated acceleration, with
// Gaussian measurement noise of `noise` times the acceleration's RMS.
struct Pair {
  Eigen::VectorXd u, a;
};
// A red random profile like a rail's: 200 sines at log-spaced frequencies from 1 to 1000 Hz with
// random phases, amplitude 0.1 mm (10 Hz / f)^2.5: the slow suspension mode is excited as well.
Eigen::VectorXd red_profile(Eigen::Index n, double rate, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < 200; ++j) {
    const double f = std::pow(1000.0, j / 199.0), a = 1e-4 * std::pow(10 / f, 2.5), ph = phase(gen);
    for (Eigen::Index i = 0; i < n; ++i) u[i] += a * std::sin(2 * M_PI * f * i / rate + ph);
  }
  return u;
}

Pair fit_data(double noise, unsigned seed) {
  const double rate = 2667;
  Eigen::VectorXd u = red_profile(static_cast<Eigen::Index>(10 * rate), rate, seed);
  IntegratorOptions ex;
  ex.method = Method::exact;
  Eigen::VectorXd a = simulate(example(), u, rate, ex).aba;
  std::mt19937 gen(seed + 1);
  std::normal_distribution<double> g(0.0, noise * std::sqrt(a.squaredNorm() / a.size()));
  for (auto& v : a) v += g(gen);
  return {u, a};
}

QuarterCarParams three_times_off() {
  QuarterCarParams p = example();
  p.m_s *= 3, p.k_s /= 3, p.c *= 3, p.k_us /= 3;  // m_us stays: it is held
  return p;
}

void expect_within(const QuarterCarParams& got, double tol) {
  QuarterCarParams truth = example();
  for (const char* k : {"m_s", "m_us", "k_s", "c", "k_us"})
    EXPECT_NEAR(param(got, k) / param(truth, k), 1.0, tol) << k;
}

TEST(Fit, RecoversParametersFromNoiselessData) {
  Pair d = fit_data(0.0, 21);
  FitResult r = fit(d.u, d.a, 2667, three_times_off());
  expect_within(r.params, 0.01);
  EXPECT_EQ(r.params.m_us, 750);  // held
  EXPECT_EQ(r.free, (std::vector<std::string>{"m_s", "k_s", "c", "k_us"}));
  EXPECT_TRUE(r.inverse.stable);
}

TEST(Fit, RecoversParametersWithOnePercentNoise) {
  Pair d = fit_data(0.01, 22);
  FitResult r = fit(d.u, d.a, 2667, three_times_off());
  expect_within(r.params, 0.05);
  // The RMSE is the noise level, and each uncertainty is small and positive.
  const double rms = std::sqrt(d.a.squaredNorm() / d.a.size());
  EXPECT_NEAR(r.rmse / rms, 0.01, 0.002);
  ASSERT_EQ(r.sigma.size(), 4u);
  for (const auto& [k, s] : r.sigma) {
    EXPECT_GT(s, 0) << k;
    EXPECT_LT(s / param(r.params, k), 0.05) << k;
  }
}

TEST(Fit, FreeScaleReportsTheFourRatios) {
  Pair d = fit_data(0.0, 23);
  QuarterCarParams start = three_times_off();
  start.m_us *= 2;  // any scale: only the ratios are determined
  FitOptions o;
  o.free_scale = true;
  FitResult r = fit(d.u, d.a, 2667, start, o);
  auto want = ratios(example());
  ASSERT_EQ(r.ratios.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_NEAR(r.ratios[i].second / want[i].second, 1.0, 0.01) << want[i].first;
  EXPECT_TRUE(r.sigma.empty());
}

TEST(Fit, FixedKeysAreHeld) {
  Pair d = fit_data(0.0, 24);
  FitOptions o;
  o.fixed = {"m_us", "m_s"};
  QuarterCarParams start = three_times_off();
  start.m_s = example().m_s;
  FitResult r = fit(d.u, d.a, 2667, start, o);
  EXPECT_EQ(r.params.m_s, example().m_s);
  EXPECT_EQ(r.free, (std::vector<std::string>{"k_s", "c", "k_us"}));
  expect_within(r.params, 0.01);
}

// Data recorded through the IEPE chain (0.318 and 0.1 Hz): fit with the sensor in the model
// recovers the parameters as from sensor-free data; without it, the chain's low-frequency phase
// lead is fitted by wrong suspension parameters.
TEST(Fit, TheSensorInTheModelRemovesItsBias) {
  Pair d = fit_data(0.0, 25);
  const dsp::SensorResponse chain{.highpass = {1 / (2 * M_PI * 0.5), 0.1}};
  d.a = dsp::SensorFilter::run(chain, 2667, d.a);
  FitOptions with;
  with.sensor = chain;
  FitResult r = fit(d.u, d.a, 2667, three_times_off(), with);
  expect_within(r.params, 0.01);
  FitResult biased = fit(d.u, d.a, 2667, three_times_off());
  double worst = 0;
  for (const char* k : {"m_s", "k_s", "c", "k_us"})
    worst = std::max(worst, std::abs(param(biased.params, k) / param(example(), k) - 1));
  RecordProperty("bias_without_sensor", std::to_string(worst));
  EXPECT_GT(worst, 0.05);
  EXPECT_GT(biased.rmse, 10 * r.rmse);
}

}  // namespace
}  // namespace rtw::qcar
