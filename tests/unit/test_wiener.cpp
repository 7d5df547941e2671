// The Wiener filter on a known linear system with noise, overlap-save against the direct sum,
// and the response file. The SciPy golden test is tests/programs/wiener.sh.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <memory>
#include <numbers>
#include <random>

#include "rtw/dsp/fir.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/stage.hpp"
#include "rtw/wiener/stages.hpp"
#include "rtw/wiener/wiener.hpp"
#include "test_util.hpp"

namespace w = rtw::wiener;

namespace {

Eigen::VectorXd normal(Eigen::Index n, unsigned seed, double sigma = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> d(0, sigma);
  Eigen::VectorXd v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

// y[n] = sum_k b[k] x[n - k] (x zero before the start).
Eigen::VectorXd fir(const std::vector<double>& b, const Eigen::VectorXd& x) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(x.size());
  for (Eigen::Index n = 0; n < x.size(); ++n)
    for (std::size_t k = 0; k < b.size() && static_cast<Eigen::Index>(k) <= n; ++k)
      y[n] += b[k] * x[n - static_cast<Eigen::Index>(k)];
  return y;
}

std::complex<double> fir_response(const std::vector<double>& b, double f, double rate) {
  std::complex<double> h = 0;
  for (std::size_t k = 0; k < b.size(); ++k)
    h += b[k] * std::exp(std::complex<double>(0, -2 * std::numbers::pi * f * k / rate));
  return h;
}

const std::vector<double> kSystem = {0.5, 0.9, 0.3, -0.4, 0.1};

}  // namespace

// y = b * x + noise: the fitted H is the system's within its statistical error, the coherence
// is |H|^2 / (|H|^2 + s_n^2 / s_x^2), and the coherence bound and the error of the applied
// filter on fresh data are the noise's RMS.
TEST(Wiener, RecoversKnownLinearSystemWithNoise) {
  const double rate = 1000, noise = 0.4;
  const Eigen::Index n = 200000;
  w::CrossSpectra s({256, 128}, rate);
  const Eigen::VectorXd x = normal(n, 1);
  s.add(x, fir(kSystem, x) + normal(n, 2, noise));
  const w::Response r = w::fit(s);
  EXPECT_EQ(r.segments, (n - 128) / 128);
  for (Eigen::Index k = 1; k < r.h.size() - 1; ++k) {
    const std::complex<double> h = fir_response(kSystem, r.frequency(k), rate);
    const double g2 = std::norm(h) / (std::norm(h) + noise * noise);
    // Bendat and Piersol's normalised random error of H; 5 of them.
    const double e = std::sqrt((1 - g2) / (2.0 * r.segments * g2));
    EXPECT_LT(std::abs(r.h[k] - h), 5 * e * std::abs(h) + 1e-3) << "bin " << k;
    EXPECT_NEAR(r.coherence[k], g2, 0.05) << "bin " << k;
  }
  EXPECT_NEAR(r.coherence_bound(), noise, 0.02 * noise);

  const Eigen::VectorXd x2 = normal(50000, 3), noise2 = normal(50000, 4, noise);
  const Eigen::VectorXd y2 = fir(kSystem, x2) + noise2;
  const Eigen::VectorXd est =
      rtw::dsp::apply_direct(w::centred_taps(r), r.welch.segment / 2, x2);  // fresh data
  const Eigen::Index e0 = 256, len = x2.size() - 2 * e0;                    // away from the edges
  const double rmse = std::sqrt((est - y2).segment(e0, len).squaredNorm() / len);
  EXPECT_NEAR(rmse, noise, 0.03 * noise);
}

// Without noise the coherence is 1 and H is the FIR's response, up to the time-delay bias of
// segment averaging (Bendat and Piersol: the system's 0..4-sample memory against 256-sample
// segments costs about 1 % of coherence and of |H|).
TEST(Wiener, NoiseFreeFirIsRecovered) {
  const double rate = 200;
  w::CrossSpectra s({256, 128}, rate);
  const Eigen::VectorXd x = normal(40000, 5);
  s.add(x, fir(kSystem, x));
  const w::Response r = w::fit(s);
  for (Eigen::Index k = 1; k < r.h.size() - 1; ++k) {
    EXPECT_LT(std::abs(r.h[k] - fir_response(kSystem, r.frequency(k), rate)), 1e-2);
    EXPECT_GT(r.coherence[k], 0.99);
  }
}

