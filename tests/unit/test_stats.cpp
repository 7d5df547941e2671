// Per-channel statistics against direct sums.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rtw/error.hpp"
#include "rtw/stats/stats.hpp"
#include "rtw/stats/summary.hpp"
#include "test_util.hpp"

namespace rtw {
namespace {

TEST(ChannelStats, MatchesExactValuesOfAKnownSequence) {
  ChannelStats s;
  for (double v : {1.0, 2.0, 3.0, 4.0, double(NAN), double(INFINITY)}) s.add(v);
  EXPECT_EQ(s.count(), 6);
  EXPECT_EQ(s.nonfinite(), 2);
  EXPECT_EQ(s.min(), 1.0);
  EXPECT_EQ(s.max(), 4.0);
  EXPECT_DOUBLE_EQ(s.mean(), 2.5);
  EXPECT_DOUBLE_EQ(s.rms(), std::sqrt(30.0 / 4.0));
}

TEST(ChannelStats, KeepsPrecisionForALargeOffset) {
  // Naive sums of squares lose the variance here; Welford keeps it.
  ChannelStats s;
  for (int i = 0; i < 1000000; ++i) s.add(1e9 + (i % 2 ? 1.0 : -1.0));
  EXPECT_DOUBLE_EQ(s.mean(), 1e9);
  EXPECT_NEAR(s.rms(), std::sqrt(1e18 + 1.0), 1e-6);
}

TEST(Comparison, ExactMeasuresOfASineAgainstAShiftedCopy) {
  ComparisonAccumulator acc;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    double t = 2 * M_PI * i / n * 10;  // ten whole periods
    acc.add(std::sin(t) + 0.5, std::sin(t));
  }
  Comparison c = acc.result();
  EXPECT_EQ(c.count, n);
  EXPECT_NEAR(c.rmse, 0.5, 1e-12);
  EXPECT_NEAR(c.mae, 0.5, 1e-12);
  EXPECT_NEAR(c.max_abs_error, 0.5, 1e-12);
  EXPECT_NEAR(c.correlation, 1.0, 1e-12);
  EXPECT_NEAR(c.rms_b, std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(c.rms_a, std::sqrt(0.5 + 0.25), 1e-9);
}

TEST(Comparison, AntiCorrelatedAndConstantSignals) {
  ComparisonAccumulator anti, flat;
  for (int i = 0; i < 100; ++i) {
    anti.add(i, -2.0 * i);
    flat.add(1.0, i);
  }
  EXPECT_NEAR(anti.result().correlation, -1.0, 1e-12);
  EXPECT_TRUE(std::isnan(flat.result().correlation));  // undefined, not 0
}

// rtw-compare over validity companions: the RMSE (and the rest) over the samples valid in both,
// against the sums written out over those samples; invalid samples may be garbage (NaN).
TEST(CompareStreams, ScoresOnlyTheSamplesValidInBoth) {
  const Eigen::Index n = 200;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Header ha = Header::make(3, Domain::time, 100), hb = Header::make(2, Domain::time, 100);
  ha.set_channels({"profile", "profile_valid", "profile_sd"}, {"m", "-", "m"});
  hb.set_channels({"profile", "profile_valid"}, {"m", "-"});
  // (f32 samples: the expected sums from the values as stored)
  Frames fa = test::random_frames(n, 3, 1).cast<float>().cast<double>();
  Frames fb = test::random_frames(n, 2, 2).cast<float>().cast<double>();
  fa.col(1).setOnes(), fb.col(1).setOnes();
  fa.col(2).setConstant(nan);                   // an SD unknown throughout
  fa.col(1).head(20).setZero();                 // A's start-up
  fa.col(0).head(20).setConstant(nan);          // garbage where invalid
  fa.col(1).segment(100, 10).setConstant(0.5);  // a resampled validity: not valid
  fa(150, 1) = nan;                             // not valid either
  fb.col(1).tail(15).setZero();                 // B's run-out
  test::TempFile a, b;
  test::write_stream(a.path(), ha, fa);
  test::write_stream(b.path(), hb, fb);
  Input ia(a.path()), ib(b.path());
  StreamReader ra(ia, {.allow_nonfinite = true}), rb(ib, {.allow_nonfinite = true});
  const auto r = compare_streams(ra, rb, default_pairs(ra.header(), rb.header()));
  ASSERT_EQ(r.size(), 1u);  // profile only: its companions go with it
  long count = 0;
  double sq = 0, abs_sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (i < 20 || (i >= 100 && i < 110) || i == 150 || i >= n - 15) continue;
    const double e = fa(i, 0) - fb(i, 0);
    ++count, sq += e * e, abs_sum += std::abs(e);
  }
  EXPECT_EQ(count, 200 - 20 - 10 - 1 - 15);
  EXPECT_EQ(r[0].stats.count, count);
  EXPECT_EQ(r[0].frames, n);
  EXPECT_TRUE(r[0].has_valid);
  EXPECT_NEAR(r[0].stats.rmse, std::sqrt(sq / static_cast<double>(count)), 1e-12);
  EXPECT_NEAR(r[0].stats.mae, abs_sum / static_cast<double>(count), 1e-12);
  EXPECT_DOUBLE_EQ(r[0].valid_fraction(), static_cast<double>(count) / 200.0);
}

TEST(CompareStreams, NoValidSampleNamesTheFileAndAValidNaNIsRefused) {
  Header h = Header::make(2, Domain::time, 10), plain = Header::make(1, Domain::time, 10);
  h.set_channels({"profile", "profile_valid"}, {"m", "-"});
  plain.set_channels({"profile"}, {"m"});
  Frames f = Frames::Zero(5, 2), g = Frames::Zero(5, 1);
  test::TempFile a, b;
  test::write_stream(a.path(), h, f);
  test::write_stream(b.path(), plain, g);
  auto run = [&] {
    Input ia(a.path()), ib(b.path());
    StreamReader ra(ia, {.allow_nonfinite = true}), rb(ib, {.allow_nonfinite = true});
    compare_streams(ra, rb, {{0, 0}});
  };
  try {
    run();
    ADD_FAILURE() << "no valid sample accepted";
  } catch (const DataError& e) {
    EXPECT_EQ(e.source(), a.path());  // the file whose companion says so
    EXPECT_NE(std::string(e.what()).find("no sample of the compared span (5 frames) is valid"),
              std::string::npos)
        << e.what();
  }
  f.col(1).setOnes();
  f(3, 0) = std::numeric_limits<double>::quiet_NaN();  // marked valid: bad data
  test::write_stream(a.path(), h, f);
  EXPECT_NE(test::error_of(run).find("channel profile sample 3 is NaN"), std::string::npos);
}

}  // namespace
}  // namespace rtw
