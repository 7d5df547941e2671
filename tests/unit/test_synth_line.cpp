// Tests of rtw-synth --line: the tiled track against today's one-FFT generator and the formulas
// (spectrum, coherence, roughness levels), tiles independent of the order they are asked for,
// the defects where listed, the journey's motion (monotone, stops, the line's end), the segments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <unsupported/Eigen/FFT>

#include "rtw/synth/line.hpp"
#include "rtw/synth/synth.hpp"
#include "synth_test_util.hpp"

namespace rtw::synth {
namespace {

using test::db;
using test::welch;

constexpr double kPi = std::numbers::pi;

// Mean of G(f) over [f_lo, f_hi).
double band_mean(const std::vector<std::complex<double>>& g, double df, double f_lo, double f_hi) {
  double s = 0;
  int m = 0;
  for (std::size_t k = 1; k < g.size(); ++k) {
    const double f = static_cast<double>(k) * df;
    if (f >= f_lo && f < f_hi) s += g[k].real(), ++m;
  }
  return m ? s / m : 0;
}

// The irregularity of 16 tiles of the line (about 1.6 km, every 100th truth sample: 5 cm, far
// finer than its 0.5 m shortest wavelength) against today's generator (one FFT over the same
// length) and against S(W): octave bands from 64 m to 0.5 m.
TEST(LineProfile, IrregularitySpectrumMatchesTodaysGenerator) {
  const int step = 100;
  const Eigen::Index n = 16 * LineProfile::kStride / step;
  const double dx = LineProfile::dx() * step;
  {  // the high class differs by A_v only
    const TrackClass c = TrackClass::low;
    LineProfile line(3, c, 0);
    Eigen::VectorXd l(n), r(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto p = line.at(i * step);
      l[i] = p.irregularity[0], r[i] = p.irregularity[1];
    }
    Rng rng(3, 1);
    const GermanSpectrum s = GermanSpectrum::of(c);
    const auto today = irregularity(Grid{0, dx, n}, s, 0.5, LineProfile::kLambdaMax, 3.0, rng);
    const int seg = 2048;  // 102.4 m
    const double df = 1 / (seg * dx);
    const auto gl = welch(l, l, dx, seg), gr = welch(r, r, dx, seg), glr = welch(l, r, dx, seg);
    const auto gt = welch(today.left, today.left, dx, seg);
    double worst_today = 0, worst_s = 0;
    for (double lambda_hi = 64; lambda_hi >= 1.0; lambda_hi /= 2) {
      const double f_lo = 1 / lambda_hi, f_hi = 2 / lambda_hi;
      const double line_l = band_mean(gl, df, f_lo, f_hi), line_r = band_mean(gr, df, f_lo, f_hi),
                   ref = band_mean(gt, df, f_lo, f_hi);
      double want = 0;
      int m = 0;
      for (std::size_t k = 1; k < gl.size(); ++k) {
        const double f = static_cast<double>(k) * df;
        if (f >= f_lo && f < f_hi) want += 2 * kPi * s(2 * kPi * f), ++m;
      }
      want /= m;
      EXPECT_NEAR(db(line_l / ref), 0, 1.0) << "left vs today, octave below " << lambda_hi << " m";
      EXPECT_NEAR(db(line_r / ref), 0, 1.0) << "right vs today, octave below " << lambda_hi;
      EXPECT_NEAR(db(line_l / want), 0, 1.5) << "left vs S(W), octave below " << lambda_hi;
      worst_today = std::max({worst_today, std::abs(db(line_l / ref)), std::abs(db(line_r / ref))});
      worst_s = std::max(worst_s, std::abs(db(line_l / want)));
    }
    // The measured margins, for docs/synth.md.
    std::printf(
        "track %s: octaves 64-0.5 m, line vs today's generator within %.2f dB, vs S(W) "
        "within %.2f dB\n",
        c == TrackClass::low ? "low" : "high", worst_today, worst_s);
    for (double lambda : {20.0, 3.0, 1.0}) {
      const int k0 = static_cast<int>(std::lround(1 / (lambda * df)));
      std::complex<double> xy = 0;
      double xx = 0, yy = 0;
      for (int k = k0 - 3; k <= k0 + 3; ++k) xy += glr[k], xx += gl[k].real(), yy += gr[k].real();
      const double coh = std::norm(xy) / (xx * yy), w = 2 * kPi / lambda, w0 = 2 * kPi / 3.0;
      EXPECT_NEAR(coh, std::exp(-(w / w0) * (w / w0)), 0.15) << "coherence at " << lambda << " m";
    }
  }
}

// Roughness third-octave levels over 4 tiles (crossing three cross-fades) within 1.5 dB of
// ISO 3095 + offset, as the segment generator's.
TEST(LineProfile, RoughnessThirdOctaveLevels) {
  LineProfile line(5, TrackClass::low, 6);
  const Eigen::Index n = 4 * LineProfile::kStride;
  Eigen::VectorXd z(n);
  for (Eigen::Index i = 0; i < n; ++i) z[i] = line.at(i).roughness[0];
  const int seg = 1 << 14;  // 8.2 m
  const double dx = LineProfile::dx(), df = 1 / (seg * dx);
  const auto g = welch(z, z, dx, seg);
  const auto& levels = iso3095_levels();
  double worst = 0;
  for (std::size_t b = 0; b < levels.size(); ++b) {
    const double centre = std::pow(10.0, -(4.0 + static_cast<double>(b)) / 10.0);
    const double f_lo = std::pow(10.0, -0.05) / centre, f_hi = std::pow(10.0, 0.05) / centre;
    double power = 0;
    for (std::size_t k = 1; k < g.size(); ++k) {
      const double f = static_cast<double>(k) * df;
      if (f >= f_lo && f < f_hi) power += g[k].real() * df;
    }
    const double level = 10 * std::log10(power / 1e-12);
    EXPECT_NEAR(level, levels[b] + 6, 1.5) << "band " << centre << " m";
    worst = std::max(worst, std::abs(level - levels[b] - 6));
  }
  std::printf("roughness: third-octave levels within %.2f dB of ISO 3095 + 6 dB\n", worst);
}

// A sample does not depend on which tiles were generated before it.
TEST(LineProfile, SamplesIndependentOfTheOrderOfRequests) {
  LineProfile a(9, TrackClass::low, 0), b(9, TrackClass::low, 0);
  const Eigen::Index n = LineProfile::kStride, stride = 997;
  std::vector<double> fwd;
  for (Eigen::Index i = -LineProfile::kStride; i < n; i += stride)
    fwd.push_back(a.at(i).profile[1]);
  std::size_t k = fwd.size();
  for (Eigen::Index i = -LineProfile::kStride + stride * static_cast<Eigen::Index>(k - 1);
       i >= -LineProfile::kStride; i -= stride)
    EXPECT_EQ(b.at(i).profile[1], fwd[--k]) << i;
  LineProfile other(10, TrackClass::low, 0);
  EXPECT_NE(other.at(12345).profile[0], a.at(12345).profile[0]);
}

// Defects: listed inside the part of their tile that no other tile shares, and the defect
// component is the sum of the listed shapes.
TEST(LineProfile, DefectsWhereListed) {
  LineProfile line(4, TrackClass::low, 0);
  const double dx = LineProfile::dx();
  for (std::int64_t k = 0; k < 3; ++k) {
    const auto list = line.tile_defects(k);
    ASSERT_FALSE(list.empty());
    const double lo = static_cast<double>(k * LineProfile::kStride + LineProfile::kOverlap) * dx,
                 hi = static_cast<double>((k + 1) * LineProfile::kStride) * dx;
    for (const auto& d : list) {
      EXPECT_GE(d.position - d.length / 2, lo);
      EXPECT_LE(d.position + d.length / 2, hi);
    }
    for (Eigen::Index i = k * LineProfile::kStride; i < (k + 1) * LineProfile::kStride; i += 7) {
      const double x = static_cast<double>(i) * dx;
      double want[2] = {0, 0};
      for (const auto& d : list) want[d.rail] += d.height(x);
      const auto p = line.at(i);
      EXPECT_NEAR(p.defects[0], want[0], 1e-12) << x;
      EXPECT_NEAR(p.defects[1], want[1], 1e-12) << x;
    }
  }
}

// The journey: positions never decrease, it stands still at every station for its dwell, the
// acceleration stays within the plan's limits, and it ends at rest at the line's end.
TEST(LineMotion, MonotoneWithStopsToTheEnd) {
  const double rate = 1000, line = 6000;
  const LinePlan plan = plan_line(2, line);
  ASSERT_GE(plan.stations.size(), 2u);
  EXPECT_EQ(plan.stations.back(), line);
  LineMotion motion(plan, rate);
  double x, v, last_x = 0, last_v = 0, max_v = 0;
  long still = 0, stops = 0;
  std::vector<double> stop_at;
  while (motion.next(x, v)) {
    ASSERT_GE(x, last_x);
    EXPECT_LE((v - last_v) * rate, 0.8 + 1e-9);
    EXPECT_GE((v - last_v) * rate, -1.0 - 1e-9);
    if (v == 0) {
      if (++still == static_cast<long>(10 * rate)) ++stops, stop_at.push_back(x);
    } else {
      still = 0;
    }
    max_v = std::max(max_v, v);
    last_x = x, last_v = v;
  }
  EXPECT_EQ(v, 0);
  EXPECT_NEAR(last_x, line, 1.0);
  ASSERT_EQ(stops, static_cast<long>(plan.stations.size()) - 1);  // every intermediate station
  for (std::size_t k = 0; k < stop_at.size(); ++k)
    EXPECT_NEAR(stop_at[k], plan.stations[k], 1.0) << "station " << k + 1;
  EXPECT_LE(max_v, 40 / 3.6 * 1.05 * 1.05);
}

TEST(LineSegments, DocumentedPositions) {
  const auto a = line_segments(500);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].start, 150);
  EXPECT_EQ(a[0].length, 200);
  const auto b = line_segments(24000);
  ASSERT_EQ(b.size(), 6u);
  const double lengths[6] = {200, 500, 100, 200, 500, 100};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(b[k].id, k + 1);
    EXPECT_EQ(b[k].length, lengths[k]);
    EXPECT_EQ(b[k].start, 4000 * k + 2000 - lengths[k] / 2);
  }
  EXPECT_EQ(line_segments(200)[0].length, 100);
}

}  // namespace
}  // namespace rtw::synth