// rtw-wiener fit streams: the pairs pushed block by block give the spectra of add() on the
// whole signals (which tests/programs/wiener.sh holds to SciPy's csd) bit for bit, for any
// block size, with the segments of each pair counted here and none spanning two pairs; a pair
// shorter than a segment is refused at its end.
TEST(Wiener, StreamedSpectraEqualTheWholeSignalsSegmentsInAnyBlocks) {
  const int n = 256, overlap = 96, step = n - overlap;
  const Eigen::VectorXd x1 = normal(5000, 11), y1 = fir(kSystem, x1), x2 = normal(777, 12),
                        y2 = normal(777, 13);
  w::CrossSpectra want({n, overlap}, 100);
  long segments = 0;
  for (const auto* p : {&x1, &x2})
    for (Eigen::Index at = 0; at + n <= p->size(); at += step) ++segments;
  ASSERT_EQ(segments, (5000 - overlap) / step + (777 - overlap) / step);
  want.add(x1, y1);
  want.add(x2, y2);
  ASSERT_EQ(want.segments(), segments);
  for (Eigen::Index block : {1, 7, 160, 1000, 5000}) {
    w::CrossSpectra s({n, overlap}, 100);
    for (const auto& [x, y] : {std::pair{&x1, &y1}, std::pair{&x2, &y2}}) {
      for (Eigen::Index i = 0; i < x->size(); i += block) {
        const Eigen::Index k = std::min(block, x->size() - i);
        s.push(x->segment(i, k), y->segment(i, k));
      }
      s.end_signal();
    }
    EXPECT_EQ(s.segments(), segments) << block;
    EXPECT_EQ((s.sxx() - want.sxx()).cwiseAbs().maxCoeff(), 0.0) << block;
    EXPECT_EQ((s.syy() - want.syy()).cwiseAbs().maxCoeff(), 0.0) << block;
    EXPECT_EQ((s.sxy() - want.sxy()).cwiseAbs().maxCoeff(), 0.0) << block;
  }
  // The segments are those of each whole signal: one pair split in two is a different sum.
  w::CrossSpectra whole({n, overlap}, 100), split({n, overlap}, 100);
  whole.add(x1, y1);
  split.add(x1.head(2500), y1.head(2500));
  split.add(x1.tail(2500), y1.tail(2500));
  EXPECT_GT((split.sxx() - whole.sxx()).cwiseAbs().maxCoeff(), 0.0);
  w::CrossSpectra s({n, overlap}, 100);
  s.push(x1.head(200), y1.head(200));
  EXPECT_THROW(s.end_signal(), rtw::DataError);
}

TEST(Wiener, OverlapSaveEqualsDirectSumInAnyBlocks) {
  const Eigen::VectorXd taps = normal(300, 7);
  const int lead = 150;
  for (Eigen::Index len : {1, 17, 299, 300, 4000, 23457}) {
    Eigen::MatrixXd x(len, 2);
    x.col(0) = normal(len, 8);
    x.col(1) = normal(len, 9);
    for (Eigen::Index block : {1000, 4096, 65536}) {
      if (len > 5000 && block == 1000) continue;
      rtw::dsp::OverlapSave os(taps, lead, 2);
      const Eigen::MatrixXd y = rtw::stage::run_kernel(os, x, block);
      ASSERT_EQ(y.rows(), len);
      for (int c = 0; c < 2; ++c) {
        const Eigen::VectorXd want = rtw::dsp::apply_direct(taps, lead, x.col(c));
        EXPECT_LT((y.col(c) - want).cwiseAbs().maxCoeff(), 1e-11 * (1 + want.cwiseAbs().maxCoeff()))
            << "len " << len << " block " << block;
      }
    }
  }
}

