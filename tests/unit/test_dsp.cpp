// dsp against SciPy: golden vectors from tools/dev/make_golden_dsp.py (tests/data/dsp/cases.txt).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/glitch.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/dsp/resample.hpp"
#include "rtw/dsp/stages.hpp"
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

// Runs a stage over frames in blocks of `block`: the output frames.
rtw::Frames run_stage_frames(rtw::stage::Stage& st, const rtw::Header& h, const rtw::Frames& x,
                             Index block) {
  st.header(h);
  std::vector<rtw::Frames> parts;
  for (Index i = 0; i < x.rows(); i += block)
    parts.push_back(st.push(x.middleRows(i, std::min(block, x.rows() - i))));
  parts.push_back(st.finish());
  Index rows = 0;
  for (const auto& p : parts) rows += p.rows();
  rtw::Frames y(rows, x.cols());
  rows = 0;
  for (const auto& p : parts) y.middleRows(rows, p.rows()) = p, rows += p.rows();
  return y;
}

// A position along a line as rtw-synth --line records it: 8 km on, moving at v m/s with a stop
// (speed falling linearly to 0, standing, starting again), rounded to f32 as its journey file
// did (steps of 2^-10 m = 0.98 mm beyond 8.192 km).
VectorXd line_positions(Index n, double rate) {
  VectorXd x(n);
  double p = 8192.5, v = 4;
  for (Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    v = t < 0.5 ? 4 : t < 1.0 ? 4 * (1.0 - t) / 0.5 : t < 1.5 ? 0 : 4 * std::min(1.0, t - 1.5);
    p += v / rate;
    x(i) = static_cast<float>(p);
  }
  return x;
}

// Positions are interpolated at the output instants j down / up (the formula, exactly), as many
// as resample_poly gives, the tail continued along the last step; the same for any block size.
TEST(DspResample, LinearRateResamplerInterpolatesAtTheOutputInstants) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (auto [up, down] : {std::pair<long, long>{889, 6875}, {3, 2}, {1, 1}, {2, 7}}) {
    SCOPED_TRACE(std::to_string(up) + "/" + std::to_string(down));
    const Index n = 5003;
    Eigen::MatrixXd x(n, 2);
    double acc = 0;
    for (Index i = 0; i < n; ++i) acc += u(rng), x(i, 0) = acc, x(i, 1) = 3.0 - 0.25 * i;
    const Index m = resample_length(n, up, down);
    for (Index block : {Index{1}, Index{7}, Index{1000}, n}) {
      LinearRateResampler r(up, down, 2);
      const Eigen::MatrixXd y = rtw::stage::run_kernel(r, x, block);
      ASSERT_EQ(y.rows(), m);
      for (Index j = 0; j < m; ++j) {
        const double s = static_cast<double>(j) * down / up;  // input index of output j
        const Index k = std::min<Index>(static_cast<Index>(std::floor(s)), n - 2);
        const double f = s - static_cast<double>(k);
        for (int c = 0; c < 2; ++c) {
          const double want = x(k, c) + f * (x(k + 1, c) - x(k, c));
          ASSERT_NEAR(y(j, c), want, 1e-9 * std::abs(want) + 1e-12) << "j " << j << " c " << c;
        }
        // The straight line (channel 1) is kept to rounding, past the last sample too.
        ASSERT_NEAR(y(j, 1), 3.0 - 0.25 * s, 1e-12 * n);
      }
    }
  }
}

