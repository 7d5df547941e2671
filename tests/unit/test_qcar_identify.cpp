// Output-only identification (rtw/qcar/identify.hpp): the periodogram's scaling against white
// noise and an AR(1) of known spectra, the model's spectrum against a direct solve, and the fit
// recovering known parameters of data simulated from the prior.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "rtw/dsp/fft.hpp"
#include "rtw/qcar/identify.hpp"

namespace rtw::qcar {
namespace {

constexpr double kPi = std::numbers::pi;

// The mean periodogram over consecutive windows of n samples.
Eigen::VectorXd mean_periodogram(const Eigen::VectorXd& x, Eigen::Index n, double rate) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(n / 2 + 1);
  const Eigen::Index windows = x.size() / n;
  for (Eigen::Index w = 0; w < windows; ++w) sum += periodogram(x.segment(w * n, n), rate);
  return sum / static_cast<double>(windows);
}

TEST(Periodogram, WhiteNoiseGivesItsOneSidedDensity) {
  const double rate = 1000, density = 3e-3;  // (unit)^2/Hz, one-sided
  std::mt19937 gen(7);
  // Variance = density * rate / 2 for a one-sided density over 0..rate/2.
  std::normal_distribution<double> g(0, std::sqrt(density * rate / 2));
  Eigen::VectorXd x(1 << 20);
  for (auto& v : x) v = g(gen);
  const Eigen::VectorXd I = mean_periodogram(x, 4096, rate);
  // 256 windows x 2046 bins: the mean over the interior bins to ~0.1 %.
  const double mean = I.segment(2, I.size() - 4).mean();
  EXPECT_NEAR(mean / density, 1, 0.01);
  // And bin by bin (256 windows: each bin's mean to ~6 %), in groups of 32 bins: ~1 %.
  for (Eigen::Index k = 2; k + 32 < I.size(); k += 32)
    EXPECT_NEAR(I.segment(k, 32).mean() / density, 1, 0.05) << "bin " << k;
}

TEST(Periodogram, Ar1GivesItsAnalyticSpectrum) {
  const double rate = 200, phi = 0.9, s2 = 0.5;
  std::mt19937 gen(11);
  std::normal_distribution<double> g(0, std::sqrt(s2));
  Eigen::VectorXd x(1 << 20);
  double prev = 0;
  for (auto& v : x) v = prev = phi * prev + g(gen);
  const Eigen::Index n = 1024;
  const Eigen::VectorXd I = mean_periodogram(x, n, rate);
  // S(f) = 2 s2 / (rate |1 - phi exp(-j 2 pi f / rate)|^2), one-sided.
  for (Eigen::Index k = 4; k + 16 < n / 2; k += 16) {
    double got = 0, want = 0;
    for (Eigen::Index i = k; i < k + 16; ++i) {
      const std::complex<double> z = std::polar(1.0, -2 * kPi * i / static_cast<double>(n));
      got += I[i];
      want += 2 * s2 / (rate * std::norm(1.0 - phi * z));
    }
    EXPECT_NEAR(got / want, 1, 0.04) << "bin " << k;
  }
}

TEST(Identify, AbaDensityIsTheChainOnThePrior) {
  const QuarterCarParams p = example();
  ProfilePrior prior;
  dsp::SensorResponse sensor;
  sensor.highpass = {0.5, 0.1};
  sensor.gain = 1.2;
  const StateSpace s = state_space(p);
  for (double f : {1.5, 3.0, 20.0, 58.0, 400.0}) {
    const std::complex<double> jw(0, 2 * kPi * f);
    const Eigen::Matrix4cd M = jw * Eigen::Matrix4cd::Identity() - s.A.cast<std::complex<double>>();
    const std::complex<double> h =
        (s.C.cast<std::complex<double>>() * M.inverse() * s.B.cast<std::complex<double>>())(0) +
        s.D;
    std::complex<double> hs = 1.2;
    for (double fk : {0.5, 0.1}) hs *= jw / (jw + 2 * kPi * fk);
    const double r4 = std::pow(f / prior.band_low, 4), hp = r4 * r4 / ((1 + r4) * (1 + r4));
    const double lp = 1 / std::pow(1 + std::pow(f / 800, 4), 2);
    const double want = lp * (std::norm(h * hs) * prior_density(prior, f, 7) + 2e-5 * hp);
    EXPECT_NEAR(aba_density(p, prior, sensor, 2e-5, f, 7, 800) / want, 1, 1e-9) << f << " Hz";
  }
}

TEST(Identify, SupportDensityIsTheSmoothersResonators) {
  SupportModel l;
  l.level = 0.3, l.harmonics = 3;
  const double v = 6;  // m/s: lines at 10, 20, 30 Hz
  // Each harmonic integrates to level^2 (the resonator's rate has variance q / (4 zeta w_h)):
  // trapezoids on 1 mHz up to 2 kHz, the tails beyond falling as 1 / f^2.
  double sum = 0, peak = 0, at_peak = 0;
  for (double f = 0.0005; f < 2000; f += 0.001) {
    const double d = support_density(l, f, v);
    sum += d * 0.001;
    if (f > 5 && f < 15 && d > peak) peak = d, at_peak = f;
  }
  EXPECT_NEAR(sum / (3 * l.level * l.level), 1, 2e-3);
  EXPECT_NEAR(at_peak, v / l.spacing, 0.01);
  // The peak of one resonator's rate: 2 q / (2 zeta w_h)^2 = 2 level^2 / (zeta w_h).
  EXPECT_NEAR(peak / (2 * l.level * l.level / (l.damping * 2 * kPi * 10)), 1, 0.01);
  EXPECT_EQ(support_density(SupportModel{}, 10, v), 0);  // level 0: no lines
  // In the ABA's density it adds where the noise adds: after the chain, through LP and HP.
  const QuarterCarParams p = example();
  const ProfilePrior prior;
  const dsp::SensorResponse sensor;
  for (double f : {1.5, 10.0, 21.0}) {
    const double hp = std::pow(std::pow(f, 4) / (1 + std::pow(f, 4)), 2);
    const double lp = 1 / std::pow(1 + std::pow(f / 800, 4), 2);
    EXPECT_NEAR(aba_density(p, prior, sensor, 2e-5, f, v, 800, l) -
                    aba_density(p, prior, sensor, 2e-5, f, v, 800),
                lp * hp * support_density(l, f, v), 1e-12 * support_density(l, f, v))
        << f << " Hz";
  }
}

// A profile of the prior's one-sided density at constant speed: random complex Gaussian bins of
// the density's variance (E|X_k|^2 = S(f_k) rate n / 2) and an inverse FFT.
Eigen::VectorXd prior_profile(const ProfilePrior& prior, double speed, Eigen::Index n, double rate,
                              std::mt19937& gen) {
  std::normal_distribution<double> g(0, 1);
  Eigen::VectorXcd X = Eigen::VectorXcd::Zero(n / 2 + 1);
  for (Eigen::Index k = 1; k < n / 2; ++k) {
    const double f = k * rate / static_cast<double>(n);
    const double a = std::sqrt(prior_density(prior, f, speed) * rate * n / 4);
    X[k] = {a * g(gen), a * g(gen)};
  }
  return dsp::irfft(X, n);
}

// The recorded ABA of `truth` on a profile drawn from `prior` at constant speed: the quarter car,
// white noise of density `noise`, the support's lines of `support` (drawn as prior_profile draws),
// the IEPE sensor's high-passes and the pre-processing's zero-phase 1 Hz high-pass.
Eigen::VectorXd simulated_aba(const QuarterCarParams& truth, ProfilePrior prior, double speed,
                              Eigen::Index n, double rate, double noise,
                              const SupportModel& support, std::mt19937& gen,
                              const dsp::SensorResponse& sensor) {
  prior.band_low = 0;  // the raw profile; the band-pass is applied to the ABA below
  const Eigen::VectorXd u = prior_profile(prior, speed, n, rate, gen);
  IntegratorOptions io;
  io.method = Method::exact;
  Eigen::VectorXd y = simulate(truth, u, rate, io).aba;
  std::normal_distribution<double> g(0, std::sqrt(noise * rate / 2));
  for (auto& v : y) v += g(gen);
  // The sensor's analog high-passes, by their response on the record's spectrum.
  Eigen::VectorXcd Y = dsp::rfft(y);
  for (Eigen::Index k = 0; k < Y.size(); ++k) Y[k] *= sensor.at(k * rate / static_cast<double>(n));
  y = dsp::irfft(Y, n);
  if (support.level > 0) {  // the lines are recorded after the sensor (rtw-prior(5))
    std::normal_distribution<double> z(0, 1);
    Eigen::VectorXcd L = Eigen::VectorXcd::Zero(n / 2 + 1);
    for (Eigen::Index k = 1; k < n / 2; ++k) {
      const double a =
          std::sqrt(support_density(support, k * rate / static_cast<double>(n), speed) * rate *
                    static_cast<double>(n) / 4);
      L[k] = {a * z(gen), a * z(gen)};
    }
    y += dsp::irfft(L, n);
  }
  // The pre-processing's zero-phase 1 Hz high-pass, which the prior's band_low models.
  return highpass_zero_phase(y, rate, 1.0);
}

TEST(Identify, OutputOnlyFitRecoversSimulatedParameters) {
  const double rate = 2667, speed = 7, noise = 2e-5;  // (m/s^2)^2/Hz
  const Eigen::Index n = 90 * 2667;
  const QuarterCarParams truth = example();
  const ProfilePrior prior;  // German low disturbance, a_v 4.032e-7
  std::mt19937 gen(3);
  dsp::SensorResponse sensor;
  sensor.highpass = {0.31831, 0.1};
  const Eigen::VectorXd y = simulated_aba(truth, prior, speed, n, rate, noise, {}, gen, sensor);
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(n, speed);

  QuarterCarParams start = truth;
  start.m_s *= 1.6, start.k_s *= 0.6, start.c *= 1.8, start.k_us *= 0.5;
  ProfilePrior start_prior;  // band_low 1 Hz, as the pre-processing
  start_prior.a_v *= 3;
  OutputOnlyOptions o;
  o.global_evals = 1000;
  const OutputOnlyResult r = fit_output_only(y, v, rate, start, start_prior, sensor, o);
  std::cerr << r.report();
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  EXPECT_GE(r.windows, 40);
  // The tolerances: over six draws of 90 s (seeds 1-6) the largest errors were k_us/m_us 3.7 %,
  // c/m_us 4 %, a_v 8 %, S_n 0.9 %; k_s/m_s was off by -98 % to +47 % and c/m_s by -92 % to
  // -1 %: the suspension's mode (3 Hz) changes the ABA's spectrum by about k_s / k_us = 1.5 %,
  // which 90 s of a random spectrum cannot resolve (360 s did not either). What the spectrum
  // determines is the impedance the suspension puts on the wheel: c (and k_s weakly) over m_us.
  const double c_m_us = truth.c / truth.m_us, k_us_m_us = truth.k_us / truth.m_us;
  EXPECT_EQ(r.ratios[2].first, "k_us/m_us");
  EXPECT_EQ(r.ratios[4].first, "c/m_us");
  EXPECT_NEAR(r.ratios[2].second / k_us_m_us, 1, 0.06) << "k_us/m_us";
  EXPECT_NEAR(r.ratios[4].second / c_m_us, 1, 0.08) << "c/m_us";
  // k_s/m_s: only its order of magnitude.
  EXPECT_NEAR(std::log10(r.ratios[0].second / (truth.k_s / truth.m_s)), 0, 1) << "k_s/m_s";
  EXPECT_NEAR(r.prior.a_v / prior.a_v, 1, 0.15) << "a_v";
  EXPECT_NEAR(r.noise / noise, 1, 0.03) << "S_n";
  // The +- are the inverse Hessian's: finite and positive.
  for (const auto& [k, s] : r.sigma) EXPECT_TRUE(s > 0 && std::isfinite(s)) << k;
}

TEST(Identify, OutputOnlyFitRecoversTheSupportsLines) {
  // Sleeper passing at 7 m/s and 0.6 m: lines at 11.7 and 23.3 Hz, 0.05 m/s^2 rms each, in the
  // band where the profile's ABA is ~0.1 m/s^2 rms; the likelihood over 2-60 Hz (the study's).
  const double rate = 2667, speed = 7, noise = 2e-5;
  const Eigen::Index n = 90 * 2667;
  const QuarterCarParams truth = example();
  const ProfilePrior prior;
  SupportModel support;
  support.level = 0.05;
  std::mt19937 gen(5);
  const dsp::SensorResponse sensor;
  const Eigen::VectorXd y =
      simulated_aba(truth, prior, speed, n, rate, noise, support, gen, sensor);
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(n, speed);
  OutputOnlyOptions o;
  o.global_evals = 300;
  o.whittle.f_hi = 60;
  o.fit_support = true;  // from 0.1 m/s^2
  o.fixed = {"m_us", "m_s", "k_s"};
  QuarterCarParams start = truth;
  start.k_us *= 0.7;
  ProfilePrior start_prior;
  start_prior.a_v *= 3;
  const OutputOnlyResult r = fit_output_only(y, v, rate, start, start_prior, sensor, o);
  std::cerr << r.report();
  ASSERT_EQ(r.free.back(), "support_level");
  // 43 windows of 4 s, each line about two bins wide. Over six draws (seeds 1-6) the largest
  // errors were support_level 7.4 %, a_v 4.3 %, k_us 0.6 %.
  EXPECT_NEAR(r.support.level / support.level, 1, 0.12) << "support_level";
  EXPECT_NEAR(r.prior.a_v / prior.a_v, 1, 0.08) << "a_v";
  EXPECT_NEAR(r.params.k_us / truth.k_us, 1, 0.02) << "k_us";
  EXPECT_EQ(r.support.spacing, support.spacing);
  // S_n is not determined below 60 Hz, where the profile's ABA lies far above it (the fit ends
  // orders of magnitude off, the Hessian singular): why the study writes the sensor's noise
  // density into the smoother's prior (--datasheet-noise) rather than the fitted one.
}

}  // namespace
}  // namespace rtw::qcar
