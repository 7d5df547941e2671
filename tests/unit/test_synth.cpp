// Tests of rtw-synth's world: spectra against their formulas, defects, the vehicle-track model
// against an exact solution of the paper's quarter car (eq. 3-6), journeys and the split.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <set>
#include <unsupported/Eigen/FFT>
#include <unsupported/Eigen/MatrixFunctions>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "rtw/stream/stream.hpp"
#include "rtw/synth/synth.hpp"
#include "synth_test_util.hpp"

namespace rtw::synth {
namespace {

using test::db;
using test::welch;

constexpr double kPi = std::numbers::pi;

TEST(Spectrum, GermanFormulaAndClasses) {
  const GermanSpectrum s = GermanSpectrum::of(TrackClass::low);
  const double w = 1.0;
  EXPECT_NEAR(s(w), 4.032e-7 * 0.8246 * 0.8246 / ((1 + 0.0206 * 0.0206) * (1 + 0.8246 * 0.8246)),
              1e-20);
  EXPECT_DOUBLE_EQ(GermanSpectrum::of(TrackClass::high).a_v, 1.080e-6);
  // ISO 3095:2013 rail roughness limit, third-octave bands 40 cm .. 3.15 mm, dB re 1 um.
  const std::vector<double> lambda_cm = {40,  31.5, 25,   20,   16,  12.5, 10,  8,
                                         6.3, 5,    4,    3.15, 2.5, 2,    1.6, 1.25,
                                         1,   0.8,  0.63, 0.5,  0.4, 0.315};
  const std::vector<double> level = {17.1, 15.0, 13.0, 11.0, 9.0,   7.0,  4.9,  2.9,
                                     0.9,  -1.1, -3.2, -5.0, -5.6,  -6.2, -6.8, -7.4,
                                     -8.0, -8.6, -9.2, -9.8, -10.4, -11.0};
  ASSERT_EQ(iso3095_levels().size(), level.size());
  ASSERT_EQ(iso3095_wavelengths().size(), lambda_cm.size());
  for (std::size_t b = 0; b < level.size(); ++b) {
    EXPECT_DOUBLE_EQ(iso3095_levels()[b], level[b]);
    EXPECT_NEAR(iso3095_wavelengths()[b], lambda_cm[b] / 100, 1e-12);
  }
}

// The generated irregularity's Welch PSD, averaged over octave bands, is within 2 dB of the
// requested one-sided S(W); the left-right coherence follows exp(-(W/w0)^2).
TEST(Irregularity, WelchPsdWithin2dBAndCoherence) {
  for (TrackClass c : {TrackClass::low, TrackClass::high}) {
    Grid g{0, 0.05, 1 << 15};  // 1638 m
    Rng rng(7, 1);
    const GermanSpectrum s = GermanSpectrum::of(c);
    auto z = irregularity(g, s, 0.5, 800, 3.0, rng);
    const int seg = 4096;  // 204.8 m
    auto gl = welch(z.left, z.left, g.dx, seg), gr = welch(z.right, z.right, g.dx, seg),
         glr = welch(z.left, z.right, g.dx, seg);
    const double df = 1 / (seg * g.dx);
    int bands = 0;
    for (double lambda_hi = 64; lambda_hi >= 1.0; lambda_hi /= 2) {  // octaves 64 m .. 0.5 m
      double est_l = 0, est_r = 0, want = 0, sxy = 0;
      int m = 0;
      for (int k = 1; k <= seg / 2; ++k) {
        const double f = k * df;
        if (f < 1 / lambda_hi || f >= 2 / lambda_hi) continue;
        // G(f) in m^2/(1/m) = 2 pi S(W) in m^2/(rad/m).
        est_l += gl[k].real() / (2 * kPi), est_r += gr[k].real() / (2 * kPi);
        want += s(2 * kPi * f);
        ++m;
      }
      ASSERT_GT(m, 0);
      EXPECT_NEAR(db(est_l / want), 0, 2.0) << "left, octave below " << lambda_hi << " m";
      EXPECT_NEAR(db(est_r / want), 0, 2.0) << "right, octave below " << lambda_hi << " m";
      ++bands;
      (void)sxy;
    }
    EXPECT_EQ(bands, 7);
    // Coherence at three wavelengths, averaged over a few bins around each.
    for (double lambda : {20.0, 3.0, 1.0}) {
      const int k0 = static_cast<int>(std::lround(1 / (lambda * df)));
      std::complex<double> xy = 0;
      double xx = 0, yy = 0;
      for (int k = k0 - 3; k <= k0 + 3; ++k) xy += glr[k], xx += gl[k].real(), yy += gr[k].real();
      const double coh = std::norm(xy) / (xx * yy);
      const double w = 2 * kPi / lambda, w0 = 2 * kPi / 3.0;
      EXPECT_NEAR(coh, std::exp(-(w / w0) * (w / w0)), 0.15) << "coherence at " << lambda << " m";
    }
  }
}

// Independent of any PSD estimate: over one full period the mean square of the synthesis equals
// the integral of S(W) over the band, in closed form
// A W_c^2 / (W_c^2 - W_r^2) [atan(W / W_r) / W_r - atan(W / W_c) / W_c].
TEST(Irregularity, VarianceIsTheIntegralOfS) {
  const GermanSpectrum s = GermanSpectrum::of(TrackClass::high);
  auto primitive = [&](double w) {
    return s.a_v * s.w_c * s.w_c / (s.w_c * s.w_c - s.w_r * s.w_r) *
           (std::atan(w / s.w_r) / s.w_r - std::atan(w / s.w_c) / s.w_c);
  };
  const double lambda_min = 0.5, lambda_max = 100;
  Grid g{0, 0.01, 1 << 17};  // exactly one FFT period P = 1310.72 m
  // Harmonic k (W_k = k dW, dW = 2 pi / P) carries S over [W_k - dW/2, W_k + dW/2].
  const double period = g.dx * g.n, dw = 2 * kPi / period;
  const double k_lo = std::ceil(period / lambda_max), k_hi = std::floor(period / lambda_min);
  const double want = primitive((k_hi + 0.5) * dw) - primitive((k_lo - 0.5) * dw);
  Rng rng(2, 1);
  auto z = irregularity(g, s, lambda_min, lambda_max, 3.0, rng);
  EXPECT_NEAR(z.left.squaredNorm() / g.n / want, 1.0, 0.005);
  EXPECT_NEAR(z.right.squaredNorm() / g.n / want, 1.0, 0.005);
  EXPECT_NEAR(z.left.mean(), 0.0, 1e-12);
}

TEST(Roughness, VarianceIsTheSumOfTheBandPowers) {
  Grid g{0, 5e-4, 1 << 18};
  Rng rng(4, 2);
  const double offset = -3;
  Eigen::VectorXd z = roughness(g, offset, rng);
  double want = 0;
  for (double l : {17.1, 15.0, 13.0, 11.0, 9.0,  7.0,  4.9,  2.9,  0.9,  -1.1,  -3.2,
                   -5.0, -5.6, -6.2, -6.8, -7.4, -8.0, -8.6, -9.2, -9.8, -10.4, -11.0})
    want += 1e-12 * std::pow(10.0, (l + offset) / 10);
  EXPECT_NEAR(z.squaredNorm() / g.n / want, 1.0, 1e-6);
}

// Third-octave levels of the roughness from a Welch PSD integrated over each band are within
// 2 dB of ISO 3095 plus the requested offset.
TEST(Roughness, ThirdOctaveLevelsWithin2dB) {
  for (double offset : {0.0, 6.0}) {
    Grid g{0, 5e-4, 1 << 18};  // 131 m
    Rng rng(3, 2);
    Eigen::VectorXd z = roughness(g, offset, rng);
    const int seg = 1 << 14;  // 8.2 m
    auto p = welch(z, z, g.dx, seg);
    const double df = 1 / (seg * g.dx), edge = std::pow(2.0, 1.0 / 6.0);
    for (std::size_t b = 0; b < iso3095_wavelengths().size(); ++b) {
      const double lambda = iso3095_wavelengths()[b];
      const double f_lo = 1 / (lambda * edge), f_hi = edge / lambda;
      double var = 0;
      for (int k = 1; k <= seg / 2; ++k)
        if (k * df >= f_lo && k * df < f_hi) var += p[k].real() * df;
      const double level = 10 * std::log10(var / 1e-12);
      EXPECT_NEAR(level, iso3095_levels()[b] + offset, 2.0) << "band " << lambda * 100 << " cm";
    }
  }
}

TEST(Defects, RangesNoOverlapAndShapeAtTheListedPositions) {
  Rng rng(11, 4);
  auto list = random_defects(0, 0, 300, rng);
  std::set<DefectKind> kinds;
  for (const auto& d : list) kinds.insert(d.kind);
  EXPECT_EQ(kinds.size(), 4u);
  Grid g{-1, 2.5e-4, static_cast<Eigen::Index>(302 / 2.5e-4) + 1};
  Eigen::VectorXd z = defect_profile(g, list);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const auto& d = list[i];
    EXPECT_GE(d.position - d.length / 2, 0);
    EXPECT_LE(d.position + d.length / 2, 300);
    if (i > 0) {
      EXPECT_GT(d.position - d.length / 2, list[i - 1].position + list[i - 1].length / 2);
    }
    const double at = z[static_cast<Eigen::Index>(std::lround((d.position - g.x0) / g.dx))];
    switch (d.kind) {
      case DefectKind::weld:
        EXPECT_GE(std::abs(d.depth), 0.1e-3);
        EXPECT_LE(std::abs(d.depth), 0.5e-3);
        EXPECT_GE(d.length, 0.2);
        EXPECT_LE(d.length, 1.0);
        EXPECT_NEAR(at, -d.depth, 1e-3 * std::abs(d.depth));
        break;
      case DefectKind::dipped_joint:
        EXPECT_GE(d.depth, 1e-3);
        EXPECT_LE(d.depth, 3e-3);
        EXPECT_NEAR(d.length, 1.0, 0.2);
        EXPECT_NEAR(at, -d.depth, 2e-3 * d.depth);
        break;
      case DefectKind::squat:
        EXPECT_GE(d.depth, 0.1e-3);
        EXPECT_LE(d.depth, 0.3e-3);
        EXPECT_GE(d.length, 0.02);
        EXPECT_LE(d.length, 0.04);
        EXPECT_NEAR(at, -d.depth, 0.02 * d.depth);
        break;
      case DefectKind::corrugation: {
        EXPECT_GE(d.wavelength, 0.03);
        EXPECT_LE(d.wavelength, 0.08);
        EXPECT_GE(d.depth, 10e-6);
        EXPECT_LE(d.depth, 50e-6);
        const auto c = static_cast<Eigen::Index>((d.position - g.x0) / g.dx);
        const auto h = static_cast<Eigen::Index>(d.wavelength / g.dx);
        EXPECT_NEAR(z.segment(c - h, 2 * h).cwiseAbs().maxCoeff(), d.depth, 0.01 * d.depth);
        break;
      }
    }
  }
  // Nothing outside the listed intervals.
  for (Eigen::Index i = 0; i < g.n; ++i) {
    const double x = g.x(i);
    const bool inside = std::any_of(list.begin(), list.end(), [&](const Defect& d) {
      return std::abs(x - d.position) < d.length / 2;
    });
    if (!inside) {
      ASSERT_EQ(z[i], 0.0) << "at " << x;
    }
  }
}

// The exact response of the paper's quarter car (eq. 2-6) to a piecewise-linear input, by the
// matrix exponential of the augmented system [x; u; du/dt].
Eigen::VectorXd exact_quarter_car(const VehicleTrackParams& p, const Eigen::VectorXd& u,
                                  double rate, bool start_static = false) {
  const double ms = p.m_s, mus = p.m_w, ks = p.k_p, c = p.c_p, kus = p.k_lin();
  Eigen::Matrix4d a;
  a << -c / ms, c / ms, -ks / ms, ks / ms, c / mus, -c / mus, ks / mus, -(ks + kus) / mus, 1, 0, 0,
      0, 0, 1, 0, 0;
  Eigen::Vector4d b(0, kus / mus, 0, 0);
  Eigen::RowVector4d cc(c / mus, -c / mus, ks / mus, -(ks + kus) / mus);
  const double d = kus / mus, h = 1 / rate;
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Zero();
  m.topLeftCorner<4, 4>() = a;
  m.block<4, 1>(0, 4) = b;
  m(4, 5) = 1;
  const Eigen::Matrix<double, 6, 6> phi = (m * h).exp();
  Eigen::VectorXd y(u.size());
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  if (start_static) x << 0, 0, u[0], u[0];  // at rest on the profile
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    y[i] = cc * x + d * u[i];
    if (i + 1 == u.size()) break;
    Eigen::Matrix<double, 6, 1> z;
    z << x, u[i], (u[i + 1] - u[i]) / h;
    x = (phi * z).head<4>();
  }
  return y;
}

