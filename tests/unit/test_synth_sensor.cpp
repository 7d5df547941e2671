// Tests of rtw-synth's IEPE accelerometer against exact formulas: the first-order high-pass's
// gain and phase against H(s) = s / (s + wc), the noise PSD of long noise-only runs (Welch, the
// estimator rtw-wiener checks against SciPy) against S(f) = S_w + S_s f_c / f, the 1/f slope,
// the datasheet arithmetic, clipping and determinism with the seed.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <vector>

#include "rtw/synth/sensor.hpp"
#include "rtw/synth/synth.hpp"
#include "rtw/wiener/wiener.hpp"

namespace rtw::synth {
namespace {

constexpr double kPi = std::numbers::pi;

// Amplitude and phase (rad) of y relative to a unit sine at f, by least squares on
// sin/cos over the samples from `from` on (whole periods not needed: the fit is exact for a
// steady sine).
std::pair<double, double> gain_phase(const Eigen::VectorXd& y, double f, double rate,
                                     Eigen::Index from) {
  const Eigen::Index m = y.size() - from;
  Eigen::MatrixXd a(m, 2);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double t = static_cast<double>(i + from) / rate;
    a(i, 0) = std::sin(2 * kPi * f * t), a(i, 1) = std::cos(2 * kPi * f * t);
  }
  const Eigen::Vector2d c = a.colPivHouseholderQr().solve(y.tail(m));
  return {std::hypot(c[0], c[1]), std::atan2(c[1], c[0])};
}

// The analytic first-order high-pass: |H| = f / sqrt(f^2 + fc^2), phase lead atan(fc / f).
TEST(SensorHighPass, GainAndPhaseAreTheFirstOrderResponse) {
  const double rate = 2000, fc = 1 / (2 * kPi * 0.5);  // the sensor's 0.5 s time constant
  for (double f : {0.05, 0.1, 0.3183, 1.0, 3.0, 30.0, 100.0}) {
    // At least 20 time constants of settling and 10 periods of fit.
    const double settle = 20 * 0.5, fit = std::max(10 / f, 5.0);
    const auto n = static_cast<Eigen::Index>((settle + fit) * rate);
    Eigen::VectorXd x(n);
    for (Eigen::Index i = 0; i < n; ++i)
      x[i] = std::sin(2 * kPi * f * static_cast<double>(i) / rate);
    const auto [g, p] = gain_phase(highpass_first_order(x, fc, rate), f, rate,
                                   static_cast<Eigen::Index>(settle * rate));
    EXPECT_NEAR(g, f / std::hypot(f, fc), 2e-4) << f << " Hz";
    EXPECT_NEAR(p * 180 / kPi, std::atan(fc / f) * 180 / kPi, 0.02) << f << " Hz";
  }
}

TEST(SensorHighPass, StartsSettledAndRemovesAConstant) {
  const Eigen::VectorXd c = Eigen::VectorXd::Constant(1000, 3.5);
  EXPECT_LT(highpass_first_order(c, 0.3, 1000).cwiseAbs().maxCoeff(), 1e-12);
}

// Mean of the one-sided Welch PSD and of the model over [lo, hi), in dB of their ratio.
double band_error_db(const Eigen::VectorXd& psd, double df, double lo, double hi,
                     const std::function<double(double)>& model) {
  double m = 0, s = 0;
  int k = 0;
  for (Eigen::Index b = 1; b < psd.size(); ++b) {
    const double f = static_cast<double>(b) * df;
    if (f < lo || f >= hi) continue;
    m += psd[b], s += model(f), ++k;
  }
  EXPECT_GT(k, 0);
  return 10 * std::log10(m / s);
}

Eigen::VectorXd welch_psd(const Eigen::VectorXd& x, double rate, int segment) {
  wiener::CrossSpectra cs({segment, segment / 2}, rate);
  cs.add(x, x);
  return cs.sxx();
}

double coupling_gain2(double f, double fc) {
  return f * f / (f * f + fc * fc);
}

// A 17-minute noise-only run of a sensor whose 1/f noise dominates (corner 100 Hz, no acquisition
// noise): the Welch PSD follows S_s (1 + f_c / f |HP(f)|^2) within 0.5 dB in every octave from 0.5
// Hz to 256 Hz (the cascade ends at a quarter of the rate, 500 Hz here), and the 1/f part has a
// slope of -1 in power (log-log fit from 0.5 to 20 Hz).
TEST(SensorNoise, FlickerPsdHasSlopeMinusOneAndTheWhiteLevelAbove) {
  IepeSensor s;
  s.flicker_corner = 100;
  s.daq_noise_density = 0;
  const double rate = 2000;
  const int segment = 1 << 14;
  const Eigen::Index n = Eigen::Index{1} << 21;  // 17 min at 2 kHz: 255 Welch segments
  Rng rw(11, 1), rf(11, 2);
  const Eigen::VectorXd noise = iepe_record(s, Eigen::VectorXd::Zero(n), rate, rw, rf);
  const Eigen::VectorXd psd = welch_psd(noise, rate, segment);
  const double df = rate / segment;
  auto model = [&](double f) {
    return s.sensor_white() + s.flicker_level() / f * coupling_gain2(f, s.daq_coupling);
  };
  for (double lo = 0.5; 2 * lo <= s.flicker_top(rate); lo *= 2) {
    const double e = band_error_db(psd, df, lo, 2 * lo, model);
    EXPECT_NEAR(e, 0, 0.5) << lo << " Hz octave";
    std::printf("flicker-dominated noise, octave from %g Hz: %+.3f dB\n", lo, e);
  }
  // Slope: the white part subtracted, log-log least squares over 0.5-20 Hz (where the coupling's
  // gain is above 0.96 and is divided out).
  std::vector<double> lx, ly;
  for (Eigen::Index b = 1; b < psd.size(); ++b) {
    const double f = static_cast<double>(b) * df;
    if (f < 0.5 || f > 20) continue;
    lx.push_back(std::log10(f));
    ly.push_back(std::log10((psd[b] - s.sensor_white()) / coupling_gain2(f, s.daq_coupling)));
  }
  const Eigen::Map<Eigen::VectorXd> X(lx.data(), static_cast<Eigen::Index>(lx.size())),
      Y(ly.data(), static_cast<Eigen::Index>(ly.size()));
  const double mx = X.mean(), my = Y.mean();
  const double slope =
      ((X.array() - mx) * (Y.array() - my)).sum() / (X.array() - mx).square().sum();
  EXPECT_NEAR(slope, -1, 0.05);
  std::printf("1/f slope 0.5-20 Hz: %.4f\n", slope);
}

// The defaults at the study's rate: the recorded noise of a zero signal follows the model
// S_w + S_s f_c / f |HP_coupling|^2 in every octave from 2 Hz to 8 kHz within 0.5 dB, its white
// level (4-8 kHz) within 0.2 dB, and that level is the datasheets' (acquisition 255 ug/sqrt(Hz)
// at 10 mV/g).
TEST(SensorNoise, DefaultNoiseFollowsTheDatasheetModel) {
  const IepeSensor s;
  const double rate = 20625;
  const int segment = 1 << 14;
  const Eigen::Index n = Eigen::Index{1} << 21;  // 102 s at 20 625 Hz: 255 Welch segments
  Rng rw(3, 1), rf(3, 2);
  const Eigen::VectorXd noise = iepe_record(s, Eigen::VectorXd::Zero(n), rate, rw, rf);
  const Eigen::VectorXd psd = welch_psd(noise, rate, segment);
  auto model = [&](double f) {
    return s.sensor_white() + s.daq_white() +
           s.flicker_level() / f * coupling_gain2(f, s.daq_coupling);
  };
  for (double lo = 2; lo < 8000; lo *= 2) {  // 1.26 Hz bins: two or more per octave
    const double e = band_error_db(psd, rate / segment, lo, 2 * lo, model);
    EXPECT_NEAR(e, 0, 0.5) << lo << " Hz";
    std::printf("default noise, octave from %g Hz: %+.3f dB\n", lo, e);
  }
  const double white = s.sensor_white() + s.daq_white();
  EXPECT_NEAR(band_error_db(psd, rate / segment, 4000, 8000, [&](double) { return white; }), 0,
              0.2);
  const double g = kStandardGravity;
  EXPECT_NEAR(std::sqrt(s.daq_white()) / g * 1e6, 255, 1e-9);  // 2.55 uV/rtHz / 10 mV/g
  // The sensor's own noise integrates to the datasheet's 0.0014 g rms over 1-10 kHz.
  const double band = s.sensor_white() * (9999 + s.flicker_corner * std::log(1e4));
  EXPECT_NEAR(std::sqrt(band) / g, 0.0014, 1e-12);
  EXPECT_NEAR(s.sensor_highpass(), 0.16 / 0.5, 0.002);  // Dytran: f(-3 dB) = 0.16 / RC
}

// The discrete cascade realises flicker_level / f: its exact squared gain (evaluated on the unit
// circle) is within 0.3 dB of the model from a decade above its lowest pole to a decade below
// its top.
TEST(SensorNoise, CascadeIsOneOverF) {
  const IepeSensor s;
  const double rate = 20625;
  for (double f = 0.1; f <= 55; f *= 1.1)
    EXPECT_NEAR(10 * std::log10(flicker_cascade_psd(s, f, rate) / (s.flicker_level() / f)), 0, 0.3)
        << f << " Hz";
}

TEST(SensorNoise, DeterministicWithTheSeed) {
  const IepeSensor s;
  Rng a(7, 20, 3), b(7, 20, 3), c(8, 20, 3);
  const Eigen::VectorXd x = flicker_noise(s, 5000, 2000, a), y = flicker_noise(s, 5000, 2000, b),
                        z = flicker_noise(s, 5000, 2000, c);
  EXPECT_EQ(x, y);
  EXPECT_GT((x - z).cwiseAbs().maxCoeff(), 0);
}

// The signal path of the chain: both first-order high-passes in series (noise switched off),
// and the clipping at the range.
TEST(SensorChain, SignalThroughBothHighPassesAndClipped) {
  IepeSensor s;
  s.broadband_noise = 0;
  s.daq_noise_density = 0;
  const double rate = 2000, f = 1;
  const auto n = static_cast<Eigen::Index>(60 * rate);
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = std::sin(2 * kPi * f * static_cast<double>(i) / rate);
  Rng rw(1, 1), rf(1, 2);
  const auto [g, p] = gain_phase(iepe_record(s, x, rate, rw, rf), f, rate, n / 2);
  const double f1 = s.sensor_highpass(), f2 = s.daq_coupling;
  EXPECT_NEAR(g, f / std::hypot(f, f1) * f / std::hypot(f, f2), 2e-4);
  EXPECT_NEAR(p, std::atan(f1 / f) + std::atan(f2 / f), 3e-4);
  // 600 g for a moment: the output stops at 500 g.
  Eigen::VectorXd big = Eigen::VectorXd::Zero(1000);
  big.segment(500, 5).setConstant(600 * kStandardGravity);
  Rng rw2(1, 1), rf2(1, 2);
  const Eigen::VectorXd y = iepe_record(s, big, rate, rw2, rf2);
  EXPECT_DOUBLE_EQ(y.maxCoeff(), 500 * kStandardGravity);
}

// The response a data set records in sensor.txt (simulated_sensor) is the one its recorder
// applies: measured gain and phase of the IEPE chain equal H(f) of the file's corners.
TEST(SensorChain, RecordedResponseIsTheSimulatedChain) {
  SynthOptions o;
  const dsp::SensorResponse h = simulated_sensor(o);
  ASSERT_EQ(h.highpass.size(), 2u);
  EXPECT_EQ(h.gain, 1);
  IepeSensor s = o.iepe;
  s.broadband_noise = 0;
  s.daq_noise_density = 0;
  const double rate = 2000;
  for (double f : {0.2, 1.0, 2.0}) {
    const auto n = static_cast<Eigen::Index>(std::max(60.0, 20 / f) * rate);
    Eigen::VectorXd x(n);
    for (Eigen::Index i = 0; i < n; ++i)
      x[i] = std::sin(2 * kPi * f * static_cast<double>(i) / rate);
    Rng rw(1, 1), rf(1, 2);
    const auto [g, p] = gain_phase(iepe_record(s, x, rate, rw, rf), f, rate, n / 2);
    EXPECT_NEAR(g, std::abs(h.at(f)), 3e-4) << f;
    EXPECT_NEAR(p, std::arg(h.at(f)), 3e-4) << f;
  }
  o.sensor = SensorModel::ideal;
  EXPECT_TRUE(simulated_sensor(o).ideal());
  o.sensor = SensorModel::iepe;
  o.ideal = true;
  EXPECT_TRUE(simulated_sensor(o).ideal());
}

}  // namespace
}  // namespace rtw::synth
