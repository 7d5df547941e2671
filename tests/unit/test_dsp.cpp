// dsp against SciPy: golden vectors from tools/dev/make_golden_dsp.py (tests/data/dsp/cases.txt).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/dsp/resample.hpp"
#include "rtw/error.hpp"

using namespace rtw::dsp;
using Eigen::Index;
using Eigen::VectorXd;

namespace {

const std::string kDir = std::string(RTW_TEST_DATA) + "/dsp/";

VectorXd read_f64(const std::string& name) {
  std::ifstream in(kDir + name, std::ios::binary);
  EXPECT_TRUE(in.good()) << name;
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  VectorXd v(bytes.size() / 8);
  std::memcpy(v.data(), bytes.data(), v.size() * 8);
  return v;
}

std::vector<std::vector<std::string>> cases(const std::string& kind) {
  std::ifstream in(kDir + "cases.txt");
  std::vector<std::vector<std::string>> out;
  for (std::string line; std::getline(in, line);) {
    std::istringstream ss(line);
    std::vector<std::string> w;
    for (std::string t; ss >> t;) w.push_back(t);
    if (!w.empty() && w[0] == kind) out.push_back(w);
  }
  return out;
}

// The same generators as tools/dev/make_golden_dsp.py.
VectorXd splitmix(uint64_t seed, Index n) {
  VectorXd v(n);
  uint64_t s = seed;
  for (Index i = 0; i < n; ++i) {
    s += 0x9E3779B97F4A7C15ull;
    uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z = z ^ (z >> 31);
    v(i) = static_cast<double>(z >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  }
  return v;
}

VectorXd signal(const std::string& kind, Index n, double rate, uint64_t seed) {
  if (kind == "random") return splitmix(seed, n);
  VectorXd v(n);
  if (kind == "chirp") {
    const double f0 = 0.5, f1 = 0.45 * rate, T = static_cast<double>(n) / rate;
    for (Index i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / rate;
      v(i) = std::sin(2 * M_PI * (f0 * t + (f1 - f0) * t * t / (2 * T)));
    }
    return v;
  }
  v = splitmix(seed, n);
  for (Index i = 0; i < n; ++i)
    v(i) = v(i) + 3.0 + 2.0 * static_cast<double>(i) / static_cast<double>(n);
  return v;
}

double peak(const VectorXd& v) {
  return v.size() ? v.cwiseAbs().maxCoeff() : 0.0;
}
double max_err(const VectorXd& a, const VectorXd& b) {
  EXPECT_EQ(a.size(), b.size());
  if (a.size() != b.size()) return INFINITY;
  return a.size() ? (a - b).cwiseAbs().maxCoeff() : 0.0;
}

std::vector<double> split_doubles(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');) v.push_back(std::stod(t));
  return v;
}

// Feeds x to a ZeroPhaseFilter in uneven chunks, collecting the output as it comes.
VectorXd stream_filtfilt(const Sos& sos, const VectorXd& x, ZeroPhaseFilter::Options o,
                         Index chunk) {
  ZeroPhaseFilter f(sos, 1, o);
  VectorXd y(0);
  auto append = [&](const Eigen::MatrixXd& m) {
    VectorXd r(y.size() + m.rows());
    r << y, m.col(0);
    y = r;
  };
  for (Index i = 0; i < x.size();) {
    const Index n = std::min(chunk + (i % 7), x.size() - i);
    append(f.push(x.segment(i, n)));
    i += n;
  }
  append(f.finish());
  return y;
}

}  // namespace

TEST(DspFilter, MatchesScipyButterAndSosfiltfilt) {
  auto cs = cases("filter");
  ASSERT_GE(cs.size(), 30u);
  for (const auto& w : cs) {
    SCOPED_TRACE(w[1] + " " + w[2] + " " + w[3] + " rate " + w[4] + " n " + w[6] + " pad " + w[8]);
    const int order = std::stoi(w[1]);
    const double rate = std::stod(w[4]);
    const Index n = std::stol(w[6]);
    const Sos sos = design_butterworth(order, parse_band_type(w[2]), split_doubles(w[3]), rate);
    const VectorXd want_sos = read_f64(w[11]);
    ASSERT_EQ(sos.size(), want_sos.size());
    const VectorXd got_sos = Eigen::Map<const VectorXd>(sos.data(), sos.size());
    EXPECT_LE(max_err(got_sos, want_sos), 1e-12 * peak(want_sos));
    const VectorXd x = signal(w[5], n, rate, std::stoull(w[7]));
    const VectorXd want = read_f64(w[12]);
    const double tol = 1e-9 * peak(want);
    if (w[10] == "1") {
      EXPECT_LE(max_err(sosfilt(sos, x), want), tol);
      CausalFilter cf(sos, 1);
      Eigen::MatrixXd a = x.head(n / 3), b = x.tail(n - n / 3);
      cf.process(a);
      cf.process(b);
      VectorXd y(n);
      y << a.col(0), b.col(0);
      EXPECT_LE(max_err(y, want), tol);
      continue;
    }
    PadOptions pad{parse_pad_type(w[8]), std::stoi(w[9])};
    EXPECT_LE(max_err(filtfilt(sos, x, pad), want), tol);
    // Streaming in small blocks (many blocks even for these short signals).
    ZeroPhaseFilter::Options o;
    o.pad = pad;
    o.block = 37;
    o.threads = 2;
    EXPECT_LE(max_err(stream_filtfilt(sos, x, o, 50), want), tol);
  }
}

TEST(DspFilter, DefaultPadlenIsScipys) {
  // Two sections: 3 * (2 * 2 + 1) = 15; order 3 low-pass has one first-order section: 3 * (5 - 1).
  EXPECT_EQ(default_padlen(design_butterworth(2, BandType::bandpass, {1, 1000}, 20625)), 15);
  EXPECT_EQ(default_padlen(design_butterworth(3, BandType::lowpass, {100}, 2667)), 12);
  EXPECT_EQ(default_padlen(design_butterworth(1, BandType::highpass, {1}, 500)), 6);
}

TEST(DspFilter, RefusesBadDesigns) {
  EXPECT_THROW(design_butterworth(0, BandType::lowpass, {10}, 100), rtw::UsageError);
  EXPECT_THROW(design_butterworth(21, BandType::lowpass, {10}, 100), rtw::UsageError);
  EXPECT_THROW(design_butterworth(2, BandType::lowpass, {50}, 100), rtw::UsageError);
  EXPECT_THROW(design_butterworth(2, BandType::lowpass, {0}, 100), rtw::UsageError);
  EXPECT_THROW(design_butterworth(2, BandType::bandpass, {20, 10}, 100), rtw::UsageError);
  EXPECT_THROW(design_butterworth(2, BandType::bandpass, {10, 10}, 100), rtw::UsageError);
  EXPECT_THROW(design_butterworth(2, BandType::bandpass, {10}, 100), rtw::UsageError);
}

TEST(DspFilter, RefusesSignalsNotLongerThanPadlen) {
  const Sos sos = design_butterworth(2, BandType::bandpass, {1, 1000}, 20625);
  EXPECT_THROW(filtfilt(sos, VectorXd::Ones(15)), rtw::DataError);
  EXPECT_NO_THROW(filtfilt(sos, VectorXd::Ones(16)));
  ZeroPhaseFilter f(sos, 1);
  f.push(VectorXd::Ones(15));
  EXPECT_THROW(f.finish(), rtw::DataError);
}

// The memory requirement: long blocks with overlaps give the whole-signal result to 1e-12.
TEST(DspFilter, BlocksEqualWholeSignalOverManyBlocks) {
  const Sos sos = design_butterworth(2, BandType::bandpass, {1, 1000}, 20625);
  const Index n = 1500000;
  VectorXd x = splitmix(7, n);
  double walk = 0;  // a random walk with offset: slow content the 1 Hz high-pass edge sees
  for (Index i = 0; i < n; ++i) walk += 0.01 * x(i), x(i) += 5 + walk;
  const VectorXd whole = filtfilt(sos, x);
  ZeroPhaseFilter::Options o;
  o.block = 65536;  // 23 blocks of the default overlap
  o.threads = 2;
  ZeroPhaseFilter probe(sos, 1, o);
  EXPECT_GT(probe.overlap(), 100000);
  const VectorXd y = stream_filtfilt(sos, x, o, 100000);
  EXPECT_LE(max_err(y, whole), 1e-12 * peak(whole));
  // All at once with a longer overlap: the last block starts before the samples kept.
  o.overlap = 2 * probe.overlap();
  EXPECT_LE(max_err(stream_filtfilt(sos, x, o, n), whole), 1e-12 * peak(whole));
  // The default block, 2 channels at once, 8 blocks and more.
  const Sos hp = design_butterworth(4, BandType::highpass, {30}, 2667);
  const Index m = 600000;
  Eigen::MatrixXd xx(m, 2);
  xx.col(0) = splitmix(8, m);
  xx.col(1) = signal("drift", m, 2667, 9);
  ZeroPhaseFilter f(hp, 2);
  ASSERT_LT(8 * f.block(), m);
  const Eigen::MatrixXd r = rtw::stage::run_kernel(f, xx, 65536);
  for (int c = 0; c < 2; ++c) {
    const VectorXd w = filtfilt(hp, xx.col(c));
    EXPECT_LE(max_err(r.col(c), w), 1e-12 * peak(w));
  }
}

TEST(DspResample, MatchesScipyResamplePoly) {
  auto cs = cases("resample");
  ASSERT_GE(cs.size(), 8u);
  for (const auto& w : cs) {
    SCOPED_TRACE(w[2] + "/" + w[3] + " n " + w[5] + " beta " + w[7] + " half " + w[8]);
    const long up = std::stol(w[2]), down = std::stol(w[3]);
    const Index n = std::stol(w[5]);
    const VectorXd x = signal(w[4], n, std::stod(w[1]), std::stoull(w[6]));
    ResampleOptions o{std::stod(w[7]), std::stol(w[8])};
    const VectorXd want = read_f64(w[9]);
    const double tol = 1e-9 * peak(want);
    EXPECT_LE(max_err(resample_poly(x, up, down, o), want), tol);
    PolyphaseResampler r(up, down, 1, o, 2);
    EXPECT_LE(max_err(rtw::stage::run_kernel(r, x, 333).col(0), want), tol);
  }
}

TEST(DspResample, Factors) {
  auto r = rational_factor(20625, 2667);
  EXPECT_EQ(r.up, 889);
  EXPECT_EQ(r.down, 6875);
  r = rational_factor(500, 250);
  EXPECT_EQ(r.up, 1);
  EXPECT_EQ(r.down, 2);
  EXPECT_THROW(rational_factor(20625, 2667.123), rtw::UsageError);
  EXPECT_NO_THROW(rational_factor(100000, 1));
  EXPECT_THROW(rational_factor(100001, 1), rtw::UsageError);
  EXPECT_EQ(resample_length(5000, 889, 6875), 647);
}

TEST(DspIntegrate, MatchesScipyTrapezoidAndHighpass) {
  auto cs = cases("integrate");
  ASSERT_GE(cs.size(), 4u);
  for (const auto& w : cs) {
    SCOPED_TRACE(w[1] + " times " + w[3]);
    const double rate = std::stod(w[1]);
    const rtw::Domain d = w[2] == "time" ? rtw::Domain::time : rtw::Domain::space;
    const Index n = std::stol(w[6]);
    const VectorXd x = signal(w[5], n, rate, std::stoull(w[7]));
    IntegrateOptions o;
    o.times = std::stoi(w[3]);
    o.cutoff = std::stod(w[4]);
    const VectorXd want = read_f64(w[8]);
    const double tol = 1e-9 * peak(want);
    EXPECT_LE(max_err(integrate(x, rate, d, o), want), tol);
    Integrator in(rate, d, 1, o, 2);
    EXPECT_LE(max_err(rtw::stage::run_kernel(in, x, 500).col(0), want), tol);
  }
}

TEST(DspIntegrate, TrapezoidOfARampIsExact) {
  // a = t: v = t^2 / 2 exactly under the trapezoidal rule for a linear function.
  VectorXd a(101);
  for (int i = 0; i <= 100; ++i) a(i) = i / 10.0;
  VectorXd v = cumulative_trapezoid(a, 10.0);
  EXPECT_NEAR(v(100), 50.0, 1e-12);
  EXPECT_EQ(v(0), 0.0);
}

TEST(DspIntegrate, Units) {
  EXPECT_EQ(integrated_unit("m/s^2", "s"), "m/s");
  EXPECT_EQ(integrated_unit("m/s", "s"), "m");
  EXPECT_EQ(integrated_unit("m/s2", "s"), "m/s");
  EXPECT_EQ(integrated_unit("-", "s"), "s");
  EXPECT_EQ(integrated_unit("g", "s"), "g*s");
  EXPECT_EQ(integrated_unit("1/m", "m"), "1");
}

TEST(DspDomain, ToSpaceMatchesNumpyInterpAndCubicSpline) {
  auto cs = cases("space");
  ASSERT_GE(cs.size(), 4u);
  for (const auto& w : cs) {
    SCOPED_TRACE(w[1] + " decreasing " + w[6]);
    const Index n = std::stol(w[2]);
    const double rate = std::stod(w[3]), v = std::stod(w[4]);
    const bool decreasing = w[6] == "1";
    VectorXd p(n);
    for (Index i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / rate;
      p(i) = decreasing ? 200.0 - (v * t + 0.3 * std::sin(0.7 * t))
                        : 100.0 + v * t + 0.3 * std::sin(0.7 * t);
    }
    const VectorXd x = splitmix(std::stoull(w[7]), n);
    ToSpaceOptions o;
    o.spacing = std::stod(w[5]);
    o.interp = parse_interp(w[1]);
    SpaceSignal s = to_space(p, x, o);
    EXPECT_NEAR(s.start, std::stod(w[8]), 1e-9);
    EXPECT_LE(max_err(s.values.col(0), read_f64(w[9])), 1e-9 * peak(read_f64(w[9])));
  }
}

TEST(DspDomain, MonotoneRule) {
  VectorXd p(6);
  p << 0.0, 0.001, 0.001, 0.003, 0.005, 0.010;  // a standstill at sample 2 is dropped
  Eigen::MatrixXd x(6, 1);
  x << 0, 1, 99, 3, 5, 10;  // x = 1000 p where kept
  ToSpaceOptions o;
  o.spacing = 0.002;
  SpaceSignal s = to_space(p, x, o);
  EXPECT_EQ(s.kept, 5);
  ASSERT_EQ(s.values.rows(), 6);  // 0, 2, ..., 10 mm
  for (Index i = 0; i < 6; ++i) EXPECT_NEAR(s.values(i, 0), 2.0 * i, 1e-9);
  p(3) = 0.0005;  // moves back
  EXPECT_THROW(to_space(p, x, o), rtw::DataError);
  o.drop_reversals = true;
  EXPECT_EQ(to_space(p, x, o).kept, 4);
}

TEST(DspDomain, ToTimeSamplesAtPositions) {
  Eigen::MatrixXd prof(11, 1);
  for (int i = 0; i <= 10; ++i) prof(i, 0) = 3.0 * (5.0 + i * 0.5);  // 3 * position
  VectorXd pos(4);
  pos << 5.0, 7.25, 6.1, 10.0;
  Eigen::MatrixXd y = to_time(5.0, 2.0, prof, pos, Interp::linear);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(y(i, 0), 3.0 * pos(i), 1e-12);
  y = to_time(5.0, 2.0, prof, pos, Interp::cubic);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(y(i, 0), 3.0 * pos(i), 1e-12);  // exact for a line
  pos(1) = 11;
  EXPECT_THROW(to_time(5.0, 2.0, prof, pos, Interp::linear), rtw::DataError);
  EXPECT_EQ(to_time(5.0, 2.0, prof, pos, Interp::linear, 0.0)(1, 0), 0.0);
}

// The central difference: exact on polynomials of degree times + 1 inside, the odd reflection's
// one-sided difference at the ends, the analytic discrete response on a sine, any block size.
TEST(DspDifferentiate, CentralDifferenceIsExactAndStreams) {
  const double rate = 50;
  const Eigen::Index n = 400;
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0, (n - 1) / rate), quad(n), sine(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    quad[i] = 3 * t[i] * t[i] - t[i] + 2;
    sine[i] = std::sin(2 * M_PI * 7 * t[i]);
  }
  for (Eigen::Index block : {1, 2, 3, 64, 1000}) {
    rtw::dsp::CentralDifference d1(rate, 1, 1), d2(rate, 2, 1), s2(rate, 2, 1);
    const Eigen::VectorXd a = rtw::stage::run_kernel(d1, quad, block).col(0);
    const Eigen::VectorXd b = rtw::stage::run_kernel(d2, quad, block).col(0);
    const Eigen::VectorXd c = rtw::stage::run_kernel(s2, sine, block).col(0);
    ASSERT_EQ(a.size(), n);
    ASSERT_EQ(c.size(), n);
    for (Eigen::Index i = 1; i + 1 < n; ++i) {
      EXPECT_NEAR(a[i], 6 * t[i] - 1, 1e-9);
      EXPECT_NEAR(b[i], 6, 1e-8);
      const double w = 2 * M_PI * 7 / rate;
      EXPECT_NEAR(c[i], -std::pow(2 * std::sin(w / 2) * rate, 2) * sine[i], 1e-8);
    }
    EXPECT_NEAR(a[0], (quad[1] - quad[0]) * rate, 1e-9);
    EXPECT_NEAR(a[n - 1], (quad[n - 1] - quad[n - 2]) * rate, 1e-9);
    EXPECT_EQ(b[0], 0);
    EXPECT_NEAR(b[n - 1], 0, 1e-9);
  }
  for (Eigen::Index len : {0, 1, 2}) {
    rtw::dsp::CentralDifference d(rate, 2, 1);
    EXPECT_EQ(rtw::stage::run_kernel(d, quad.head(len), 1).rows(), len);
  }
  EXPECT_EQ(rtw::dsp::differentiated_unit("m", "s"), "m/s");
  EXPECT_EQ(rtw::dsp::differentiated_unit("m/s", "s"), "m/s^2");
  EXPECT_EQ(rtw::dsp::differentiated_unit("m*s", "s"), "m");
  EXPECT_EQ(rtw::dsp::differentiated_unit("-", "m"), "1/m");
}

TEST(DspIntegrate, StreamingEqualsWholeSignalOverManyBlocks) {
  const double rate = 2667;
  const Index n = 1200000;  // about 10 blocks of the 1 Hz high-pass's default block
  Eigen::MatrixXd x(n, 2);
  // Zero-mean accelerations, as ABA are. (With a large offset the high-passes remove a
  // component far larger than the result, and both agree to the rounding of that component.)
  x.col(0) = signal("random", n, rate, 11);
  x.col(1) = signal("chirp", n, rate, 0);
  IntegrateOptions o;
  o.times = 2;
  Integrator in(rate, rtw::Domain::time, 2, o, 2);
  const Eigen::MatrixXd r = rtw::stage::run_kernel(in, x, 50000);
  for (int c = 0; c < 2; ++c) {
    const VectorXd w = integrate(x.col(c), rate, rtw::Domain::time, o);
    EXPECT_LE(max_err(r.col(c), w), 1e-12 * peak(w));
  }
}
