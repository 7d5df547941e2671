// rtw-roughness --from-aba (roughness_from_aba): a sine of known amplitude through a known
// rational transfer lands in its band at its level; the interval covers a known band power at
// its confidence; the noise alone gives upper bounds; the chi-square quantile against its exact
// forms at one and two degrees of freedom.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"

namespace rtw::condition {
namespace {

constexpr double kRate = 2000, kSpeed = 5;

// A response of rate 2000 Hz and 1 Hz bins with the transfer `h(f)`, coherence 1, no shrinkage.
template <class F>
wiener::Response response(F h) {
  wiener::Response r;
  r.rate = kRate;
  r.welch.segment = 2000;
  r.segments = 100;
  r.regularisation.shrink = false;
  r.input_unit = "m", r.target_unit = "m/s^2";
  r.h.resize(1001), r.coherence = Eigen::VectorXd::Ones(1001), r.syy = Eigen::VectorXd::Ones(1001);
  for (Eigen::Index k = 0; k < 1001; ++k) r.h[k] = h(static_cast<double>(k));
  return r;
}

// A journey at constant speed from track position 0: its ABA `aba(i)`, position, speed.
template <class F>
Signal journey(double seconds, F aba) {
  const auto n = static_cast<Eigen::Index>(seconds * kRate);
  Signal s{Header::make(3, Domain::time, kRate), Frames(n, 3)};
  s.header.set_channels({"aba", "position", "speed"}, {"m/s^2", "m", "m/s"});
  for (Eigen::Index i = 0; i < n; ++i)
    s.frames(i, 0) = aba(i), s.frames(i, 1) = kSpeed * static_cast<double>(i) / kRate,
                s.frames(i, 2) = kSpeed;
  return s;
}

TEST(Chi2Quantile, ExactForms) {
  // Two degrees of freedom: an exponential of mean 2. One: the square of a standard normal
  // (its 95 % quantile 1.959963984540054^2). The median of a large nu: nu (1 - 2 / (9 nu))^3
  // to O(1 / nu) (Wilson-Hilferty).
  for (double p : {0.001, 0.05, 0.5, 0.95, 0.999})
    EXPECT_NEAR(chi2_quantile(p, 2), -2 * std::log(1 - p), 1e-9 * -2 * std::log(1 - p)) << p;
  EXPECT_NEAR(chi2_quantile(0.95, 1), std::pow(1.959963984540054, 2), 1e-9);
  EXPECT_NEAR(chi2_quantile(0.5, 4000), 4000 * std::pow(1 - 2.0 / 36000, 3), 1e-3);
}

TEST(RoughnessFromAba, SineThroughTheSecondDerivative) {
  // A 10 um sine of 8 cm wavelength at 5 m/s (62.5 Hz); the ABA its second time derivative,
  // the transfer (2 pi f)^2: 20 log10(10 / sqrt 2) = 16.99 dB in the 80 mm band.
  const double amplitude = 10e-6, f0 = kSpeed / 0.08, w0 = 2 * M_PI * f0;
  const Signal s = journey(24, [&](Eigen::Index i) {
    return -w0 * w0 * amplitude * std::sin(w0 * static_cast<double>(i) / kRate);
  });
  const auto t = transfer_from_response(
      response([](double f) { return std::complex<double>(std::pow(2 * M_PI * f, 2), 0); }),
      AbaNoise{.density = 0});
  FromAbaOptions o;
  o.noise.density = 1e-12;
  const auto sp = roughness_from_aba(s, "aba", t, TrackOptions{}, RoughnessOptions{}, o);
  ASSERT_EQ(sp.sections.size(), 5u);  // 0-100 m, 120 m travelled
  const auto bands = roughness_bands();
  for (const auto& sec : sp.sections)
    for (std::size_t b = 0; b < bands.size(); ++b) {
      const auto i = static_cast<Eigen::Index>(b);
      if (bands[b].centre == 0.08) {
        EXPECT_NEAR(sec.level[i], 16.99, 0.5) << sec.start;
        EXPECT_LT(sec.lo[i], sec.level[i]);
        EXPECT_GT(sec.hi[i], sec.level[i]);
      } else if (std::isfinite(sec.level[i])) {
        EXPECT_LT(sec.level[i], 16.99 - 20) << sec.start << " " << bands[b].centre;
      }
    }
}

TEST(RoughnessFromAba, IntervalCoversAKnownBandPower) {
  // White ABA of density S through a flat transfer g and white noise of density N: the
  // profile's density in time is (S - N) / g, its band power that times the band's width in
  // frequency at the speed (the bins counted as the estimator counts them: 0.5 Hz apart).
  const double S = 4e-4, N = 1e-4, g = 1e6;
  std::mt19937 rng(7);
  std::normal_distribution<double> white(0, std::sqrt(S * kRate / 2));
  const Signal s = journey(800, [&](Eigen::Index) { return white(rng); });
  const auto t = transfer_from_response(
      response([&](double) { return std::complex<double>(std::sqrt(g), 0); }),
      AbaNoise{.density = 0});
  FromAbaOptions o;
  o.noise.density = N;
  const auto sp = roughness_from_aba(s, "aba", t, TrackOptions{}, RoughnessOptions{}, o);
  ASSERT_GT(sp.sections.size(), 150u);
  const auto bands = roughness_bands();
  const double df = kRate / (10 / kSpeed * kRate);  // 2 s windows
  int cells = 0, covered = 0, numbers = 0;
  double error = 0;
  for (std::size_t b = 0; b < bands.size(); ++b) {
    int bins = 0;
    for (int k = 1; k * df < 1000; ++k) {
      const double wavelength = kSpeed / (k * df);
      bins += wavelength <= bands[b].longest && wavelength > bands[b].shortest;
    }
    if (bins < 4) continue;
    const double truth = 10 * std::log10((S - N) / g * bins * df / 1e-12);
    for (const auto& sec : sp.sections) {
      const auto i = static_cast<Eigen::Index>(b);
      ++cells;
      if (std::isnan(sec.level[i])) {  // an upper bound: it holds the truth or not
        covered += truth <= sec.hi[i];
        continue;
      }
      ++numbers;
      covered += truth >= sec.lo[i] && truth <= sec.hi[i];
      error += sec.level[i] - truth;
    }
  }
  ASSERT_GT(cells, 1000);
  const double coverage = static_cast<double>(covered) / cells;
  EXPECT_GT(coverage, 0.85);
  EXPECT_LT(coverage, 0.95);
  EXPECT_GT(numbers, 0.95 * cells);           // the signal is 5 dB above the noise
  EXPECT_LT(std::abs(error / numbers), 0.3);  // dB
}

TEST(RoughnessFromAba, NoiseAloneGivesUpperBounds) {
  const double N = 1e-4;
  std::mt19937 rng(9);
  std::normal_distribution<double> white(0, std::sqrt(N * kRate / 2));
  const Signal s = journey(100, [&](Eigen::Index) { return white(rng); });
  const auto t = transfer_from_response(
      response([](double) { return std::complex<double>(1e3, 0); }), AbaNoise{.density = 0});
  FromAbaOptions o;
  o.noise.density = N;
  const auto sp = roughness_from_aba(s, "aba", t, TrackOptions{}, RoughnessOptions{}, o);
  int cells = 0, bounds = 0;
  for (const auto& sec : sp.sections)
    for (Eigen::Index i = 0; i < sec.hi.size(); ++i)
      if (std::isfinite(sec.hi[i])) {
        ++cells;
        if (std::isnan(sec.level[i])) {
          ++bounds;
          EXPECT_TRUE(std::isnan(sec.lo[i]));
        }
      }
  ASSERT_GT(cells, 200);
  EXPECT_GT(static_cast<double>(bounds) / cells, 0.9);
  // The CSV carries the interval columns.
  EXPECT_EQ(roughness_csv(sp).substr(0, 40), "wavelength,limit,s0,s0_lo,s0_hi,s20,s20_");
}

TEST(RoughnessFromAba, BadInput) {
  const auto t = transfer_from_response(response([](double) { return std::complex<double>(1, 0); }),
                                        AbaNoise{});
  Signal s = journey(10, [](Eigen::Index) { return 0.0; });
  EXPECT_THROW(roughness_from_aba(s, "position", t, {}, {}, {}), DataError);  // not an ABA
  Signal nospeed{Header::make(2, Domain::time, kRate), Frames(s.frames.leftCols(2))};
  nospeed.header.set_channels({"aba", "position"}, {"m/s^2", "m"});
  EXPECT_THROW(roughness_from_aba(nospeed, "aba", t, {}, {}, {}), DataError);
  auto backward = response([](double) { return std::complex<double>(1, 0); });
  backward.input_unit = "m/s^2", backward.target_unit = "m";
  EXPECT_THROW(transfer_from_response(backward, AbaNoise{}), DataError);
  FromAbaOptions bad;
  bad.window = 0;
  EXPECT_THROW(roughness_from_aba(s, "aba", t, {}, {}, bad), UsageError);
}

}  // namespace
}  // namespace rtw::condition