// The reason: the anti-alias filter's 889 phases have DC gains that differ by a few parts in a
// million (resample_poly's too), which on a position kilometres along a line is millimetres
// from one output to the next, more than a frame's travel; it also rings on f32's staircase and
// pads the ends with zeros. So filtered positions step backwards, even a vehicle standing in
// f64; interpolated ones never do. rtw-resample --rate interpolates the position channel and
// filters the others as resample_poly, bit for bit.
TEST(DspResample, RateStageInterpolatesThePositionChannel) {
  const VectorXd standing = resample_poly(VectorXd::Constant(20625, 8192.5), 889, 6875);
  const VectorXd inner = standing.segment(20, standing.size() - 40).array() - 8192.5;
  EXPECT_GT(inner.cwiseAbs().maxCoeff(), 1e-3);  // 1 mm off while standing still

  const double rate = 20625;
  const Index n = 3 * 20625;
  const VectorXd pos = line_positions(n, rate);
  ASSERT_TRUE(std::is_sorted(pos.begin(), pos.end()));
  const VectorXd filtered = resample_poly(pos, 889, 6875);
  Index back = 0;  // inside the journey, away from the zero-padded ends
  for (Index j = 20; j + 20 < filtered.size(); ++j) back += filtered(j) < filtered(j - 1);
  EXPECT_GT(back, 0);

  rtw::Frames x(n, 3);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g;
  for (Index i = 0; i < n; ++i) x(i, 0) = g(rng), x(i, 1) = pos(i), x(i, 2) = g(rng);
  rtw::Header h = rtw::Header::make(3, rtw::Domain::time, rate);
  h.set_channels({"aba_left", "position", "aba_right"}, {"m/s^2", "m", "m/s^2"});
  Eigen::MatrixXd others(n, 2);
  others << x.col(0), x.col(2);
  PolyphaseResampler pr(889, 6875, 2);
  const Eigen::MatrixXd want = rtw::stage::run_kernel(pr, others, n);
  for (Index block : {Index{1}, Index{777}, n}) {
    RateOptions o;
    o.rate = 2667;
    auto st = rate_stage(o);
    const rtw::Frames y = run_stage_frames(*st, h, x, block);
    ASSERT_EQ(y.rows(), resample_length(n, 889, 6875));
    EXPECT_EQ(Eigen::MatrixXd(y.col(0)), Eigen::MatrixXd(want.col(0)));
    EXPECT_EQ(Eigen::MatrixXd(y.col(2)), Eigen::MatrixXd(want.col(1)));
    for (Index j = 1; j < y.rows(); ++j) ASSERT_GE(y(j, 1), y(j - 1, 1)) << "frame " << j;
    // Within f32's step of the true path, to the last frame (filtered: it falls towards 0).
    EXPECT_NEAR(y(y.rows() - 1, 1), pos(n - 1), 2e-3);
  }
  // --position names another channel; a missing one is an error; without one every channel is
  // filtered as before.
  RateOptions o;
  o.rate = 2667;
  o.position = "aba_right";
  auto st = rate_stage(o);
  const rtw::Frames y = run_stage_frames(*st, h, x, n);
  LinearRateResampler lin(889, 6875, 1);
  EXPECT_EQ(Eigen::MatrixXd(y.col(2)), rtw::stage::run_kernel(lin, x.col(2), n));
  o.position = "odometer";
  EXPECT_THROW(rate_stage(o)->header(h), rtw::DataError);
  h.set_channels({"a", "b", "c"}, {"-", "-", "-"});
  o.position.clear();
  auto plain = rate_stage(o);
  const rtw::Frames z = run_stage_frames(*plain, h, x, n);
  EXPECT_EQ(Eigen::MatrixXd(z.col(1)), Eigen::MatrixXd(filtered));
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

// The positions of a "space" golden case (tools/dev/make_golden_dsp.py draws the same law):
// w[2] samples at w[3] Hz, w[4] m/s with a 0.3 m sway, decreasing from 200 m if w[6] is 1.
VectorXd golden_positions(const std::vector<std::string>& w) {
  const Index n = std::stol(w[2]);
  const double rate = std::stod(w[3]), v = std::stod(w[4]);
  const bool decreasing = w[6] == "1";
  VectorXd p(n);
  for (Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    p(i) = decreasing ? 200.0 - (v * t + 0.3 * std::sin(0.7 * t))
                      : 100.0 + v * t + 0.3 * std::sin(0.7 * t);
  }
  return p;
}

// f must throw a DataError whose message contains `text`.
template <class F>
void expect_data_error(F&& f, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const rtw::DataError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

// The mapping written as the rule reads, over the whole signal (an oracle for SpaceMapper and
// to_space): the samples visited in the order of increasing position (a decreasing journey,
// first to last, backwards), a stop and a step back dropped, then interpolate() at the grid.
// Glitch-free, monotone input only (the rules for the rest are tested on their own).
Eigen::MatrixXd oracle_to_space(const VectorXd& position, const Eigen::MatrixXd& values,
                                const ToSpaceOptions& o, double* start) {
  const Index n = position.size();
  const bool decreasing = position(n - 1) < position(0);
  std::vector<Index> keep;
  for (Index k = 0; k < n; ++k) {
    const Index i = decreasing ? n - 1 - k : k;
    if (keep.empty() || position(i) > position(keep.back())) keep.push_back(i);
  }
  VectorXd x(static_cast<Index>(keep.size()));
  Eigen::MatrixXd y(x.size(), values.cols());
  for (Index k = 0; k < x.size(); ++k) x(k) = position(keep[k]), y.row(k) = values.row(keep[k]);
  const double k0 = std::ceil(x(0) / o.spacing - 1e-9),
               k1 = std::floor(x(x.size() - 1) / o.spacing + 1e-9);
  VectorXd grid(static_cast<Index>(k1 - k0) + 1);
  for (Index i = 0; i < grid.size(); ++i) grid(i) = (k0 + static_cast<double>(i)) * o.spacing;
  *start = k0 * o.spacing;
  return interpolate(x, y, grid, o.interp);
}

TEST(DspDomain, ToSpaceMatchesNumpyInterpAndCubicSpline) {
  auto cs = cases("space");
  ASSERT_GE(cs.size(), 4u);
  for (const auto& w : cs) {
    SCOPED_TRACE(w[1] + " decreasing " + w[6]);
    const VectorXd p = golden_positions(w);
    const Index n = p.size();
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

// A decreasing journey is visited backwards by to_space: a step back is judged against the
// samples after it (here sample 1, behind sample 2 in the visiting order), and dropped as the
// oracle drops it, to the bit.
TEST(DspDomain, ToSpaceVisitsADecreasingJourneyBackwards) {
  const std::vector<double> pv{0.010, 0.009, 0.0095, 0.008, 0.004, 0.0}, xv{10, 9, 50, 8, 4, 0};
  const VectorXd p = Eigen::Map<const VectorXd>(pv.data(), 6);
  const Eigen::MatrixXd x = Eigen::Map<const VectorXd>(xv.data(), 6);
  ToSpaceOptions o;
  o.spacing = 0.001;
  expect_data_error([&] { to_space(p, x, o); }, "sample 1 at 0.009 m goes back past 0.0095 m");
  o.drop_reversals = true;
  const SpaceSignal s = to_space(p, x, o);
  EXPECT_EQ(s.kept, 5);
  double start = 0;
  const Eigen::MatrixXd want = oracle_to_space(p, x, o, &start);
  EXPECT_EQ(s.start, start);
  ASSERT_EQ(s.values.rows(), want.rows());
  EXPECT_EQ((s.values - want).cwiseAbs().maxCoeff(), 0.0);
  // 9 mm: between 8 (at 8 mm) and 50 (at 9.5 mm); keeping sample 1 instead would give 9.
  EXPECT_NEAR(s.values(9, 0), 8 + 42 / 1.5, 1e-9);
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

// The streamed mapping (SpaceMapper), pushed in blocks of every size: equal to to_space (linear
// bit for bit, cubic to rounding) and so to SciPy's golden vectors, in both directions.
Eigen::MatrixXd stream_to_space(const VectorXd& p, const Eigen::MatrixXd& x,
                                const ToSpaceOptions& o, Index block, double* start,
                                Index max_rows = SpaceMapper::kAll) {
  SpaceMapper m(o, static_cast<int>(x.cols()));
  std::vector<Eigen::MatrixXd> parts;
  // As the stage driver does: what a limited call holds back comes from drain.
  auto drain = [&] {
    for (Eigen::MatrixXd d = m.drain(max_rows); d.rows(); d = m.drain(max_rows)) {
      EXPECT_LE(d.rows(), max_rows);
      parts.push_back(d);
    }
  };
  for (Index i = 0; i < p.size(); i += block) {
    const Index n = std::min(block, p.size() - i);
    parts.push_back(m.push(p.segment(i, n), x.middleRows(i, n), max_rows));
    EXPECT_LE(parts.back().rows(), max_rows);
    drain();
  }
  parts.push_back(m.finish(max_rows));
  drain();
  Index rows = 0;
  for (const auto& q : parts) rows += q.rows();
  Eigen::MatrixXd all(rows, x.cols());
  for (Index at = 0; const auto& q : parts) all.middleRows(at, q.rows()) = q, at += q.rows();
  *start = m.start();
  return all;
}

TEST(DspDomain, StreamedToSpaceEqualsWholeSignalForAnyBlock) {
  auto cs = cases("space");
  ASSERT_GE(cs.size(), 4u);
  for (const auto& w : cs) {
    const VectorXd p = golden_positions(w);
    const Index n = p.size();
    const double rate = std::stod(w[3]);
    Eigen::MatrixXd x(n, 2);
    x.col(0) = splitmix(std::stoull(w[7]), n);
    x.col(1) = -2 * x.col(0);
    ToSpaceOptions o;
    o.spacing = std::stod(w[5]);
    o.interp = parse_interp(w[1]);
    o.rate = rate;  // the glitch check on (none here)
    SpaceSignal whole;
    whole.values = oracle_to_space(p, x, o, &whole.start);
    const SpaceSignal wrapped = to_space(p, x, o);
    const VectorXd golden = read_f64(w[9]);
    for (Index block : {Index{1}, Index{7}, Index{1000}, n}) {
      SCOPED_TRACE(w[1] + " decreasing " + w[6] + " block " + std::to_string(block));
      double start = 0;
      const Eigen::MatrixXd s = stream_to_space(p, x, o, block, &start);
      EXPECT_EQ(start, whole.start);
      ASSERT_EQ(s.rows(), whole.values.rows());
      // to_space drives the same mapper: the same values to the bit where it visits the samples
      // in the same order (increasing; linear either way).
      EXPECT_EQ(wrapped.start, start);
      ASSERT_EQ(wrapped.values.rows(), s.rows());
      if (o.interp == Interp::linear || w[6] != "1")
        EXPECT_EQ((wrapped.values - s).cwiseAbs().maxCoeff(), 0.0);
      else
        EXPECT_LE((wrapped.values - s).cwiseAbs().maxCoeff(), 1e-12 * peak(golden));
      const double err = (s - whole.values).cwiseAbs().maxCoeff();
      if (o.interp == Interp::linear)
        EXPECT_EQ(err, 0.0);
      else
        EXPECT_LE(err, 1e-12 * peak(golden));
      EXPECT_LE(max_err(s.col(0), golden), 1e-9 * peak(golden));
    }
  }
}

// The rows per call limited (the grid of one push far longer than a block), or all taken at the
// end (to_space): the same rows to the bit, in both directions, linear and cubic, several cubic
// windows long.
TEST(DspDomain, StreamedToSpaceRowLimitChangesNothing) {
  const Index n = 12000;
  VectorXd p(n);
  Eigen::MatrixXd x(n, 2);
  x.col(0) = splitmix(3, n);
  for (Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 1000;
    p(i) = 100 + 20 * t + 0.3 * std::sin(0.7 * t);
    x(i, 1) = std::sin(3 * t);
  }
  for (bool decreasing : {false, true}) {
    const VectorXd q = decreasing ? VectorXd(300 - p.array()) : p;
    for (Interp interp : {Interp::linear, Interp::cubic}) {
      ToSpaceOptions o;
      o.spacing = 0.0005;  // 40 grid rows per sample
      o.interp = interp;
      o.rate = 1000;
      double start = 0, start_limited = 0;
      const Eigen::MatrixXd all = stream_to_space(q, x, o, 4096, &start);
      for (Index max_rows : {Index{1000}, Index{65536}}) {
        SCOPED_TRACE(std::to_string(decreasing) + " " + std::to_string(max_rows));
        const Eigen::MatrixXd cut = stream_to_space(q, x, o, 4096, &start_limited, max_rows);
        EXPECT_EQ(start_limited, start);
        ASSERT_EQ(cut.rows(), all.rows());
        EXPECT_EQ((cut - all).cwiseAbs().maxCoeff(), 0.0);
      }
      // to_space takes no rows until the end (the knots of the whole signal wait); it visits a
      // decreasing journey backwards (the cubic windows from the other end: to rounding).
      const SpaceSignal whole = to_space(q, x, o);
      EXPECT_EQ(whole.start, start);
      ASSERT_EQ(whole.values.rows(), all.rows());
      const double err = (whole.values - all).cwiseAbs().maxCoeff();
      if (interp == Interp::linear || !decreasing)
        EXPECT_EQ(err, 0.0);
      else
        EXPECT_LE(err, 1e-12);
    }
  }
}

// A sine in space, sin(2 pi x / 0.5 m), recorded at 2 kHz under a known speed law (from 2 m/s,
// accelerating at 1.5 m/s^2 to 5 m/s, braking to a stop of 0.5 s, then on at 1 m/s): mapped at
// 2 mm it is the sine at the grid points within the interpolation error bound of the samples'
// spacing (at most 2.5 mm: linear h^2/8 k^2, cubic 5 h^4/384 k^4), in both directions of
// travel, on the grid the positions cover; the stop's duplicates are dropped.
TEST(DspDomain, StreamedToSpaceOfASineUnderASpeedLaw) {
  const double rate = 2000, k = 2 * M_PI / 0.5;
  std::vector<double> pos;
  double x = 0, v = 2;
  bool stopped = false;
  for (int i = 0; i < 12000; ++i) {
    const double t = i / rate;
    pos.push_back(x);
    const double a = t < 2 ? 1.5 : t < 2.6 ? -5 / 0.6 : 0;
    v = std::max(0.0, v + a / rate);
    if (v == 0) stopped = true;
    if (stopped && t >= 3.1) v = 1;  // the stop ends after 0.5 s
    x += v / rate;
  }
  const Index n = static_cast<Index>(pos.size());
  for (bool decreasing : {false, true}) {
    for (Interp interp : {Interp::linear, Interp::cubic}) {
      VectorXd p(n);
      Eigen::MatrixXd y(n, 1);
      for (Index i = 0; i < n; ++i) {
        p(i) = decreasing ? 50 - pos[i] : 50 + pos[i];
        y(i, 0) = std::sin(k * p(i));
      }
      ToSpaceOptions o;
      o.interp = interp;
      o.rate = rate;
      double start = 0;
      const Eigen::MatrixXd s = stream_to_space(p, y, o, 333, &start);
      const double h = 2.5e-3;
      const double bound =
          interp == Interp::linear ? h * h / 8 * k * k : 5 * std::pow(h, 4) / 384 * std::pow(k, 4);
      double worst = 0;
      for (Index i = 0; i < s.rows(); ++i)
        worst = std::max(worst, std::abs(s(i, 0) - std::sin(k * (start + 0.002 * i))));
      SCOPED_TRACE(std::string(decreasing ? "decreasing " : "increasing ") +
                   (interp == Interp::linear ? "linear" : "cubic"));
      EXPECT_LE(worst, bound);
      const double lo = decreasing ? 50 - pos.back() : 50, hi = decreasing ? 50 : 50 + pos.back();
      EXPECT_NEAR(start, std::ceil(lo / 0.002 - 1e-9) * 0.002, 1e-12);
      EXPECT_EQ(
          s.rows(),
          static_cast<Index>(std::floor(hi / 0.002 + 1e-9) - std::ceil(lo / 0.002 - 1e-9)) + 1);
    }
  }
}

// A stop keeps the first sample (increasing) or the last (decreasing) and a backward step is
// refused naming it, or dropped: the rules of to_space.
TEST(DspDomain, StreamedToSpaceStopsAndBackwardSteps) {
  VectorXd p(6);
  p << 0.0, 0.001, 0.001, 0.003, 0.005, 0.010;
  Eigen::MatrixXd x(6, 1);
  x << 0, 1, 99, 3, 5, 10;
  ToSpaceOptions o;
  double start = 0;
  Eigen::MatrixXd s = stream_to_space(p, x, o, 2, &start);
  ASSERT_EQ(s.rows(), 6);
  for (Index i = 0; i < 6; ++i) EXPECT_NEAR(s(i, 0), 2.0 * i, 1e-12);
  // Driven backwards: of the stop at 1 mm (99, then 1 in time) the last in time stays.
  const VectorXd pr = p.reverse();
  const Eigen::MatrixXd xr = x.colwise().reverse();
  s = stream_to_space(pr, xr, o, 1, &start);
  const SpaceSignal whole = to_space(pr, xr, o);
  ASSERT_EQ(s.rows(), whole.values.rows());
  EXPECT_EQ((s - whole.values).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NEAR(s(1, 0), 2, 1e-12);  // 2 mm: between 1 (at 1 mm) and 3 (at 3 mm)
  p(3) = 0.0005;                   // moves back
  expect_data_error([&] { stream_to_space(p, x, o, 4, &start); },
                    "sample 3 at 5e-04 m goes back past 0.001 m");
  o.drop_reversals = true;
  s = stream_to_space(p, x, o, 4, &start);
  const SpaceSignal dropped = to_space(p, x, o);
  ASSERT_EQ(s.rows(), dropped.values.rows());
  EXPECT_EQ((s - dropped.values).cwiseAbs().maxCoeff(), 0.0);
}

// The streamed sampler (TimeSampler), positions and space stream in blocks of every size, in
// increasing, decreasing and random order: equal to to_time (linear bit for bit, cubic to
// rounding), with --fill outside; a position outside without fill names its frame.
TEST(DspDomain, StreamedToTimeEqualsWholeSignalForAnyBlock) {
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Index m = 9000;  // grid samples: several cubic windows
  const double start = 3.0, rate = 500;
  Eigen::MatrixXd prof(m, 2);
  prof.col(0) = splitmix(5, m);
  for (Index i = 0; i < m; ++i) prof(i, 1) = std::sin(0.01 * static_cast<double>(i));
  const Rows rows = prof;
  const double lo = start, hi = start + static_cast<double>(m - 1) / rate;
  for (int order = 0; order < 3; ++order) {
    // (In random order every frame may need another window: fewer frames.)
    const Index n = order == 2 ? 701 : 13011;
    const VectorXd r = splitmix(9, n);
    VectorXd pos(n);
    for (Index i = 0; i < n; ++i) {
      const double f = static_cast<double>(i) / static_cast<double>(n - 1);
      pos(i) = order == 0   ? lo - 0.01 + f * (hi - lo + 0.02)
               : order == 1 ? hi + 0.01 - f * (hi - lo + 0.02)
                            : lo + (0.5 + 0.5 * r(i)) * (hi - lo);
    }
    for (Interp interp : {Interp::linear, Interp::cubic}) {
      const Eigen::MatrixXd whole = to_time(start, rate, prof, pos, interp, -7.0);
      for (Index block : {Index{1}, Index{333}, Index{100000}}) {
        SCOPED_TRACE("order " + std::to_string(order) + " block " + std::to_string(block) +
                     (interp == Interp::cubic ? " cubic" : " linear"));
        Index given = 0;
        TimeSampler ts(start, rate, 2, interp, -7.0, [&](std::vector<double>& out) {
          const Index k = std::min<Index>(block, n - given);
          for (Index i = 0; i < k; ++i) out.push_back(pos(given + i));
          given += k;
          return k > 0;
        });
        std::vector<Eigen::MatrixXd> parts;
        for (Index i = 0; i < m; i += block)
          parts.push_back(ts.push(rows.middleRows(i, std::min(block, m - i))));
        parts.push_back(ts.finish());
        for (Eigen::MatrixXd d = ts.drain(); d.rows(); d = ts.drain()) parts.push_back(d);
        Index total = 0;
        for (const auto& q : parts) total += q.rows();
        ASSERT_EQ(total, n);
        Eigen::MatrixXd all(n, 2);
        for (Index at = 0; const auto& q : parts) all.middleRows(at, q.rows()) = q, at += q.rows();
        const double err = (all - whole).cwiseAbs().maxCoeff();
        if (interp == Interp::linear)
          EXPECT_EQ(err, 0.0);
        else
          EXPECT_LE(err, 1e-12);
      }
    }
  }
  VectorXd pos(3);
  pos << 4.0, 50.0, 5.0;
  Index given = 0;
  TimeSampler ts(start, rate, 2, Interp::linear, std::nullopt, [&](std::vector<double>& out) {
    if (given == 3) return false;
    out.push_back(pos(given++));
    return true;
  });
  EXPECT_EQ(ts.push(rows).rows(), 1);  // frame 0 at once; frame 1 waits for the end
  try {
    ts.finish();
    ADD_FAILURE() << "no error";
  } catch (const rtw::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("position 50 m of frame 1 is outside"), std::string::npos)
        << e.what();
  }
}

// A validity channel mapped to space is 0 between the good knots around bridged glitches (the
// track under those samples is not known) and 1 on either knot, at any block size.
TEST(DspDomain, BridgedPositionsAreInvalid) {
  const Index n = 300;
  VectorXd p(n);
  Eigen::MatrixXd x(n, 2);
  for (Index i = 0; i < n; ++i) {
    p(i) = 0.05 * static_cast<double>(i);  // 5 m/s at 100 Hz
    x(i, 0) = std::sin(0.1 * static_cast<double>(i));
    x(i, 1) = 1.0;
  }
  p.segment(100, 7).setConstant(1e6);  // bridged: knots 99 (4.95 m) and 107 (5.35 m) remain
  ToSpaceOptions o{.spacing = 0.01};
  o.rate = 100;
  o.max_speed = 100;
  o.bridge = true;
  o.carry = {Carry::signal, Carry::validity};
  for (Index block : {Index{1}, Index{13}, n}) {
    double start = 0;
    const Eigen::MatrixXd g = stream_to_space(p, x, o, block, &start);
    ASSERT_GT(g.rows(), 1000);
    for (Index j = 0; j < g.rows(); ++j) {
      const double at = start + 0.01 * static_cast<double>(j);
      const bool inside = at > 4.95 + 1e-9 && at < 5.35 - 1e-9;
      EXPECT_EQ(g(j, 1), inside ? 0.0 : 1.0) << at << " block " << block;
    }
  }
}

// Reference positions with a glitch run are bridged by the straight line between the good
// samples around it (a line stays that line), a trailing run by the last good one; without
// bridge, finish() names the count and the first samples.
TEST(DspDomain, BridgedPositionsStream) {
  const double rate = 100;
  ToSpaceOptions o;
  o.bridge = true;
  VectorXd p(300);
  for (Index i = 0; i < 300; ++i) p(i) = 10 + 0.05 * static_cast<double>(i);  // 5 m/s
  VectorXd g = p;
  g.segment(100, 7).setConstant(1e6);
  g(299) = -1e6;
  BridgedPositions b(rate, o);
  for (Index i = 0; i < 300; i += 17) b.push(g.segment(i, std::min<Index>(17, 300 - i)));
  b.finish();
  std::vector<double> out;
  b.pop(out, 1000);
  ASSERT_EQ(out.size(), 300u);
  for (Index i = 0; i < 299; ++i) EXPECT_NEAR(out[i], p(i), 1e-9) << i;
  EXPECT_EQ(out[299], p(298));
  EXPECT_EQ(b.glitches(), 8);
  o.bridge = false;
  BridgedPositions strict(rate, o);
  strict.push(g);
  try {
    strict.finish();
    ADD_FAILURE() << "no error";
  } catch (const rtw::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("8 position samples jump faster than 100 m/s "
                                         "(--max-speed): sample 100 at 1e+06 m"),
              std::string::npos)
        << e.what();
  }
}

// The speed rule of rtw/dsp/glitch.hpp, against its statement: a step from the last good sample
// beyond max_speed * elapsed + slack is a glitch, the first reference the median of five (so a
// glitch at sample 0 is found), decisions in order; off without a rate or a speed. The line
// bridge: a run between good samples on their straight line, a leading run the first good
// sample, a trailing one the last.
TEST(DspGlitch, SpeedRuleAndLineBridge) {
  const double rate = 10, v = 2;  // 0.2 m per sample at most
  const std::vector<double> p{50, 0.1, 0.2, 0.3, 0.4, 0.65, 0.6, 9, 0.7, 1.1};
  SpeedGlitches g(rate, v, 0.01);
  std::vector<Eigen::Index> order, bad;
  auto decided = [&](Eigen::Index i, double, bool glitch) {
    order.push_back(i);
    if (glitch) bad.push_back(i);
  };
  for (double x : p) g.push(x, decided);
  g.finish(decided);
  // 50: 49.7 m from the median 0.3; 0.65 is 0.25 from 0.4 (> 0.21); 9 is far; 1.1 is 0.4 from
  // 0.7 after one step (> 0.21), but 0.6 is 0.2 from 0.4 after two (< 0.41).
  EXPECT_EQ(order, (std::vector<Eigen::Index>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(bad, (std::vector<Eigen::Index>{0, 5, 7, 9}));
  EXPECT_EQ(g.count(), 4);
  EXPECT_EQ(g.describe(),
            "4 position samples jump faster than 2 m/s (--max-speed): sample 0 at "
            "50 m, 5 at 0.65 m, 7 at 9 m, 9 at 1.1 m");
  SpeedGlitches off(0, v, 0);
  for (double x : p) off.push(x, [](Eigen::Index, double, bool glitch) { EXPECT_FALSE(glitch); });
  EXPECT_EQ(off.count(), 0);
  LineBridge line;
  const std::vector<double> in{7, 1, 9, 9, 4, 8};
  const std::vector<char> glitch{1, 0, 1, 1, 0, 1};
  for (std::size_t i = 0; i < in.size(); ++i) line.push(in[i], glitch[i]);
  EXPECT_TRUE(line.finish());
  EXPECT_EQ(line.ready(), (std::vector<double>{1, 1, 2, 3, 4, 4}));
  LineBridge none;
  none.push(3, true);
  EXPECT_FALSE(none.finish());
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

// ---- trust companions: validity and SD channels carried, not filtered ----

// The validity of a rate change by its definition: output j (at upsampled index j down) is valid
// when every input k with |k up - j down| <= half lies inside the input and is valid.
std::vector<double> validity_by_definition(const std::vector<bool>& valid, long up, long down,
                                           long half) {
  const auto n = static_cast<Index>(valid.size());
  std::vector<double> out;
  for (Index j = 0; j < resample_length(n, up, down); ++j) {
    bool ok = true;
    for (Index k = -3 * half - 3; k <= n + 3 * half + 3; ++k)
      if (std::abs(k * up - j * down) <= half)
        ok = ok && k >= 0 && k < n && valid[static_cast<std::size_t>(k)];
    out.push_back(ok ? 1.0 : 0.0);
  }
  return out;
}

TEST(DspCompanions, ValidityRateChangeIsOneOnlyWhereTheFilterSpanIsValid) {
  const Index n = 300;
  VectorXd v = VectorXd::Ones(n);
  v.segment(100, 7).setZero();  // an invalid span
  v(200) = 0.5;                 // a careless resample's value: not valid
  v(250) = std::nan("");        // not valid either
  std::vector<bool> valid(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) valid[static_cast<std::size_t>(i)] = v(i) == 1.0;
  struct Case {
    long up, down, half;
  };
  for (const Case c : {Case{1, 2, 3}, Case{3, 2, -1}, Case{2, 5, 7}, Case{1, 1, -1}}) {
    ResampleOptions o;
    o.half_length = c.half;
    // The filter's half-length as PolyphaseResampler has it: 10 max(up, down), 0 for the
    // identity.
    const long half = c.up == c.down ? 0 : c.half >= 0 ? c.half : 10 * std::max(c.up, c.down);
    const auto want = validity_by_definition(valid, c.up, c.down, half);
    for (Index block : {Index{1}, Index{7}, Index{64}, n}) {
      ValidityRateResampler r(c.up, c.down, 1, o);
      const Eigen::MatrixXd y = rtw::stage::run_kernel(r, v, block);
      ASSERT_EQ(y.rows(), static_cast<Index>(want.size())) << c.up << "/" << c.down;
      Index zeros = 0;
      for (Index j = 0; j < y.rows(); ++j) {
        EXPECT_EQ(y(j, 0), want[static_cast<std::size_t>(j)]) << c.up << "/" << c.down << " " << j;
        zeros += y(j, 0) == 0;
      }
      EXPECT_GT(zeros, 0);  // (the invalid spans reached the output)
      // As many outputs as the signal's resampler gives.
      PolyphaseResampler p(c.up, c.down, 1, o, 1);
      EXPECT_EQ(rtw::stage::run_kernel(p, v, block).rows(), y.rows());
    }
  }
  // 1/2 with half 3, written out: output j valid iff inputs 2j-3 .. 2j+3 are inside and valid:
  // j = 0, 1 reach before the start; j = 49..54 touch 100..106; 99..101 the 200th, 124..126
  // the 250th, 149 the end.
  ResampleOptions o3;
  o3.half_length = 3;
  ValidityRateResampler r(1, 2, 1, o3);
  const Eigen::MatrixXd y = rtw::stage::run_kernel(r, v, 50);
  ASSERT_EQ(y.rows(), 150);
  for (Index j = 0; j < 150; ++j) {
    const bool invalid = j < 2 || (j >= 49 && j <= 54) || (j >= 99 && j <= 101) ||
                         (j >= 124 && j <= 126) || j >= 149;
    EXPECT_EQ(y(j, 0), invalid ? 0.0 : 1.0) << j;
  }
}

TEST(DspCompanions, ToSpaceCarriesValidityAndSdWhateverTheInterpolation) {
  // Knots at 0, 1, ..., 10 m, a grid of 0.25 m: points 4.25 .. 5.75 lie between a knot and the
  // invalid knot 5 (and 5.0 on it); 4.0 and 6.0 fall on valid knots.
  const Index n = 11;
  VectorXd p(n);
  Eigen::MatrixXd x(n, 3);
  for (Index i = 0; i < n; ++i) {
    p(i) = static_cast<double>(i);
    x(i, 0) = std::sin(static_cast<double>(i));  // a signal
    x(i, 1) = i == 5 ? 0.0 : 1.0;                // its validity
    x(i, 2) = i < 5 ? 1e-3 : 4e-3;               // its SD, a step
  }
  for (Interp interp : {Interp::linear, Interp::cubic}) {
    ToSpaceOptions o{.spacing = 0.25, .interp = interp};
    ToSpaceOptions plain = o;
    o.carry = {Carry::signal, Carry::validity, Carry::linear};
    for (Index block : {Index{1}, Index{4}, n}) {
      double start = 0, start_plain = 0;
      const Eigen::MatrixXd g = stream_to_space(p, x, o, block, &start);
      const Eigen::MatrixXd s = stream_to_space(p, x, plain, block, &start_plain);
      ASSERT_EQ(g.rows(), 41);
      for (Index j = 0; j < g.rows(); ++j) {
        const double at = 0.25 * static_cast<double>(j);
        EXPECT_EQ(g(j, 1), at > 4 && at < 6 ? 0.0 : 1.0) << at;
        // The SD linearly, the signal as without companions (bit for bit).
        const double k = std::floor(at), f = at - k;
        const double lo = k < 5 ? 1e-3 : 4e-3, hi = k + 1 < 5 ? 1e-3 : 4e-3;
        EXPECT_NEAR(g(j, 2), at == 10 ? 4e-3 : lo + f * (hi - lo), 1e-18) << at;
        EXPECT_EQ(g(j, 0), s(j, 0)) << at;
      }
    }
    // The whole-signal mapping (and a decreasing journey) the same.
    const SpaceSignal w = to_space(p, x, o);
    ASSERT_EQ(w.values.rows(), 41);
    const VectorXd back = -p;
    const SpaceSignal d = to_space(back, x, o);
    ASSERT_EQ(d.values.rows(), 41);
    for (Index j = 0; j < 41; ++j) {
      const double at = 0.25 * static_cast<double>(j);
      EXPECT_EQ(w.values(j, 1), at > 4 && at < 6 ? 0.0 : 1.0) << at;
      // decreasing: grid from -10 up; the invalid knot at -5
      const double dat = -10 + 0.25 * static_cast<double>(j);
      EXPECT_EQ(d.values(j, 1), dat > -6 && dat < -4 ? 0.0 : 1.0) << dat;
    }
  }
}

// rtw-resample --rate over companions: the validity by ValidityRateResampler, the SD
// interpolated (never below 0), the signal bit for bit as without companions.
TEST(DspCompanions, RateStageResamplesCompanionsAsSuch) {
  const Index n = 401;  // (the last output lies past the last input: extrapolated)
  rtw::Header h = rtw::Header::make(3, rtw::Domain::time, 300);
  h.set_channels({"profile", "profile_valid", "profile_sd"}, {"m", "-", "m"});
  rtw::Frames f(n, 3);
  for (Index i = 0; i < n; ++i) {
    f(i, 0) = std::sin(0.05 * static_cast<double>(i));
    f(i, 1) = i >= 150 && i < 160 ? 0.0 : 1.0;
    f(i, 2) = i < n - 1 ? 1e-3 : 0.0;  // a drop at the end: extrapolated along it, held at 0
  }
  RateOptions ro;
  ro.rate = 200;  // 2/3
  auto stage = rate_stage(ro);
  const rtw::Header out = stage->header(h);
  EXPECT_EQ(out.rate(), 200);
  rtw::Frames y = stage->push(f.topRows(123));
  auto more = [&](const rtw::Frames& m) {
    rtw::Frames both(y.rows() + m.rows(), 3);
    both << y, m;
    y = both;
  };
  more(stage->push(f.bottomRows(n - 123)));
  more(stage->finish());
  ASSERT_EQ(y.rows(), resample_length(n, 2, 3));
  const VectorXd plain = resample_poly(f.col(0), 2, 3);
  std::vector<bool> valid(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) valid[static_cast<std::size_t>(i)] = f(i, 1) == 1.0;
  const auto want = validity_by_definition(valid, 2, 3, 30);
  LinearRateResampler lin(2, 3, 1);
  const Eigen::MatrixXd sd = rtw::stage::run_kernel(lin, f.col(2), n);
  for (Index j = 0; j < y.rows(); ++j) {
    EXPECT_EQ(y(j, 0), plain(j)) << j;
    EXPECT_EQ(y(j, 1), want[static_cast<std::size_t>(j)]) << j;
    EXPECT_EQ(y(j, 2), std::max(0.0, sd(j, 0))) << j;
    EXPECT_GE(y(j, 2), 0.0);
  }
  EXPECT_LT(sd(y.rows() - 1, 0), 0.0);  // (the hold at 0 was needed)
}
