// rtw::map: registration of known shifts and drift between passes; fusion of known signals with
// known noise per band against the SD it predicts, the plain mean and the best single pass.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "rtw/error.hpp"
#include "rtw/map/map.hpp"

namespace rtw::map {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSpacing = 0.002;

// A sum of sines with random phases and wavelengths uniform in log between lo and hi (m), each of
// amplitude `amplitude`: a rail (or a noise confined to a band) known at every x.
struct Sines {
  std::vector<double> k, phase;
  double amplitude;
  Sines(unsigned seed, int count, double lo, double hi, double amp) : amplitude(amp) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < count; ++i) {
      k.push_back(2 * kPi / (lo * std::pow(hi / lo, u(rng))));
      phase.push_back(2 * kPi * u(rng));
    }
  }
  double operator()(double x) const {
    double z = 0;
    for (std::size_t i = 0; i < k.size(); ++i) z += amplitude * std::sin(k[i] * x + phase[i]);
    return z;
  }
};

// A pass over grid samples first .. first + n - 1 whose value at reported position x is f(x).
GridPass pass_of(Eigen::Index first, Eigen::Index n, const std::function<double(double)>& f) {
  GridPass p{.source = "pass", .first = first};
  p.z.resize(n), p.valid.setOnes(n);
  for (Eigen::Index i = 0; i < n; ++i) p.z[i] = f(static_cast<double>(first + i) * kSpacing);
  return p;
}

const Sines& rail() {
  static const Sines r(1, 60, 0.05, 5, 2e-5);
  return r;
}

double rms_against_rail(const GridPass& p, Eigen::Index from, Eigen::Index to) {
  double sum = 0;
  for (Eigen::Index k = from; k <= to; ++k) {
    const double e = p.z[k - p.first] - rail()(static_cast<double>(k) * kSpacing);
    sum += e * e;
  }
  return std::sqrt(sum / static_cast<double>(to - from + 1));
}

TEST(MapRegister, ARigidShiftIsFoundAndTakenOff) {
  const GridPass reference = pass_of(0, 100000, rail());
  // The pass reports every place 0.3137 m further on than it is: at x it shows the rail at x - e.
  GridPass pass = pass_of(2000, 100000, [](double x) { return rail()(x - 0.3137); });
  PassReport r;
  register_pass(reference, pass, kSpacing, MapOptions{}, r);
  ASSERT_EQ(r.status, "registered") << r.reason;
  EXPECT_NEAR(r.shift_m, 0.3137, 2e-4);
  EXPECT_GT(r.confidence, 1.5);
  EXPECT_LT(rms_against_rail(pass, 5000, 95000), 0.02 * 2e-5 * std::sqrt(30.0));
}

TEST(MapRegister, ADriftIsFollowedWhereOneShiftCannot) {
  const GridPass reference = pass_of(0, 100000, rail());
  // An error growing from 0.2 m to 0.5 m over the 200 m, e(t) = 0.2 + 0.3 t / 200: a GNSS drift.
  const GridPass recorded = pass_of(0, 100000, [&](double x) {
    // The true position t of reported x solves t + e(t) = x (e is linear: exact).
    const double t = (x - 0.2) / (1 + 0.3 / 200);
    return rail()(t);
  });
  GridPass drift = recorded, rigid = recorded;
  PassReport rd, rr;
  register_pass(reference, drift, kSpacing, MapOptions{}, rd);
  MapOptions only_rigid;
  only_rigid.drift.min_accepted = 2;  // no curve can be accepted: the rigid shift alone
  register_pass(reference, rigid, kSpacing, only_rigid, rr);
  ASSERT_EQ(rd.status, "registered");
  EXPECT_EQ(rd.mode, "drift");
  EXPECT_EQ(rr.mode, "rigid");
  const double rail_rms = 2e-5 * std::sqrt(30.0);
  const double e_drift = rms_against_rail(drift, 10000, 90000),
               e_rigid = rms_against_rail(rigid, 10000, 90000);
  EXPECT_LT(e_drift, 0.05 * rail_rms) << e_rigid;
  EXPECT_GT(e_rigid, 0.5 * rail_rms);
  EXPECT_NEAR(rd.correction_rms, 0.3 / std::sqrt(12.0), 0.01);  // a linear ramp's RMS
}