double rms(const Eigen::VectorXd& v) {
  return std::sqrt(v.squaredNorm() / v.size());
}

TEST(VehicleTrack, LinearRigidMatchesExactQuarterCar) {
  VehicleTrackParams p;
  p.hertzian = false;
  p.flexible_track = false;
  const double rate = 20625, v = 5.0;
  const Eigen::Index n = static_cast<Eigen::Index>(4.0 * rate);
  Eigen::VectorXd pos(n), u(n);
  auto profile = [](double x) {
    // 1 - cos terms: the wheel starts at rest on a level rail (u = u' = 0 at x = 0).
    auto c = [&](double a, double lambda) { return a * (1 - std::cos(2 * kPi * x / lambda)); };
    return c(1e-3, 2.0) + c(0.2e-3, 0.7) + c(20e-6, 0.11) + c(2e-6, 0.03);
  };
  for (Eigen::Index i = 0; i < n; ++i) pos[i] = v * i / rate, u[i] = profile(pos[i]);
  u[0] = 0;
  auto sim = simulate_wheel(p, IntegratorSettings{}, rate, pos,
                            [&](double x, double) { return x <= 0 ? 0.0 : profile(x); });
  const Eigen::VectorXd exact = exact_quarter_car(p, u, rate);
  EXPECT_GT(rms(exact), 1.0);  // a real signal, m/s^2
  EXPECT_LT(rms(sim.aba - exact) / rms(exact), 0.01);
  EXPECT_EQ(sim.lost_contact_samples, 0);

  // The full world (Hertzian contact, flexible track) is measurably not that quarter car.
  VehicleTrackParams full;
  auto rich = simulate_wheel(full, IntegratorSettings{}, rate, pos,
                             [&](double x, double) { return x <= 0 ? 0.0 : profile(x); });
  EXPECT_GT(rms(rich.aba - exact) / rms(exact), 0.05);
}

