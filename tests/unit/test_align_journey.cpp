// rtw-align's whole chain on a journey with an exact formula: the profile is a sum of sines, the
// ABA its second time derivative along the travelled path, so the true shift is known exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <random>

#include "drift_laws.hpp"
#include "rtw/align/align.hpp"
#include "rtw/error.hpp"
#include "sine_rail.hpp"

namespace rtw::align {
namespace {

// The rails of these tests: 25 sines, 2e-4 m of amplitude per metre of wavelength.
struct Rail : test::SineRail {
  explicit Rail(unsigned seed) : SineRail(seed, 25, 2e-4) {}
};

struct Journey {
  Signal aba, reference;
  std::vector<double> true_position;
};

// A journey at about `speed` m/s over [x0, x0 +- length], with a slow speed fluctuation, whose
// reported position is the true one plus `shift` plus `drift`.
Journey make_journey(double shift, bool decreasing, double noise, unsigned seed,
                     const test::DriftLaw& drift = nullptr, double length = 50) {
  Rail left(seed), right(seed + 100);
  const double rate = 2667, speed = 4.7, x0 = 150;
  const double duration = length / speed;
  const auto n = static_cast<Eigen::Index>(duration * rate);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Journey j;
  j.aba.header = Header::make(3, Domain::time, rate);
  j.aba.header.set_channels({"aba_left", "aba_right", "position"}, {"m/s^2", "m/s^2", "m"});
  j.aba.frames.resize(n, 3);
  const double dir = decreasing ? -1 : 1, wobble = 0.3, period = 7.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = i / rate, w = 2 * M_PI / period;
    const double x = x0 + dir * (speed * t + wobble / w * std::sin(w * t));
    const double v = dir * (speed + wobble * std::cos(w * t)),
                 acc = -dir * wobble * w * std::sin(w * t);
    j.true_position.push_back(x);
    int c = 0;
    for (const Rail* r : {&left, &right})
      j.aba.frames(i, c++) = r->height(x, 2) * v * v + r->height(x, 1) * acc + noise * g(rng);
    j.aba.frames(i, 2) = x + shift + (drift ? drift(std::abs(x - x0)) : 0.0);
  }
  const double ref_start = 10.0007, spacing = 0.002;  // the trolley's grid is off the k*h grid
  const auto m = static_cast<Eigen::Index>(400 / spacing);
  j.reference.header = Header::make(2, Domain::space, 500);
  j.reference.header.set_start(ref_start);
  j.reference.header.set_channels({"profile_left", "profile_right"}, {"m", "m"});
  j.reference.frames.resize(m, 2);
  for (Eigen::Index i = 0; i < m; ++i) {
    j.reference.frames(i, 0) = left.height(ref_start + i * spacing) + 2e-6 * (noise > 0) * g(rng);
    j.reference.frames(i, 1) = right.height(ref_start + i * spacing) + 2e-6 * (noise > 0) * g(rng);
  }
  return j;
}

class AlignJourney : public ::testing::TestWithParam<std::tuple<double, bool>> {};

TEST_P(AlignJourney, ShiftWithinOneMillimetreWithoutNoise) {
  auto [shift, decreasing] = GetParam();
  Journey j = make_journey(shift, decreasing, 0, 1);
  AlignReport report;
  Signal out = align(j.aba, "aba", j.reference, "ref", {}, report);
  EXPECT_NEAR(report.shift_m, shift, 1e-3);
  EXPECT_FALSE(report.low_confidence);
  EXPECT_EQ(report.pairs.size(), 2u);
  const auto names = out.header.names();
  ASSERT_EQ(names.size(), 6u);  // the ABA's three, the two profiles, the recorded position
  EXPECT_EQ(names[names.size() - 2], "profile_right");
  EXPECT_EQ(names.back(), "position_recorded");
  EXPECT_EQ(out.header.units().back(), "m");
  EXPECT_EQ(out.header.get("align_position").value_or(""), "corrected");
  EXPECT_GT(out.frames.rows(), j.aba.frames.rows() * 9 / 10);
}

TEST_P(AlignJourney, ShiftWithinFourMillimetresWithNoise) {
  auto [shift, decreasing] = GetParam();
  Journey j = make_journey(shift, decreasing, 0.5, 2);
  AlignReport report;
  align(j.aba, "aba", j.reference, "ref", {}, report);
  EXPECT_NEAR(report.shift_m, shift, 4e-3);
}

INSTANTIATE_TEST_SUITE_P(Shifts, AlignJourney,
                         ::testing::Combine(::testing::Values(2.3141, -1.0007, 0.0),
                                            ::testing::Bool()));

TEST(Align, AlignedProfileFollowsTheTrueProfileAtEachFrame) {
  Journey j = make_journey(1.5, false, 0, 3);
  AlignReport report;
  Signal out = align(j.aba, "aba", j.reference, "ref", {.per_channel = true}, report);
  ASSERT_EQ(report.pairs.size(), 2u);
  EXPECT_NEAR(report.pairs[1].shift_m, 1.5, 1e-3);
  // Reference sampled at true positions (before the band-pass) vs the output: frames in the
  // middle, where the band-pass edge effects are gone, agree closely in shape.
  const Eigen::Index first =
      static_cast<Eigen::Index>(std::llround((out.header.start() - j.aba.header.start()) * 2667));
  Rail left(3);
  Eigen::VectorXd truth(out.frames.rows()), got = out.frames.col(3);
  for (Eigen::Index i = 0; i < truth.size(); ++i)
    truth[i] = left.height(j.true_position[first + i]);
  Eigen::VectorXd tc = truth.array() - truth.mean(), gc = got.array() - got.mean();
  EXPECT_GT(tc.dot(gc) / (tc.norm() * gc.norm()), 0.99);
}

// The residual position error of the aligned frames: the written (corrected) position against
// the true position, RMS and largest, over the frames rtw-align kept. The written position must
// be the recorded one (kept as position_recorded) minus the correction the report states.
struct Residual {
  double rms = 0, max = 0;
};
Residual residual(const Journey& j, const Signal& out, const AlignReport& r) {
  const auto first = static_cast<Eigen::Index>(
      std::llround((out.header.start() - j.aba.header.start()) * j.aba.header.rate()));
  const int recorded = out.header.channel_index("position_recorded");
  double sum = 0, worst = 0;
  for (Eigen::Index i = 0; i < out.frames.rows(); ++i) {
    const double x = out.frames(i, 2), raw = out.frames(i, recorded);
    EXPECT_NEAR(x, raw - r.pairs[0].correction(raw), 1e-12) << "frame " << i;
    const double e = x - j.true_position[first + i];
    sum += e * e;
    worst = std::max(worst, std::abs(e));
  }
  return {std::sqrt(sum / static_cast<double>(out.frames.rows())), worst};
}

class KnownDrift : public ::testing::TestWithParam<std::tuple<int, bool>> {};

TEST_P(KnownDrift, FollowedWithinTheStatedBoundsWhereRigidCannot) {
  const auto [index, decreasing] = GetParam();
  const test::DriftCase& c = test::drift_cases()[static_cast<std::size_t>(index)];
  Journey j = make_journey(1.3, decreasing, 0.5, 20 + static_cast<unsigned>(index), c.error, 80);
  AlignReport drift_report, rigid_report;
  Signal drift_out = align(j.aba, "aba", j.reference, "ref", {}, drift_report);
  Signal rigid_out = align(j.aba, "aba", j.reference, "ref", {.rigid = true}, rigid_report);
  const Residual d = residual(j, drift_out, drift_report), r = residual(j, rigid_out, rigid_report);
  EXPECT_EQ(drift_report.mode, "drift") << c.name;
  EXPECT_TRUE(drift_report.warnings.empty()) << c.name;
  EXPECT_LT(d.rms, c.rms_bound) << c.name << " rigid " << r.rms;
  EXPECT_LT(d.max, c.max_bound) << c.name;
  EXPECT_LT(d.rms, 0.5 * r.rms) << c.name;
  EXPECT_GT(drift_report.correction_rms, 0.5 * r.rms) << c.name;
  EXPECT_EQ(rigid_report.mode, "rigid");
  EXPECT_EQ(drift_out.header.get("align_mode").value_or(""), "drift");
}

INSTANTIATE_TEST_SUITE_P(Drifts, KnownDrift,
                         ::testing::Combine(::testing::Range(0, 4), ::testing::Bool()));

TEST(Align, UnresolvableDriftFallsBackToRigidWithAWarning) {
  // ABA of pure noise: the rigid shift is doubtful, and no window correlates.
  Journey j = make_journey(1.0, false, 0.0, 30);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  for (Eigen::Index i = 0; i < j.aba.frames.rows(); ++i)
    j.aba.frames(i, 0) = g(rng), j.aba.frames(i, 1) = g(rng);
  AlignReport r;
  try {
    Signal out = align(j.aba, "aba", j.reference, "ref", {}, r);
    EXPECT_EQ(r.mode, "rigid");
    ASSERT_FALSE(r.warnings.empty());
    EXPECT_NE(r.warnings[0].find("drift not resolved"), std::string::npos);
    EXPECT_EQ(out.header.get("align_mode").value_or(""), "rigid");
    EXPECT_NE(r.json().find("\"resolved\": false"), std::string::npos);
  } catch (const DataError& e) {  // the rigid shift itself at the search limit: also refused
    EXPECT_NE(std::string(e.what()).find("--max-shift"), std::string::npos);
  }
}

TEST(Align, TooShortForWindowsFallsBackToRigid) {
  Journey j = make_journey(0.7, false, 0, 31);
  AlignReport r;
  AlignOptions o;
  o.drift.window = 20;  // a 50 m journey has fewer than 4 windows of 20 m within the reference
  o.drift.hop = 20;
  align(j.aba, "aba", j.reference, "ref", o, r);
  EXPECT_EQ(r.mode, "rigid");
  EXPECT_NEAR(r.shift_m, 0.7, 1e-3);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("too short"), std::string::npos);
}