// The odd extension: the direct sum over the explicitly reflected signal, in any blocks, for
// signals shorter and longer than the pad; a straight line passes a centred FIR of unit DC
// gain that is symmetric unchanged right up to both ends (zero extension bends it there).
TEST(Wiener, OddExtensionEqualsTheDirectSumOverTheReflectedSignal) {
  const Eigen::VectorXd taps = normal(61, 4);
  const int lead = 30;
  for (Eigen::Index len : {1, 2, 5, 30, 31, 32, 500, 9000}) {
    const Eigen::VectorXd x = normal(len, 5);
    const Eigen::Index pad = std::min<Eigen::Index>(40, len - 1);
    Eigen::VectorXd ext(len + 2 * pad);
    for (Eigen::Index j = 0; j < pad; ++j) {
      ext[j] = 2 * x[0] - x[pad - j];
      ext[pad + len + j] = 2 * x[len - 1] - x[len - 2 - j];
    }
    ext.segment(pad, len) = x;
    const Eigen::VectorXd want = rtw::dsp::apply_direct(taps, lead, ext).segment(pad, len);
    for (Eigen::Index block : {1, 7, 4096}) {
      if (len > 600 && block < 7) continue;
      rtw::dsp::OddExtension k(std::make_unique<rtw::dsp::OverlapSave>(taps, lead, 1), 40);
      const Eigen::MatrixXd y = rtw::stage::run_kernel(k, x, block);
      ASSERT_EQ(y.rows(), len) << "len " << len << " block " << block;
      EXPECT_LT((y.col(0) - want).cwiseAbs().maxCoeff(), 1e-11 * (1 + want.cwiseAbs().maxCoeff()))
          << "len " << len << " block " << block;
    }
  }
  Eigen::VectorXd sym(21);
  for (int j = 0; j < 21; ++j) sym[j] = 1.0 / (1 + std::abs(j - 10));
  sym /= sym.sum();
  const Eigen::VectorXd line = Eigen::VectorXd::LinSpaced(300, 5, 8);
  rtw::dsp::OddExtension k(std::make_unique<rtw::dsp::OverlapSave>(sym, 10, 1), 10);
  const Eigen::MatrixXd y = rtw::stage::run_kernel(k, line, 64);
  EXPECT_LT((y.col(0) - line).cwiseAbs().maxCoeff(), 1e-11);
}

TEST(Wiener, CentredTapsAreTheInverseDftOfTheResponse) {
  w::Response r;
  r.rate = 8;
  r.welch = {8, 4};
  r.h = Eigen::VectorXcd::Constant(5, 1.0);  // H = 1: a unit impulse at the centre
  r.coherence = r.syy = Eigen::VectorXd::Ones(5);
  const Eigen::VectorXd g = w::centred_taps(r);
  Eigen::VectorXd want = Eigen::VectorXd::Zero(8);
  want[4] = 1;
  EXPECT_LT((g - want).cwiseAbs().maxCoeff(), 1e-15);
  // A pure delay of one sample, exp(-i 2 pi k / 8): the impulse one tap later (dsp's taps), and
  // the Wiener filter's taps are those times the Hann window, 0.5 - 0.5 cos(2 pi 5 / 8) there.
  for (int k = 0; k < 5; ++k) r.h[k] = std::polar(1.0, -2 * std::numbers::pi * k / 8);
  const Eigen::VectorXd d = rtw::dsp::centred_taps(r.h, 8);
  EXPECT_NEAR(d[5], 1, 1e-15);
  const Eigen::VectorXd x = normal(50, 3), y = rtw::dsp::apply_direct(d, 4, x);
  for (int i = 1; i < 50; ++i) EXPECT_NEAR(y[i], x[i - 1], 1e-14);
  const Eigen::VectorXd tapered = w::centred_taps(r);
  EXPECT_NEAR(tapered[5], 0.5 - 0.5 * std::cos(2 * std::numbers::pi * 5 / 8), 1e-15);
  EXPECT_NEAR(tapered.cwiseAbs().sum(), tapered[5], 1e-15);
}

TEST(Wiener, ResponseFileRoundTripsExactly) {
  w::CrossSpectra s({64, 32}, 250);
  const Eigen::VectorXd x = normal(3000, 11);
  s.add(x, fir(kSystem, x) + normal(3000, 12, 0.1));
  w::Response r = w::fit(s);
  r.input = "aba_right";
  r.input_unit = "m/s^2";
  r.target = "profile_right";
  r.target_unit = "m";
  r.history = {"rtw-wiener fit --train a.rtw"};
  const w::Response back = w::parse_response(w::serialize(r), "r.txt");
  EXPECT_EQ(back.h, r.h);
  EXPECT_EQ(back.coherence, r.coherence);
  EXPECT_EQ(back.syy, r.syy);
  EXPECT_EQ(back.segments, r.segments);
  EXPECT_EQ(back.input, "aba_right");
  EXPECT_EQ(back.target_unit, "m");
  EXPECT_EQ(back.history, r.history);
  EXPECT_EQ(w::serialize(back), w::serialize(r));
}