TEST(VehicleTrack, StaticEquilibriumOnASmoothRail) {
  VehicleTrackParams p;
  p.support_variation = 0;
  const double rate = 5000;
  Eigen::VectorXd pos = Eigen::VectorXd::LinSpaced(5000, 0.0, 3.0);
  auto sim = simulate_wheel(p, IntegratorSettings{}, rate, pos, [](double, double) { return 0.0; });
  EXPECT_LT(sim.aba.cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_NEAR(sim.contact_force.mean(), p.static_load(), 1e-3 * p.static_load());
  EXPECT_NEAR(p.k_lin(), 1.5 * p.static_load() / p.static_deflection(), 1.0);
}

TEST(VehicleTrack, RespondsAtADefectAndLosesContactOverADeepDrop) {
  VehicleTrackParams p;
  const double rate = 20625, v = 7.0;
  const Eigen::Index n = static_cast<Eigen::Index>(2.0 * rate);
  Eigen::VectorXd pos(n);
  for (Eigen::Index i = 0; i < n; ++i) pos[i] = v * i / rate;
  Defect joint{0, DefectKind::dipped_joint, 8.0, 1.0, 2e-3};
  auto sim = simulate_wheel(p, IntegratorSettings{}, rate, pos,
                            [&](double x, double) { return joint.height(x); });
  Eigen::Index at;
  sim.aba.cwiseAbs().maxCoeff(&at);
  EXPECT_NEAR(pos[at], 8.0, 0.6);
  EXPECT_GT(sim.aba.cwiseAbs().maxCoeff(), 5.0);
  EXPECT_EQ(sim.lost_contact_samples, 0);
  // A 3 mm step down over 2 mm: the wheel flies.
  auto drop = simulate_wheel(p, IntegratorSettings{}, rate, pos, [](double x, double) {
    return x < 6 ? 0.0 : (x > 6.002 ? -3e-3 : -3e-3 * (x - 6) / 0.002);
  });
  EXPECT_GT(drop.lost_contact_samples, 0);
}

// The sensor low-pass is a Butterworth: unit gain at DC, -3 dB at the cutoff, -40 dB/decade.
TEST(Sensor, ButterworthLowPass) {
  const double rate = 20625, fc = 2000;
  auto gain = [&](double f) {
    const Eigen::Index n = 40000;
    Eigen::VectorXd x(n);
    for (Eigen::Index i = 0; i < n; ++i) x[i] = std::sin(2 * kPi * f * i / rate);
    const Eigen::VectorXd y = sensor_lowpass(x, fc, rate);
    return rms(y.tail(n / 2)) / rms(x.tail(n / 2));
  };
  EXPECT_NEAR(gain(20), 1.0, 1e-3);
  EXPECT_NEAR(20 * std::log10(gain(fc)), -3.01, 0.05);
  EXPECT_NEAR(20 * std::log10(gain(200)), 0.0, 0.01);
  EXPECT_LT(20 * std::log10(gain(8000)), -20.0);
  const Eigen::VectorXd c = Eigen::VectorXd::Constant(100, 2.5);
  EXPECT_LT((sensor_lowpass(c, fc, rate) - c).cwiseAbs().maxCoeff(), 1e-12);  // starts settled
}

TEST(Journey, StartUpFluctuationBraking) {
  SpeedPlan plan;
  plan.cruise = 25 / 3.6;
  const double rate = 1000, total = 150;
  Motion m = plan_motion(plan, total, rate);
  EXPECT_EQ(m.speed[0], 0.0);
  EXPECT_EQ(m.speed[m.speed.size() - 1], 0.0);
  EXPECT_NEAR(m.distance[m.distance.size() - 1], total, 0.05);
  double max_acc = 0;
  for (Eigen::Index i = 1; i < m.speed.size(); ++i)
    max_acc = std::max(max_acc, (m.speed[i] - m.speed[i - 1]) * rate);
  EXPECT_LE(max_acc, plan.accel + 1e-9);
  // Over the cruise part the speed keeps changing but stays near the class speed.
  const Eigen::Index a = static_cast<Eigen::Index>(15 * rate),
                     b = static_cast<Eigen::Index>(19 * rate);
  const Eigen::VectorXd cruise = m.speed.segment(a, b - a);
  EXPECT_GT(cruise.maxCoeff() - cruise.minCoeff(), 0.01);
  EXPECT_NEAR(cruise.mean(), plan.cruise, 0.1 * plan.cruise);
  EXPECT_GE(run_in_distance(plan), plan.cruise * plan.cruise / (2 * plan.accel));
}

TEST(Split, PaperSplitCoversEveryClassAndDirection) {
  auto s = split_journeys(18, 1);
  int test = 0, val = 0, train = 0;
  std::set<int> test_groups, train_groups;
  for (int j = 0; j < 18; ++j) {
    if (s[j] == "test") ++test, test_groups.insert(j % 6);
    if (s[j] == "val") ++val;
    if (s[j] == "train") ++train, train_groups.insert(j % 6);
  }
  EXPECT_EQ(test, 10);
  EXPECT_EQ(val, 2);
  EXPECT_EQ(train, 6);
  EXPECT_EQ(test_groups.size(), 6u);
  EXPECT_EQ(train_groups.size(), 6u);
  EXPECT_NE(split_journeys(18, 2), s);  // drawn from the seed
  EXPECT_EQ(split_journeys(1, 1), std::vector<std::string>{"train"});
}

TEST(Rng, DeterministicAndIndependentStreams) {
  Rng a(5, 1, 2), b(5, 1, 2), c(5, 1, 3);
  double sum = 0, sq = 0;
  for (int i = 0; i < 100000; ++i) {
    const double x = a.normal();
    EXPECT_EQ(x, b.normal());
    sum += x, sq += x * x;
  }
  EXPECT_NE(Rng(5, 1, 2).next(), c.next());
  EXPECT_NEAR(sum / 1e5, 0, 0.02);
  EXPECT_NEAR(sq / 1e5, 1, 0.02);
}

// A CSV file with a header row, as text fields (defects.csv has text columns).
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> names;
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    return f;
  };
  if (std::getline(in, line)) names = split(line);
  while (std::getline(in, line)) {
    auto f = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < names.size() && i < f.size(); ++i) row[names[i]] = f[i];
    rows.push_back(row);
  }
  return rows;
}

