// rtw-align's vehicle calibration: the phase delay per frequency (--phase-delay) and the sleeper
// lines (--sleepers), against exact formulas, and on journeys whose ABA lags the rail through a
// frequency-dependent delay, at two speeds and in both directions.
#include <gtest/gtest.h>

#include <cmath>

#include "rtw/align/align.hpp"
#include "rtw/error.hpp"
#include "sine_rail.hpp"

namespace rtw::align {
namespace {

TEST(PhaseDelay, InterpolatesLinearlyAndHoldsBeyondTheEnds) {
  const PhaseDelay d = parse_phase_delay("2:0.001,10:0.003,20:-0.001");
  EXPECT_DOUBLE_EQ(d(1), 0.001);
  EXPECT_DOUBLE_EQ(d(6), 0.002);
  EXPECT_DOUBLE_EQ(d(15), 0.001);
  EXPECT_DOUBLE_EQ(d(100), -0.001);
}

TEST(PhaseDelay, BadTextIsAUsageError) {
  EXPECT_THROW(parse_phase_delay(""), UsageError);
  EXPECT_THROW(parse_phase_delay("2:0.001,2:0.002"), UsageError);  // not increasing
  EXPECT_THROW(parse_phase_delay("2:0.001,1:0.002"), UsageError);
  EXPECT_THROW(parse_phase_delay("2;0.001"), UsageError);
  EXPECT_THROW(parse_phase_delay("2:x"), UsageError);
  EXPECT_THROW(parse_phase_delay("0:0.001"), UsageError);
  EXPECT_THROW(parse_phase_delay("2:1.5"), UsageError);
}

// A tone at each of two frequencies, each moved earlier by its own delay: x(t + tau(f)) exactly
// (the table is flat about each tone, so the window's leakage sees one delay).
TEST(Advance, MovesEachFrequencyEarlierByItsDelay) {
  const double rate = 2667, f1 = 3.1, f2 = 21.7, t1 = 0.004, t2 = 0.0153;
  const PhaseDelay tau = parse_phase_delay("2:0.004,5:0.004,15:0.0153,30:0.0153");
  const int n = 40000;
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i)
    x[i] = std::sin(2 * M_PI * f1 * i / rate) + 0.5 * std::cos(2 * M_PI * f2 * i / rate + 1);
  const Eigen::VectorXd y = advance(x, rate, tau);
  ASSERT_EQ(y.size(), n);
  double worst = 0;
  for (int i = n / 4; i < 3 * n / 4; ++i) {
    const double t = i / rate;
    const double want =
        std::sin(2 * M_PI * f1 * (t + t1)) + 0.5 * std::cos(2 * M_PI * f2 * (t + t2) + 1);
    worst = std::max(worst, std::abs(y[i] - want));
  }
  EXPECT_LT(worst, 2e-3);
}

TEST(SleeperLines, RemovesTheLinesAndKeepsTheRest) {
  const double rate = 500, spacing = 0.6;
  const int n = 100000;  // 200 m
  Eigen::VectorXd lines(n), rest(n);
  for (int i = 0; i < n; ++i) {
    const double x = i / rate;
    lines[i] = std::cos(2 * M_PI * x / spacing) + 0.5 * std::sin(2 * M_PI * 3 * x / spacing + 2);
    rest[i] = std::sin(2 * M_PI * 1.0 * x) + std::cos(2 * M_PI * 4.1 * x + 0.3) +
              std::sin(2 * M_PI * 9.2 * x);
  }
  const Eigen::VectorXd y = remove_sleeper_lines(lines + rest, rate, spacing, 10);
  double worst = 0;
  for (int i = n / 4; i < 3 * n / 4; ++i) worst = std::max(worst, std::abs(y[i] - rest[i]));
  EXPECT_LT(worst, 1e-2);
  // Nothing to remove below the first line.
  EXPECT_EQ(remove_sleeper_lines(rest, rate, spacing, 1.5), rest);
}

// A vehicle whose response delays each frequency by tau(f): the sprung mass near 2-3 Hz and the
// wheel on the track near 20 Hz, like rtw-synth's vehicle (data/calibrate_delay.py).
const char* const kVehicle = "1:0,2.5:0.008,5:0.002,10:0.002,14:0.004,22:0.016,40:0.010,70:0.002";

struct Journey {
  Signal aba, reference;
  double shift = 1.3;
};

// A journey at constant speed v over 60 m (decreasing or not), its reported position off by
// `shift`; each of the rail's sines reaches the ABA tau(f) late, f = v k / (2 pi); plus, if
// `sleeper` > 0, the loaded wheel's dip between sleepers 0.6 m apart (fixed to the track, of
// that amplitude) over rails that have a wave of their own at 0.6 m, which it correlates with.
Journey make_journey(double v, bool decreasing, double sleeper, unsigned seed) {
  test::SineRail left(seed, 25, 2e-4), right(seed + 100, 25, 2e-4);
  if (sleeper > 0)
    for (test::SineRail* r : {&left, &right}) {
      r->wavenumber.push_back(2 * M_PI / 0.6);
      r->amplitude.push_back(5e-5);
      r->phase.push_back(0.3);
    }
  const PhaseDelay tau = parse_phase_delay(kVehicle);
  const double rate = 2667, x0 = decreasing ? 210 : 150, length = 60, dir = decreasing ? -1 : 1;
  const auto n = static_cast<Eigen::Index>(length / v * rate);
  Journey j;
  j.aba.header = Header::make(3, Domain::time, rate);
  j.aba.header.set_channels({"aba_left", "aba_right", "position"}, {"m/s^2", "m/s^2", "m"});
  j.aba.frames.resize(n, 3);
  const double ks = 2 * M_PI / 0.6;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = x0 + dir * v * static_cast<double>(i) / rate;
    int c = 0;
    for (const test::SineRail* r : {&left, &right}) {
      double a = 0;
      for (std::size_t s = 0; s < r->amplitude.size(); ++s) {
        const double k = r->wavenumber[s], lag = dir * v * tau(v * k / (2 * M_PI));
        a -= r->amplitude[s] * k * k * v * v * std::sin(k * (x - lag) + r->phase[s]);
      }
      a -= sleeper * ks * ks * v * v * std::cos(ks * (x - dir * v * tau(v / 0.6)));
      j.aba.frames(i, c++) = a;
    }
    j.aba.frames(i, 2) = x + j.shift;
  }
  const double spacing = 0.002;
  const auto m = static_cast<Eigen::Index>(400 / spacing);
  j.reference.header = Header::make(2, Domain::space, 1 / spacing);
  j.reference.header.set_channels({"profile_left", "profile_right"}, {"m", "m"});
  j.reference.frames.resize(m, 2);
  for (Eigen::Index i = 0; i < m; ++i)
    j.reference.frames(i, 0) = left.height(i * spacing),
                          j.reference.frames(i, 1) = right.height(i * spacing);
  return j;
}