TEST(Wiener, BadResponseFilesAreRefusedNamingTheProblem) {
  w::CrossSpectra s({8, 4}, 10);
  const Eigen::VectorXd x = normal(100, 1);
  s.add(x, x);
  w::Response r = w::fit(s);
  r.input = r.target = "a";
  r.input_unit = r.target_unit = "m";
  const std::string good = w::serialize(r);
  auto refused = [&](std::string text, const std::string& what) {
    try {
      w::parse_response(text, "r.txt");
      ADD_FAILURE() << "accepted: " << what;
    } catch (const rtw::DataError& e) {
      EXPECT_EQ(e.source(), "r.txt");
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused("RTW1\n" + good.substr(6), "RTWH1");
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  refused(replace("segment: 8", "segment: 7"), "even");
  refused(replace("bins: 5", "bins: 6"), "bins");
  refused(good.substr(0, good.rfind('\n', good.size() - 2) + 1), "ends after 4 of 5 bins");
  refused(good + "1 2 3 4 5\n", "after the last bin");
  refused(replace("kind: wiener", "kind: other"), "kind");
  refused(replace("\n0 ", "\n0 nan "), "five finite numbers");
  EXPECT_THROW(s.add(x.head(7), x.head(7)), rtw::DataError);  // shorter than a segment
}

TEST(Wiener, ResponseErrorsNameTheLineAndWhatTheFormatExcludes) {
  // Magic (1), 18 keys and 2 history lines (2-21), the empty line (22): bin k on line 23 + k.
  const std::string good = R"(RTWH1
kind: wiener
domain: time
rate: 10
input: a
input_unit: m
target: a
target_unit: m
window: hann
detrend: constant
segment: 8
overlap: 4
segments: 3
shrink: none
min_coherence: 0
coherence_bound: 0
target_rms: 1
bins: 5
columns: frequency re im coherence syy
history: first
history: second

0 0 0 0 1
1.25 0.5 0.25 0.5 1
2.5 0.5 0 0.5 1
3.75 0.5 0 0.5 1
5 0.5 0 0.5 1
)";
  EXPECT_EQ(w::parse_response(good, "r.txt").history,
            (std::vector<std::string>{"first", "second"}));  // history may repeat
  auto error = [](const std::string& text) -> std::string {
    try {
      w::parse_response(text, "r.txt");
      return "accepted";
    } catch (const rtw::DataError& e) {
      EXPECT_EQ(e.source(), "r.txt");
      return e.what();
    }
  };
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_EQ(error(replace("2.5 0.5 0 0.5 1", "2.5 0.5 0 -0.5 1")),
            "line 25: bin 2: coherence -0.5 is outside [0, 1]");
  const std::string gain = error(replace("2.5 0.5 0 0.5 1", "2.5 1e308 0 0.5 1"));
  EXPECT_NE(gain.find("line 25: bin 2: the filter's gain (sum of |H|) exceeds 1.3"),
            std::string::npos)
      << gain;
  EXPECT_EQ(error(replace("segment: 8", "segment: 2e9")),
            "line 11: 'segment' must be even, from 8 to 67108864, and 0 <= 'overlap' < 'segment'");
  EXPECT_EQ(error(replace("rate: 10", "rate: 10\nkind: wiener")),
            "line 5: key 'kind' repeated (first on line 2)");
  EXPECT_EQ(error(replace("rate: 10", "rate=10")), "line 4: expected 'key: value', got 'rate=10'");
  EXPECT_EQ(error(replace("rate: 10", "rate: ten")), "line 4: 'rate' is not a number");
}

namespace {

// A training stream of x and y = b * x + noise (rate 1000) written to a temporary file.
std::unique_ptr<rtw::test::TempFile> training_stream(Eigen::Index n, unsigned seed,
                                                     const std::vector<double>& b, double noise) {
  auto f = std::make_unique<rtw::test::TempFile>();
  rtw::Header h = rtw::Header::make(2, rtw::Domain::time, 1000);
  h.set_channels({"x", "y"}, {"m/s^2", "m"});
  const Eigen::VectorXd x = normal(n, seed);
  rtw::Frames frames(n, 2);
  frames.col(0) = x;
  frames.col(1) = fir(b, x) + normal(n, seed + 1000, noise);
  rtw::test::write_stream(f->path(), h, frames);
  return f;
}

// The RMS over the band (bins 2 .. bins - 3) of |H_fit| / |H| - 1.
double band_rms_magnitude_error(const w::Response& r, const std::vector<double>& b) {
  double sum = 0;
  long count = 0;
  for (Eigen::Index k = 2; k < r.h.size() - 2; ++k, ++count) {
    const double want = std::abs(fir_response(b, r.frequency(k), r.rate));
    sum += std::pow(std::abs(r.h[k]) / want - 1, 2);
  }
  return std::sqrt(sum / count);
}

const std::vector<double> kShortSystem = {1.0, 0.5};  // |H|^2 = 1.25 + cos(w), 0.25 .. 2.25

}  // namespace

// Three training streams of 0.7 segment each (x white, y = b * x + noise of SD 0.1): the segment
// shrinks to the streams' length with a warning naming it and its resolution, each stream is one
// segment, and |H| is recovered over the band to the statistical error of three averages
// (Bendat and Piersol's sqrt((1 - g2) / (2 n g2)): 0.03 .. 0.08 here, RMS about 0.05); the
// coherence bound is finite.
TEST(Wiener, ThreeStreamsShorterThanASegmentShrinkIt) {
  std::vector<std::unique_ptr<rtw::test::TempFile>> files;
  w::FitOptions o;
  for (unsigned s = 0; s < 3; ++s) {
    files.push_back(training_stream(700, 40 + s, kShortSystem, 0.1));
    o.train.push_back(files.back()->path());
  }
  o.input = "x";
  o.target = "y";
  o.segment = 1;  // 1000 samples
  testing::internal::CaptureStderr();
  const w::Response r = w::fit_streams(o, "test");
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err,
            "rtw-wiener: warning: every training stream is shorter than the 1 s segment: the "
            "segment shrinks to the longest stream's, 0.7 s (700 samples), a resolution of "
            "1.42857 Hz\n");
  EXPECT_EQ(r.welch.segment, 700);
  EXPECT_EQ(r.welch.overlap, 350);
  EXPECT_EQ(r.segments, 3);
  const double e = band_rms_magnitude_error(r, kShortSystem);
  EXPECT_LT(e, 0.08);
  std::cout << "|H| RMS relative error over the band, 3 x 0.7 segment: " << e
            << ", coherence bound " << r.coherence_bound() << " (noise 0.1)\n";
  EXPECT_TRUE(std::isfinite(r.coherence_bound()));
  EXPECT_GT(r.coherence_bound(), 0.03);
  EXPECT_LT(r.coherence_bound(), 0.15);
}