TEST(MapRegister, UnrelatedOrDisjointPassesAreLeftOut) {
  const GridPass reference = pass_of(0, 100000, rail());
  const Sines other(7, 60, 0.05, 5, 2e-5);
  GridPass unrelated = pass_of(0, 100000, other), far = pass_of(300000, 50000, rail());
  PassReport ru, rf;
  register_pass(reference, unrelated, kSpacing, MapOptions{}, ru);
  register_pass(reference, far, kSpacing, MapOptions{}, rf);
  EXPECT_EQ(ru.status, "left out");
  EXPECT_NE(ru.reason.find("correlate"), std::string::npos) << ru.reason;
  EXPECT_EQ(rf.status, "left out");
  EXPECT_NE(rf.reason.find("too little to register"), std::string::npos) << rf.reason;
}

// Four passes of one rail, each with its own noise: white (every band) of SD w and long waves
// (1.5-3 m) of amplitude l per sine. The fused map's error is what its SD says, and below both
// the plain mean's and the best pass's.
TEST(MapFuse, KnownNoisePerBandGivesThePredictedSd) {
  const Eigen::Index n = 100000;
  const std::vector<std::pair<double, double>> noise = {
      {1e-5, 6e-6}, {5e-6, 1e-6}, {2e-5, 3e-6}, {4e-6, 8e-6}};
  std::vector<GridPass> passes;
  MapReport report;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (std::size_t i = 0; i < noise.size(); ++i) {
    const Sines waves(20 + static_cast<unsigned>(i), 12, 1.5, 3, noise[i].second);
    passes.push_back(
        pass_of(0, n, [&](double x) { return rail()(x) + waves(x) + noise[i].first * g(rng); }));
    report.passes.push_back({.source = "p" + std::to_string(i), .status = "registered"});
  }
  MapOptions hat;
  hat.weights = "hat";
  const Map map = fuse(passes, hat, report);
  ASSERT_EQ(map.profile.size(), n);
  double err2 = 0, sd2 = 0, mean2 = 0;
  std::vector<double> pass2(passes.size(), 0);
  const Eigen::Index from = 5000, to = n - 5000;
  for (Eigen::Index k = from; k < to; ++k) {
    const double truth = rail()(static_cast<double>(k) * kSpacing);
    err2 += std::pow(map.profile[k] - truth, 2), sd2 += map.sd[k] * map.sd[k];
    double mean = 0;
    for (std::size_t i = 0; i < passes.size(); ++i) {
      mean += passes[i].z[k] / static_cast<double>(passes.size());
      pass2[i] += std::pow(passes[i].z[k] - truth, 2);
    }
    mean2 += std::pow(mean - truth, 2);
    EXPECT_EQ(map.passes[k], 4);
  }
  const double err = std::sqrt(err2), sd = std::sqrt(sd2);
  EXPECT_NEAR(sd / err, 1, 0.15) << "predicted " << sd << " actual " << err;
  EXPECT_LT(err, 0.9 * std::sqrt(mean2));
  EXPECT_LT(err, 0.9 * std::sqrt(*std::min_element(pass2.begin(), pass2.end())));
  // The long-wave band (1-3 m) weighs the pass with the least long-wave noise most, the shortest
  // band (below 3 cm) the one with the least white noise.
  const auto& p = report.passes;
  EXPECT_GT(p[1].weight[1], p[0].weight[1]);
  EXPECT_GT(p[1].weight[1], p[3].weight[1]);
  EXPECT_GT(p[3].weight.back(), p[1].weight.back());
  EXPECT_GT(p[1].weight.back(), p[2].weight.back());
  for (const auto& r : p) EXPECT_EQ(r.samples, n);
}

// Equal weights: the map is the plain mean of the passes (the bands sum to each pass), and its SD
// the plain mean's, sqrt(sum s_i^2) / n, with the passes' independent errors known.
TEST(MapFuse, EqualWeightsAreThePlainMean) {
  const Eigen::Index n = 50000;
  const std::vector<double> noise = {1e-5, 2e-5, 4e-6};
  std::vector<GridPass> passes;
  MapReport report;
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  for (double s : noise) {
    passes.push_back(pass_of(0, n, [&](double x) { return rail()(x) + s * g(rng); }));
    report.passes.push_back({.status = "registered"});
  }
  const Map map = fuse(passes, MapOptions{}, report);
  double worst = 0, sd2 = 0;
  for (Eigen::Index k = 1000; k < n - 1000; ++k) {
    const double mean = (passes[0].z[k] + passes[1].z[k] + passes[2].z[k]) / 3;
    worst = std::max(worst, std::abs(map.profile[k] - mean));
    sd2 += map.sd[k] * map.sd[k] / static_cast<double>(n - 2000);
  }
  EXPECT_LT(worst, 1e-12);
  const double plain = std::sqrt(1e-10 + 4e-10 + 1.6e-11) / 3;
  EXPECT_NEAR(std::sqrt(sd2) / plain, 1, 0.1);
  for (const auto& r : report.passes) EXPECT_NEAR(r.weight[2], 1.0 / 3, 1e-12);
}