class VehicleLag : public ::testing::TestWithParam<std::tuple<double, bool>> {};

// The calibrated phase delay puts the shift right at both speeds and in both directions; no
// delay, or one constant delay, leaves the speed-dependent lag in it.
TEST_P(VehicleLag, PhaseDelayRecoversTheShiftWhereNoConstantDelayCan) {
  const auto [v, decreasing] = GetParam();
  const Journey j = make_journey(v, decreasing, 0, 7);
  AlignReport with, without, constant;
  AlignOptions o{.rigid = true};
  align(j.aba, "aba", j.reference, "ref", o, without);
  o.delay = 0.0065;  // the best single delay for both speeds is off for each
  align(j.aba, "aba", j.reference, "ref", o, constant);
  o.delay = 0;
  o.phase_delay = parse_phase_delay(kVehicle);
  align(j.aba, "aba", j.reference, "ref", o, with);
  EXPECT_NEAR(with.shift_m, j.shift, 1.5e-3);
  EXPECT_GT(std::abs(without.shift_m - j.shift), 10e-3);
  EXPECT_GT(std::abs(constant.shift_m - j.shift), 4e-3);
  // The drift mode on the same journey: the curve within 3 mm RMS of the shift (6 m windows of
  // 25 sines; a window's shift is noisier than the whole journey's).
  o.rigid = false;
  AlignReport drift;
  align(j.aba, "aba", j.reference, "ref", o, drift);
  ASSERT_EQ(drift.mode, "drift");
  double sum = 0;
  for (double c : drift.pairs[0].drift.curve.values) sum += (c - j.shift) * (c - j.shift);
  EXPECT_LT(std::sqrt(sum / static_cast<double>(drift.pairs[0].drift.curve.values.size())), 3e-3);
  EXPECT_NE(with.json().find("\"phase_delay\": [{\"frequency_hz\": 1, \"delay_s\": 0}"),
            std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(SpeedsAndDirections, VehicleLag,
                         ::testing::Combine(::testing::Values(3.3, 7.0), ::testing::Bool()));

// The wheel's dip between sleepers (a track-fixed line the trolley does not see) biases the
// shift; notched out, the shift is right again.
TEST(SleeperLines, NotchedOutTheyNoLongerBiasTheShift) {
  for (bool decreasing : {false, true}) {
    const Journey j = make_journey(7.0, decreasing, 1e-4, 9);
    AlignOptions o{.rigid = true};
    o.phase_delay = parse_phase_delay(kVehicle);
    AlignReport with, without;
    align(j.aba, "aba", j.reference, "ref", o, without);
    o.sleepers = 0.6;
    align(j.aba, "aba", j.reference, "ref", o, with);
    EXPECT_NEAR(with.shift_m, j.shift, 1.5e-3) << decreasing;
    EXPECT_GT(std::abs(without.shift_m - j.shift), 2 * std::abs(with.shift_m - j.shift))
        << decreasing << " " << without.shift_m;
    EXPECT_NE(with.json().find("\"sleeper_spacing_m\": 0.6"), std::string::npos);
  }
}

TEST(Align, DelayAndPhaseDelayTogetherAreRefused) {
  const Journey j = make_journey(5.0, false, 0, 3);
  AlignOptions o{.delay = 0.005};
  o.phase_delay = parse_phase_delay("2:0.001");
  AlignReport r;
  EXPECT_THROW(align(j.aba, "aba", j.reference, "ref", o, r), UsageError);
}

}  // namespace
}  // namespace rtw::align