// A short pair zero-padded inside its own Hann window has the density of the process: white
// noise of SD 2 at rate 1000 has S = 2 s^2 / rate = 0.008 per Hz (one-sided) from 400 pairs of
// 160 samples in 256-sample segments, within 3 % (the statistical error of the band's mean is
// sqrt(2 / (400 x 18 m / 35)) = 0.8 %, 18 m / 35 the Hann window's equivalent samples); with
// the segment's window power (the naive normalisation) it would be 160/256 of it.
TEST(Wiener, ShortPairsPaddedInTheirOwnWindowKeepTheDensityLevel) {
  w::CrossSpectra s({256, 128}, 1000);
  for (unsigned k = 0; k < 400; ++k) {
    const Eigen::VectorXd x = normal(160, 100 + k, 2.0);
    s.add_short(x, fir(kShortSystem, x));
  }
  EXPECT_EQ(s.segments(), 400);
  EXPECT_EQ(s.short_segments(), 400);
  const Eigen::VectorXd sxx = s.sxx();
  const double mean = sxx.segment(1, sxx.size() - 2).mean();
  std::cout << "white noise density from 400 padded pairs: " << mean / 0.008 << " of 2 s^2/rate\n";
  EXPECT_NEAR(mean, 0.008, 0.03 * 0.008);
  const w::Response r = w::fit(s);
  EXPECT_LT(band_rms_magnitude_error(r, kShortSystem), 0.03);
  EXPECT_THROW(s.add_short(normal(127, 1), normal(127, 2)), rtw::DataError);  // under half
  EXPECT_THROW(s.add_short(normal(256, 1), normal(256, 2)), rtw::DataError);  // not short
}

// Beside a stream that holds the segment, shorter streams are padded (at least half a segment)
// or skipped (less), each named in one warning line; the long stream's segment stays.
TEST(Wiener, ShortStreamsBesideALongOneArePaddedOrSkipped) {
  w::FitOptions o;
  o.input = "x";
  o.target = "y";
  o.segment = 0.256;
  const auto full = training_stream(3000, 60, kShortSystem, 0.1),
             padded = training_stream(200, 61, kShortSystem, 0.1),
             skipped = training_stream(100, 62, kShortSystem, 0.1);
  o.train = {full->path(), padded->path(), skipped->path()};
  testing::internal::CaptureStderr();
  const w::Response r = w::fit_streams(o, "test");
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err,
            "rtw-wiener: warning: shorter than the 0.256 s segment, one zero-padded segment "
            "each (its own Hann window): " +
                padded->path() +
                " (0.2 s)\nrtw-wiener: warning: shorter than half the 0.256 s segment, "
                "skipped: " +
                skipped->path() + " (0.1 s)\n");
  EXPECT_EQ(r.welch.segment, 256);
  EXPECT_EQ(r.segments, (3000 - 128) / 128 + 1);
  EXPECT_LT(band_rms_magnitude_error(r, kShortSystem), 0.05);
}