// A pass invalid over a stretch is not counted there; the others carry the map.
TEST(MapFuse, AnInvalidStretchIsNotCounted) {
  std::vector<GridPass> passes;
  MapReport report;
  for (int i = 0; i < 3; ++i) {
    passes.push_back(pass_of(i * 1000, 50000, rail()));
    report.passes.push_back({.status = "registered"});
  }
  passes[1].valid.segment(20000, 1000).setZero();
  const Map map = fuse(passes, MapOptions{}, report);
  EXPECT_EQ(map.first, 0);
  EXPECT_EQ(map.profile.size(), 52000);
  EXPECT_EQ(map.passes[500], 1);
  EXPECT_EQ(map.passes[30000], 3);
  EXPECT_EQ(map.passes[21500], 2);
  EXPECT_EQ(map.passes[51500], 1);
}

// A raised-cosine dip of `depth` (m, + down) and `length` centred at c.
double dip(double x, double c, double length, double depth) {
  const double u = (x - c) / length;
  return std::abs(u) < 0.5 ? -depth * 0.5 * (1 + std::cos(2 * kPi * u)) : 0;
}

// Two maps of one rail with noise of their own; the later one with a joint dipping 0.15 mm
// deeper over 0.3 m, a new 3 cm squat of 0.1 mm and a 1 m weld rising 0.1 mm: the three
// found where they are, their depth changes within 35 %, nothing else over 300 m.
TEST(MapCompare, KnownChangesAreFoundAndNothingElse) {
  const Eigen::Index n = 150000;
  std::mt19937 rng(16);
  std::normal_distribution<double> g(0, 1);
  auto noisy = [&](double s) { return [&, s](double x) { return rail()(x) + s * g(rng); }; };
  GridPass before = pass_of(0, n, noisy(2e-5));
  GridPass after = pass_of(0, n, [&](double x) {
    return rail()(x) + 2e-5 * g(rng) + dip(x, 80, 0.3, 1.5e-4) + dip(x, 160, 0.03, 1e-4) +
           dip(x, 240, 1, -1e-4);
  });
  const Comparison c = compare(before, after, kSpacing, CompareOptions{});
  ASSERT_EQ(c.changes.size(), 3u);
  const std::vector<std::tuple<double, double, double>> truth = {
      {80, 1.5e-4, 0.3}, {160, 0.5e-4, 0.03}, {240, -1e-4, 1}};  // a 3 cm squat reads half
  for (std::size_t i = 0; i < 3; ++i) {
    const auto [x, depth, length] = truth[i];
    EXPECT_NEAR(c.changes[i].position, x, length / 2) << i;
    EXPECT_NEAR(c.changes[i].depth_change, depth, 0.35 * std::abs(depth)) << i;
    EXPECT_GT(c.changes[i].score, CompareOptions{}.threshold) << i;
  }
  EXPECT_EQ(c.noise.size(), 4u);
  EXPECT_EQ(c.difference.size(), n);
}

// Two maps of an unchanged rail with Gaussian noise: no change in 3 km of comparisons (at 5
// robust SDs there were two).
TEST(MapCompare, AnUnchangedRailGivesNoChange) {
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0, 1);
  int found = 0;
  for (int k = 0; k < 10; ++k) {
    const GridPass before = pass_of(0, 150000, [&](double x) { return rail()(x) + 2e-5 * g(rng); });
    const GridPass after = pass_of(0, 150000, [&](double x) { return rail()(x) + 2e-5 * g(rng); });
    found += static_cast<int>(compare(before, after, kSpacing, CompareOptions{}).changes.size());
  }
  EXPECT_EQ(found, 0);
}

TEST(MapFuse, NoPassIsAnError) {
  std::vector<GridPass> passes{pass_of(0, 1000, rail())};
  MapReport report;
  report.passes.push_back({.status = "left out"});
  EXPECT_THROW(fuse(passes, MapOptions{}, report), DataError);
}

}  // namespace
}  // namespace rtw::map