TEST(Align, PositionGlitchesAreBridgedAndReported) {
  for (double glitch : {1e3, 1e5}) {
    Journey j = make_journey(-1.383, false, 0, 32);
    const Eigen::Index at = j.aba.frames.rows() / 3;
    j.aba.frames(at, 2) += glitch;
    AlignReport r;
    Signal out = align(j.aba, "aba", j.reference, "ref", {.rigid = true}, r);
    EXPECT_NEAR(r.shift_m, -1.383, 1e-3) << glitch;
    EXPECT_EQ(r.glitch_count, 1) << glitch;
    ASSERT_EQ(r.glitches.size(), 1u);
    EXPECT_EQ(r.glitches[0].sample, at);
    EXPECT_GT(out.frames.rows(), j.aba.frames.rows() * 9 / 10) << glitch;
    EXPECT_NE(r.json().find("\"position_glitches\": 1"), std::string::npos);
  }
}

TEST(Align, AStepTheSpeedCannotExplainIsRefused) {
  Journey j = make_journey(1, false, 0, 33);
  for (Eigen::Index i = j.aba.frames.rows() / 2; i < j.aba.frames.rows(); ++i)
    j.aba.frames(i, 2) += 30;
  AlignReport r;
  try {
    align(j.aba, "aba", j.reference, "ref", {}, r);
    ADD_FAILURE() << "accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("position jumps by 30.0"), std::string::npos) << e.what();
  }
}

TEST(Align, ErrorsNameTheProblem) {
  Journey j = make_journey(1, false, 0, 4);
  AlignReport r;
  auto message = [&](const Signal& a, const Signal& ref, AlignOptions o) {
    try {
      align(a, "aba", ref, "ref", o, r);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(j.aba, j.reference, {.max_shift = 0.5}).find("--max-shift limit"),
            std::string::npos);
  Signal flat = j.reference;
  flat.frames.setConstant(1e-3);
  EXPECT_NE(message(j.aba, flat, {}).find("flat"), std::string::npos);
  Signal far = j.reference;
  far.header.set_start(5000);
  EXPECT_NE(message(j.aba, far, {}).find("does not overlap"), std::string::npos);
  Signal no_pos = j.aba;
  no_pos.header.set_channels({"aba_left", "aba_right", "odometer"}, {"-", "-", "m"});
  EXPECT_NE(message(no_pos, j.reference, {}).find("no channel 'position'"), std::string::npos);
  Signal time_ref = j.reference;
  time_ref.header.set_domain(Domain::time);
  EXPECT_NE(message(j.aba, time_ref, {}).find("space domain"), std::string::npos);
}

}  // namespace
}  // namespace rtw::align
