// rtw-align's whole chain on a journey with an exact formula: the profile is a sum of sines, the
// ABA its second time derivative along the travelled path, so the true shift is known exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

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
// reported position is the true one plus `shift`.
Journey make_journey(double shift, bool decreasing, double noise, unsigned seed) {
  Rail left(seed), right(seed + 100);
  const double rate = 2667, speed = 4.7, x0 = 150, length = 50;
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
    j.aba.frames(i, 2) = x + shift;
  }
  const double ref_start = 10.0007, spacing = 0.002;  // the trolley's grid is off the k*h grid
  const auto m = static_cast<Eigen::Index>(300 / spacing);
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
  EXPECT_EQ(out.header.names().back(), "profile_right");
  EXPECT_EQ(out.header.units().back(), "m");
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
