// Track-geometry indices (rtw/condition/indices.hpp) against exact answers: a sine's RMS and
// peak in its band, a circle's and a sine's chord versines, a sine's peak-to-valley in its
// reprofiling band, and the bands a speed carries.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "rtw/condition/indices.hpp"
#include "rtw/error.hpp"

namespace rtw::condition {
namespace {

constexpr double kPi = std::numbers::pi;

// z = amplitude sin(2 pi x / wavelength) on [0, length) every `spacing` m.
TrackProfile sine(double amplitude, double wavelength, double length, double spacing) {
  TrackProfile p;
  p.spacing = spacing, p.sample_distance = spacing;
  const auto n = static_cast<Eigen::Index>(std::llround(length / spacing));
  p.z.resize(n);
  for (Eigen::Index i = 0; i < n; ++i)
    p.z[i] = amplitude * std::sin(2 * kPi * static_cast<double>(i) * spacing / wavelength);
  return p;
}

int column(const TrackIndices& t, const std::string& band) {
  for (std::size_t j = 0; j < t.level.size(); ++j)
    if (t.level[j].name == band) return static_cast<int>(j);
  return -1;
}

TEST(Indices, SineHasItsRmsAndPeakInItsBand) {
  // 1 mm at 1.7 m (the geometric middle of 1-3 m) over 200 m, 1 cm grid, no speed: every band
  // up to the section's 50 m carried. The middle sections are away from the filter's ends.
  const TrackProfile p = sine(1e-3, 1.7, 200, 0.01);
  IndexOptions o;
  o.section = 50;
  const TrackIndices t = track_indices(p, o);
  ASSERT_EQ(t.sections.size(), 4u);
  const int b = column(t, "1-3m"), below = column(t, "0.3-1m"), above = column(t, "3-25m");
  for (std::size_t k = 1; k < 3; ++k) {
    const SectionIndices& s = t.sections[k];
    // The zero-phase band-pass has its gain 1 at the band's geometric centre (1.73 m; at 1.7 m
    // 1 - 1e-6); a band next to it passes 0.04 (0.3-1 m) and 0.07 (3-25 m) of the amplitude.
    EXPECT_NEAR(s.rms[b] / (1e-3 / std::sqrt(2.0)), 1, 0.01) << k;
    EXPECT_NEAR(s.peak[b] / 1e-3, 1, 0.01) << k;
    EXPECT_LT(s.rms[below], 0.25 * s.rms[b]) << k;
    EXPECT_LT(s.rms[above], 0.25 * s.rms[b]) << k;
    // The largest sample is within half a grid step of the crest.
    EXPECT_NEAR(s.isolated_peak, 1e-3, 1e-3 * (1 - std::cos(kPi * 0.01 / 1.7))) << k;
  }
}

TEST(Indices, VersineOfACircleAndOfASine) {
  // A circle of radius R = 1 km about its lowest point over 10 m: its mid-chord offset is
  // -(R - sqrt(R^2 - L^2 / 4)) = -L^2 / (8 R) to L^4 / (128 R^3) (6e-10 m at 3 m).
  TrackProfile c;
  c.spacing = 0.001, c.sample_distance = 0.001;
  c.z.resize(10001);
  const double R = 1000;
  for (Eigen::Index i = 0; i < c.z.size(); ++i) {
    const double x = -5 + 0.001 * static_cast<double>(i);
    c.z[i] = R - std::sqrt(R * R - x * x);
  }
  for (double L : {1.0, 3.0}) {
    const Eigen::VectorXd v = versine(c, L);
    const Eigen::Index mid = c.z.size() / 2;
    EXPECT_NEAR(v[mid], -(R - std::sqrt(R * R - L * L / 4)), 1e-12) << L;
    EXPECT_NEAR(v[mid], -L * L / (8 * R), 1e-9) << L;
    EXPECT_TRUE(std::isnan(v[0]) && std::isnan(v[c.z.size() - 1]));
  }
  // A sine: the versine is the sine times 1 - cos(pi L / w); its largest |value| in a section
  // is A (1 - cos(pi L / w)).
  const TrackProfile s = sine(0.5e-3, 4, 100, 0.005);
  IndexOptions o;
  o.section = 50;
  o.chords = {1, 3};
  const TrackIndices t = track_indices(s, o);
  for (std::size_t j = 0; j < 2; ++j) {
    const double L = o.chords[j], want = 0.5e-3 * (1 - std::cos(kPi * L / 4));
    for (const auto& sec : t.sections) EXPECT_NEAR(sec.versine[j], want, 1e-3 * want) << L;
  }
}

TEST(Indices, PeakToValleyOfASineInItsReprofilingBand) {
  // 20 um at 5.5 cm (the geometric middle of 30-100 mm, 5.48 cm) on a 0.5 mm grid.
  const TrackProfile p = sine(20e-6, 0.0548, 40, 0.0005);
  IndexOptions o;
  o.section = 10;
  const TrackIndices t = track_indices(p, o);
  ASSERT_EQ(t.reprofiling[1].name, "30-100mm");
  for (std::size_t k = 1; k + 1 < t.sections.size(); ++k) {
    EXPECT_NEAR(t.sections[k].peak_to_valley[1] / 40e-6, 1, 0.01) << k;
    EXPECT_LT(t.sections[k].peak_to_valley[0], 0.3 * 40e-6) << k;
  }
}

TEST(Indices, ASectionCarriesOnlyWhatItsSpeedAndBandAllow) {
  // At 5 m/s with the 1-1000 Hz band: wavelengths 5 mm to 5 m. The 1-3 m band is written,
  // 3-25 m is not; the 3 m chord is, the 10 m chord is not; 10-30 mm is (5 mm < 10 mm).
  TrackProfile p = sine(1e-3, 1.7, 60, 0.001);
  p.speed = Eigen::VectorXd::Constant(p.z.size(), 5);
  p.speed.head(10000).setConstant(8);  // faster over the first 10 m: shortest 8 mm there
  IndexOptions o;
  o.section = 20;
  const TrackIndices t = track_indices(p, o);
  ASSERT_EQ(t.sections.size(), 3u);
  const SectionIndices& s = t.sections[1];
  EXPECT_DOUBLE_EQ(s.longest, 5);
  EXPECT_DOUBLE_EQ(s.shortest, 0.005);
  EXPECT_DOUBLE_EQ(s.speed_min, 5);
  EXPECT_TRUE(std::isfinite(s.rms[column(t, "1-3m")]));
  EXPECT_TRUE(std::isnan(s.rms[column(t, "3-25m")]));
  EXPECT_TRUE(std::isfinite(s.versine[1]));  // 3 m
  EXPECT_TRUE(std::isnan(s.versine[2]));     // 10 m
  EXPECT_TRUE(std::isfinite(s.peak_to_valley[0]));
  EXPECT_DOUBLE_EQ(t.sections[0].shortest, 0.008);
  EXPECT_DOUBLE_EQ(t.sections[0].speed_max, 8);
  // The CSV: a cell not carried is empty, values in mm.
  const std::string csv = indices_csv(t);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "start_m,end_m,speed_min,speed_max,shortest_m,longest_m,rms_0.3-1m_mm,peak_0.3-1m_mm,"
            "rms_1-3m_mm,peak_1-3m_mm,rms_3-25m_mm,peak_3-25m_mm,rms_25-70m_mm,peak_25-70m_mm,"
            "rms_70-150m_mm,peak_70-150m_mm,versine_1m_mm,versine_3m_mm,versine_10m_mm,"
            "ptv_10-30mm_mm,ptv_30-100mm_mm,ptv_100-300mm_mm,ptv_300-1000mm_mm,isolated_peak_mm");
  EXPECT_NE(csv.find("\n20,40,5,5,0.005,5,"), std::string::npos) << csv;
}

TEST(Indices, ASectionWithAnInvalidSampleIsLeftOut) {
  TrackProfile p = sine(1e-3, 1.7, 60, 0.01);
  p.valid = Eigen::VectorXd::Ones(p.z.size());
  p.valid[2500] = 0;  // 25 m: in the second 20 m section
  IndexOptions o;
  o.section = 20;
  const TrackIndices t = track_indices(p, o);
  ASSERT_EQ(t.sections.size(), 2u);
  EXPECT_EQ(t.left_out, 1);
  EXPECT_EQ(t.sections[0].start, 0);
  EXPECT_EQ(t.sections[1].start, 40);
  p.valid.setZero();
  EXPECT_THROW(track_indices(p, o), DataError);
}

TEST(Indices, BadOptionsAndShortProfiles) {
  const TrackProfile p = sine(1e-3, 1.7, 10, 0.01);
  IndexOptions o;
  o.section = 20;
  EXPECT_THROW(track_indices(p, o), DataError);  // no whole section
  o.section = 0;
  EXPECT_THROW(track_indices(p, o), UsageError);
  o.section = 5;
  o.chords = {-1};
  EXPECT_THROW(track_indices(p, o), UsageError);
  o.chords = {1};
  o.band_low = 2000;
  EXPECT_THROW(track_indices(p, o), UsageError);
}

}  // namespace
}  // namespace rtw::condition
