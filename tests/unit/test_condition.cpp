// The condition concern: roughness levels against exact sines and rtw-synth's ISO 3095
// roughness, the defect detector against defects drawn by rtw-synth's own shapes, the ABA route
// against the exact curvature of a sine, and the fusion of journeys.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "rtw/condition/defects.hpp"
#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::condition {
namespace {

constexpr double kPi = std::numbers::pi;

TrackProfile sampled(double length, double spacing, const std::function<double(double)>& z) {
  TrackProfile p;
  p.spacing = p.sample_distance = spacing;
  p.z.resize(std::lround(length / spacing));
  for (Eigen::Index i = 0; i < p.z.size(); ++i) p.z[i] = z(p.x(i));
  return p;
}

std::size_t band_of(double wavelength) {
  const auto bands = roughness_bands();
  for (std::size_t b = 0; b < bands.size(); ++b)
    if (wavelength <= bands[b].longest && wavelength > bands[b].shortest) return b;
  return bands.size();
}

// A sine of amplitude A has the mean square A^2 / 2: level 20 log10(A / sqrt 2 / 1 um), in the
// band that holds its wavelength, and nothing of note elsewhere.
TEST(Roughness, ASineLandsInItsBandAtItsLevel) {
  for (double wavelength : {0.1, 0.09, 0.0315, 0.25, 0.0065}) {
    const double a = 10e-6;
    const auto p =
        sampled(60, 5e-4, [&](double x) { return a * std::sin(2 * kPi * x / wavelength + 0.3); });
    const auto s = roughness_spectrum(p, {.section = 20});
    ASSERT_EQ(s.sections.size(), 3u);
    const std::size_t b = band_of(wavelength);
    ASSERT_LT(b, s.bands.size());
    const double want = 20 * std::log10(a / std::sqrt(2.0) / 1e-6);
    for (const auto& sec : s.sections) {
      EXPECT_NEAR(sec.level[static_cast<Eigen::Index>(b)], want, 0.5) << wavelength;
      for (Eigen::Index k = 0; k < sec.level.size(); ++k)
        if (std::abs(k - static_cast<Eigen::Index>(b)) > 1) {
          EXPECT_LT(sec.level[k], want - 30) << k;
        }
    }
  }
}

TEST(Roughness, BandsTheDataCannotResolveAreNaN) {
  auto p = sampled(40, 2e-3, [](double x) { return 1e-6 * std::sin(x); });
  p.sample_distance = 5e-3;  // measured every 5 mm: nothing below 1 cm
  const auto s = roughness_spectrum(p, {.section = 20});
  for (std::size_t b = 0; b < s.bands.size(); ++b)
    EXPECT_EQ(std::isnan(s.all[static_cast<Eigen::Index>(b)]), s.bands[b].shortest < 0.01) << b;
  EXPECT_THROW(roughness_spectrum(p, {.section = 50}), DataError);
}

// rtw-synth's roughness drawn at ISO 3095 + 10 dB comes back within 2 dB in every band.
TEST(Roughness, SynthRoughnessWithin2dBOfItsISO3095Level) {
  synth::Grid g{0, 5e-4, 200000};  // 100 m
  synth::Rng rng(5, 2);
  TrackProfile p;
  p.spacing = p.sample_distance = g.dx;
  p.z = synth::roughness(g, 10, rng);
  const auto s = roughness_spectrum(p, {.section = 20});
  EXPECT_EQ(s.sections.size(), 5u);
  for (std::size_t b = 0; b < s.bands.size(); ++b)
    EXPECT_NEAR(s.all[static_cast<Eigen::Index>(b)], synth::iso3095_levels()[b] + 10, 2.0)
        << s.bands[b].centre;
}

// Defects drawn with rtw-synth's own shapes on a noisy rail, found where they are, with their kind
// and depth; nothing else found.
TEST(Defects, SynthShapesFoundWithKindPositionAndDepth) {
  using synth::Defect;
  std::vector<Defect> truth = {{0, DefectKind::weld, 10, 0.4, 0.3e-3},
                               {0, DefectKind::weld, 20, 0.6, -0.2e-3},
                               {0, DefectKind::dipped_joint, 30, 1.0, 2e-3},
                               {0, DefectKind::squat, 40, 0.03, 0.2e-3},
                               {0, DefectKind::corrugation, 60, 3, 30e-6, 0.05}};
  synth::Rng rng(9, 1);
  TrackProfile p = sampled(80, 2e-3, [&](double x) {
    double z = 2e-6 * rng.normal();
    for (const auto& d : truth) z += d.height(x);
    return z;
  });
  const auto found = detect(p, 0, {});
  ASSERT_EQ(found.size(), truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    SCOPED_TRACE(synth::to_string(truth[i].kind));
    EXPECT_EQ(found[i].kind, truth[i].kind);
    EXPECT_NEAR(found[i].position, truth[i].position, 0.1 * truth[i].length + 0.01);
    EXPECT_NEAR(found[i].depth, truth[i].depth, 0.25 * std::abs(truth[i].depth));
    EXPECT_GT(found[i].confidence, 0.5);
  }
  EXPECT_NEAR(found[4].wavelength, 0.05, 0.005);
}

TEST(Defects, NoiseAloneGivesNothing) {
  synth::Rng rng(10, 1);
  const auto p = sampled(100, 2e-3, [&](double) { return 5e-6 * rng.normal(); });
  EXPECT_TRUE(detect(p, 0, {}).empty());
}

Signal journey(double speed, double duration, double rate, const std::function<double(double)>& z2,
               double shift) {
  const auto n = static_cast<Eigen::Index>(duration * rate);
  Signal s{Header::make(3, Domain::time, rate), Frames(n, 3)};
  s.header.set_channels({"aba_left", "position", "speed"}, {"m/s^2", "m", "m/s"});
  if (shift != 0) s.header.set("align_shift", format_number(shift));
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = speed * static_cast<double>(i) / rate;
    s.frames(i, 0) = speed * speed * z2(x);  // a = v^2 z''(x) at a steady speed
    s.frames(i, 1) = x + shift;
    s.frames(i, 2) = speed;
  }
  return s;
}