class Dataset : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() /
            ("rtw_synth_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  Eigen::VectorXd column(const Signal& s, const std::string& name) {
    return s.frames.col(s.header.channel_index(name));
  }
  std::string dir_;
};

TEST_F(Dataset, AgreesWithItsOwnTruth) {
  SynthOptions o;
  o.seed = 3, o.length = 30, o.journeys = 2, o.rate = 5000, o.threads = 2;
  write_dataset(o, dir_, "rtw-synth test");
  const Signal truth = read_signal(dir_ + "/truth/profile.rtw");
  const Grid g{truth.header.start(), 1 / truth.header.rate(), truth.frames.rows()};
  EXPECT_LT(g.x0, -20.0);  // covers the run-in outside the segment
  EXPECT_GT(g.x(g.n - 1), 50.0);

  // Defects appear at the listed positions, with the listed depth.
  const auto defects = read_csv(dir_ + "/truth/defects.csv");
  ASSERT_GE(defects.size(), 6u);
  for (const auto& d : defects) {
    if (d.at("kind") == "corrugation") continue;
    const Eigen::VectorXd z = column(truth, "defects_" + d.at("rail"));
    const double x = std::stod(d.at("position")), depth = std::stod(d.at("depth"));
    EXPECT_GE(x, 0);
    EXPECT_LE(x, 30);
    EXPECT_NEAR(z[static_cast<Eigen::Index>(std::lround((x - g.x0) / g.dx))], -depth,
                0.05 * std::abs(depth))
        << d.at("kind") << " at " << x;
  }
  // The profile is the sum of its components.
  for (std::string r : {"left", "right"}) {
    const Eigen::VectorXd sum = column(truth, "irregularity_" + r) +
                                column(truth, "roughness_" + r) + column(truth, "defects_" + r);
    EXPECT_LT((column(truth, "profile_" + r) - sum).cwiseAbs().maxCoeff(), 1e-15);
  }

  // Georeferencing: the GNSS position is the true one plus the listed offset (and a drift that
  // starts at zero); the journeys go in opposite directions over the whole segment.
  const auto journeys = read_csv(dir_ + "/truth/journeys.csv");
  ASSERT_EQ(journeys.size(), 2u);
  for (int j = 0; j < 2; ++j) {
    const std::string name = "journey_0" + std::to_string(j + 1) + ".rtw";
    const Signal meas = read_signal(dir_ + "/" + name), tr = read_signal(dir_ + "/truth/" + name);
    ASSERT_EQ(meas.frames.rows(), tr.frames.rows());
    EXPECT_EQ(meas.header.rate(), 5000);
    const Eigen::VectorXd pos = column(tr, "position"), gnss = column(meas, "position");
    const double offset = std::stod(journeys[j].at("gnss_offset"));
    EXPECT_NEAR(gnss[0] - pos[0], offset, 1e-4);
    EXPECT_GT(std::abs(offset), 1e-3);
    const double amp = std::stod(journeys[j].at("drift_amplitude"));
    EXPECT_LE((gnss - pos).array().abs().maxCoeff(), std::abs(offset) + 2 * amp + 1e-3);
    const double first = pos[0], last = pos[pos.size() - 1];
    EXPECT_TRUE(j == 0 ? first < 0 && last > 30 : first > 30 && last < 0) << first << " " << last;
    EXPECT_GT(column(meas, "aba_left").cwiseAbs().maxCoeff(), 1.0);
  }

  // The trolley reads the truth shifted by its offset, with small noise and upward spikes.
  const Signal ref = read_signal(dir_ + "/reference.rtw");
  EXPECT_EQ(ref.header.rate(), 500);
  EXPECT_EQ(ref.header.domain(), Domain::space);
  const auto params = read_csv(dir_ + "/truth/parameters.csv");
  double trolley = 0;
  for (const auto& p : params)
    if (p.at("name") == "trolley_offset") trolley = std::stod(p.at("value"));
  EXPECT_NE(trolley, 0.0);
  const Eigen::VectorXd rl = column(ref, "profile_left"), tl = column(truth, "profile_left");
  int close = 0, spikes = 0;
  for (Eigen::Index k = 0; k < rl.size(); ++k) {
    const double diff = rl[k] - interpolate(g, tl, k * 0.002 + trolley);
    close += std::abs(diff) < 25e-6;
    spikes += diff > 40e-6;
  }
  EXPECT_GT(close, 0.97 * rl.size());
  EXPECT_GE(spikes, 3);
}