// The ABA of a wheel that follows a 1 m sine at 5 m/s, mapped to the track, is the sine again.
TEST(Track, TheAbaRouteRecoversTheProfileOfASine) {
  const double a = 0.2e-3, k = 2 * kPi / 1.0;
  const Signal s = journey(
      5, 8, 2667, [&](double x) { return -a * k * k * std::sin(k * x); }, 1.5);
  const TrackProfile p = track_profile(s, "aba_left", {});
  EXPECT_NEAR(p.start, 0, 1e-9);  // the align_shift is taken off the positions
  double err = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < p.z.size(); ++i)
    if (p.x(i) > 10 && p.x(i) < 30)
      err = std::max(err, std::abs(p.z[i] - a * std::sin(k * p.x(i)))), ++n;
  EXPECT_GT(n, 5000);
  // The drift high-pass at 5 m (order 2, twice, zero-phase) passes a 1 m wave to 0.3 %.
  EXPECT_LT(err, 0.01 * a);
}

// A stream whose positions rtw-align corrected (align_position: corrected) is taken as it is:
// its align_shift is a record, not subtracted again; an older stream's align_shift is.
TEST(Track, CorrectedPositionsAreTakenAsTheyAre) {
  Signal s = journey(
      5, 2, 1000, [](double) { return 0.0; }, 1.5);
  EXPECT_NEAR(track_position(s, "position")[0], 0, 1e-12);
  s.header.set("align_position", "corrected");
  EXPECT_NEAR(track_position(s, "position")[0], 1.5, 1e-12);
  EXPECT_EQ(track_shift(s.header), 0);
}

// position_recorded is a position, never the profile a condition program takes by default.
TEST(Track, TheRecordedPositionIsNoProfile) {
  Header h = Header::make(3, Domain::time, 100);
  h.set_channels({"position", "position_recorded", "estimate"}, {"m", "m", "m"});
  EXPECT_EQ(default_profile_channel(h), "estimate");
}

TEST(Track, ChannelsOfTheWrongUnitAreRefused) {
  Signal s = journey(
      5, 2, 1000, [](double) { return 0.0; }, 0);
  s.header.set_channels({"aba_left", "position", "speed"}, {"V", "m", "m/s"});
  EXPECT_THROW(track_profile(s, "aba_left", {}), DataError);
  EXPECT_THROW(track_profile(s, "nope", {}), DataError);
}

TEST(Fuse, OnePlaceSeenThriceIsOneDefectWithHigherConfidence) {
  auto det = [](double x, double c, DefectKind k = DefectKind::weld) {
    Detection d;
    d.position = x, d.confidence = c, d.kind = k, d.length = 0.3, d.depth = x * 1e-5;
    return d;
  };
  std::vector<JourneyDefects> j(3);
  for (auto& e : j) e.lo[0] = 0, e.hi[0] = 100;
  j[0].defects = {det(10.0, 0.5), det(50, 0.6)};
  j[1].defects = {det(10.2, 0.5, DefectKind::squat)};
  j[2].defects = {det(9.9, 0.5)};
  const auto f = fuse(j, 0.3);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_NEAR(f[0].position, (10.0 + 10.2 + 9.9) / 3, 1e-12);
  EXPECT_NEAR(f[0].confidence, 1 - 0.125, 1e-12);
  EXPECT_EQ(f[0].kind, DefectKind::weld);   // two of three
  EXPECT_NEAR(f[0].depth, 10.0e-5, 1e-15);  // the median
  EXPECT_EQ(f[0].journeys, 3);
  EXPECT_EQ(f[0].passes, 3);
  EXPECT_EQ(f[1].journeys, 1);
  EXPECT_EQ(f[1].passes, 3);
  EXPECT_NEAR(f[1].confidence, 0.6, 1e-12);
  // Beyond the tolerance they stay apart.
  j[1].defects = {det(10.5, 0.5)};
  EXPECT_EQ(fuse(j, 0.3).size(), 3u);
}

TEST(Marks, TheDepthOverTheDefectsExtentOnItsRail) {
  // Positions 0..10 m every 0.1 m (0.25 m more before the align_shift), aba_left and
  // aba_right searched: defect_left and defect_right appended.
  Signal s{Header::make(3, Domain::time, 10), Frames(101, 3)};
  s.header.set_channels({"aba_left", "aba_right", "position"}, {"m/s^2", "m/s^2", "m"});
  s.header.set("align_shift", "0.25");
  s.frames.setZero();
  s.frames.col(2) = Eigen::VectorXd::LinSpaced(101, 0, 10).array() + 0.25;
  Detection d;
  d.position = 5, d.length = 1, d.depth = 2e-3;
  const Signal m = with_marks(s, {d}, {});
  ASSERT_EQ(m.frames.cols(), 5);
  EXPECT_EQ(m.header.names()[3], "defect_left");
  EXPECT_EQ(m.header.names()[4], "defect_right");
  EXPECT_EQ(m.frames(44, 3), 0);
  EXPECT_EQ(m.frames(45, 3), 2e-3);
  EXPECT_EQ(m.frames(55, 3), 2e-3);
  EXPECT_EQ(m.frames(56, 3), 0);
  EXPECT_EQ(m.frames.col(4).cwiseAbs().maxCoeff(), 0);
  EXPECT_TRUE(m.frames.leftCols(3) == s.frames);
}

}  // namespace
}  // namespace rtw::condition