// With --ideal the journey ABA is the exact response of the paper's quarter car (eq. 2-6) to
// the true profile along the true positions.
TEST_F(Dataset, IdealIsTheExactQuarterCar) {
  SynthOptions o;
  o.seed = 9, o.length = 8, o.journeys = 1, o.ideal = true, o.format = rtw::SampleFormat::f64;
  write_dataset(o, dir_, "rtw-synth test");
  const Signal truth = read_signal(dir_ + "/truth/profile.rtw");
  const Grid g{truth.header.start(), 1 / truth.header.rate(), truth.frames.rows()};
  const Signal meas = read_signal(dir_ + "/journey_01.rtw"),
               tr = read_signal(dir_ + "/truth/journey_01.rtw");
  const Eigen::VectorXd pos = column(tr, "position"), prof = column(truth, "profile_right");
  EXPECT_EQ(column(meas, "position"), pos);  // exact georeferencing
  Eigen::VectorXd u(pos.size());
  for (Eigen::Index i = 0; i < u.size(); ++i) u[i] = interpolate(g, prof, pos[i]);
  const Eigen::VectorXd exact = exact_quarter_car(VehicleTrackParams{}, u, o.rate, true);
  const Eigen::VectorXd aba = column(meas, "aba_right");
  EXPECT_GT(rms(exact), 1.0);
  EXPECT_LT(rms(aba - exact) / rms(exact), 0.01);
}

}  // namespace
}  // namespace rtw::synth
