// rtw-plot's library: series specs, traces, envelopes, the rendered PNG.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "rtw/error.hpp"
#include "rtw/plot/plot.hpp"
#include "test_util.hpp"

namespace rtw::plot {
namespace {

Trace trace(Eigen::VectorXd y, double rate, Domain d = Domain::space) {
  Trace t;
  t.y = std::move(y);
  t.rate = rate;
  t.domain = d;
  t.label = "x";
  t.unit = "mm";
  return t;
}

TEST(NiceTicks, RoundStepsCoveringTheRange) {
  EXPECT_EQ(nice_ticks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  auto d = nice_ticks(-0.3, 0.7, 5);
  std::vector<double> expected = {-0.2, 0, 0.2, 0.4, 0.6};
  ASSERT_EQ(d.size(), expected.size());
  for (std::size_t i = 0; i < d.size(); ++i) EXPECT_NEAR(d[i], expected[i], 1e-12);
  auto t = nice_ticks(1003, 1047, 4);  // raw step 11 rounds up to 20
  EXPECT_EQ(t, (std::vector<double>{1020, 1040}));
  t = nice_ticks(1003, 1047, 5);  // raw step 8.8 rounds up to 10
  EXPECT_EQ(t, (std::vector<double>{1010, 1020, 1030, 1040}));
}

TEST(Envelope, AOneSampleDefectInAMillionSamplesSurvives) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(1000000);
  y[777777] = 3.0;
  y[5] = -1.0;
  Trace t = trace(y, 500);  // 2000 m
  Envelope e = envelope(t, 0, 2000, 1000);
  const int column = static_cast<int>(777777 / 500.0 / 2.0);
  EXPECT_EQ(e.hi[column], 3.0);
  EXPECT_EQ(e.lo[0], -1.0);
  for (int c = 0; c < 1000; ++c)
    if (c != column) EXPECT_EQ(e.hi[c], 0.0) << c;
}

TEST(Envelope, ColumnsOutsideTheSignalAreEmpty) {
  Trace t = trace(Eigen::VectorXd::Ones(100), 10);  // 0..10 m
  t.start = 5;                                      // 5..15 m
  Envelope e = envelope(t, 0, 20, 20);
  EXPECT_TRUE(std::isnan(e.hi[4]));
  EXPECT_EQ(e.hi[5], 1.0);
  EXPECT_EQ(e.hi[14], 1.0);
  EXPECT_TRUE(std::isnan(e.hi[15]));
}

TEST(Render, TheSpikeReachesTheTopOfThePlotArea) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(200000);
  y[150000] = 1.0;
  Figure f;
  f.panels = {{trace(y, 500)}};
  cv::Mat img = render(f);
  EXPECT_EQ(img.cols, f.width);
  EXPECT_EQ(img.rows, 50 + f.panel_height + 60);
  // The spike lies at 300 m of 400 m: find blue-ish pixels in the top fifth of the panel there.
  const int x = 110 + static_cast<int>(0.75 * (f.width - 140));
  int coloured = 0;
  for (int row = 50; row < 50 + f.panel_height / 5; ++row)
    for (int dx = -2; dx <= 2; ++dx) {
      auto p = img.at<cv::Vec3b>(row, x + dx);
      if (p[0] > 150 && p[2] < 100) ++coloured;
    }
  EXPECT_GT(coloured, 5);
}

TEST(Render, TheXLabelReplacesTheDomainsOnlyWhereGiven) {
  Figure f;
  f.panels = {{trace(Eigen::VectorXd::LinSpaced(100, 0, 1), 10, Domain::time)}};
  const cv::Mat by_domain = render(f);
  f.x_label = "time (s)";  // the time domain's own label: the same pixels
  EXPECT_EQ(cv::norm(render(f), by_domain, cv::NORM_INF), 0);
  f.x_label = "journey";
  const cv::Mat other = render(f);
  // The label is drawn below the panel, and nothing else changes.
  const cv::Rect below(0, 50 + f.panel_height + 25, f.width, other.rows - 50 - f.panel_height - 25);
  EXPECT_GT(cv::norm(other(below), by_domain(below), cv::NORM_L1), 0);
  const cv::Rect above(0, 0, f.width, 50 + f.panel_height + 25);
  EXPECT_EQ(cv::norm(other(above), by_domain(above), cv::NORM_INF), 0);
}

TEST(Render, XyPointsOnALogarithmicAxisAtTheirDecadeFraction) {
  // 10^-1.5 lies a quarter of the way from 0.01 to 1 on a log axis (three quarters reversed).
  for (bool reverse : {false, true}) {
    Trace t;
    t.x = Eigen::Vector3d(0.01, std::pow(10.0, -1.5), 1);
    t.y = Eigen::Vector3d(0, 1, 0);
    t.label = "spectrum";
    Figure f;
    f.panels = {{t}};
    f.log_x = true;
    f.reverse_x = reverse;
    cv::Mat img = render(f);
    // The axis spans 2 % more of the (log) range on either side: 0.54 / 2.08 of it.
    const double at = 0.54 / 2.08;
    const int x = 110 + static_cast<int>((reverse ? 1 - at : at) * (f.width - 140));
    int coloured = 0;
    for (int row = 50; row < 50 + f.panel_height / 5; ++row)
      for (int dx = -3; dx <= 3; ++dx) {
        auto p = img.at<cv::Vec3b>(row, x + dx);
        if (p[0] > 150 && p[2] < 100) ++coloured;
      }
    EXPECT_GT(coloured, 5) << reverse;
  }
  Figure bad;
  bad.panels = {{trace(Eigen::VectorXd::Ones(10), 1)}};
  bad.log_x = true;
  EXPECT_THROW(render(bad), DataError);  // a log axis needs x-y series
}

TEST(Render, MixedDomainsAreRefused) {
  Figure f;
  f.panels = {{trace(Eigen::VectorXd::Ones(10), 1, Domain::time)},
              {trace(Eigen::VectorXd::Ones(10), 1, Domain::space)}};
  EXPECT_THROW(render(f), DataError);
}

TEST(Series, SpecsParseAndBadOnesAreUsageErrors) {
  SeriesSpec s = parse_series("out/a.rtw:profile:predicted profile");
  EXPECT_EQ(s.file, "out/a.rtw");
  EXPECT_EQ(s.channel, "profile");
  EXPECT_EQ(s.label, "predicted profile");
  EXPECT_EQ(parse_series("a.rtw:aba").label, "aba");
  EXPECT_THROW(parse_series("a.rtw"), UsageError);
  EXPECT_THROW(parse_series("a.rtw:"), UsageError);
  EXPECT_THROW(parse_series(":aba"), UsageError);
}

TEST(Series, ProfilesAreShownInMillimetres) {
  EXPECT_EQ(display_unit("m"), (std::pair<std::string, double>{"mm", 1000.0}));
  EXPECT_EQ(display_unit("m/s^2").first, "m/s2");
  test::TempFile file;
  Header h = Header::make(1, Domain::space, 500);
  h.set_channels({"profile"}, {"m"});
  Frames f(3, 1);
  f << 1e-3, -2e-3, 0;
  test::write_stream(file.path(), h, f);
  Trace t = load_trace({file.path(), "profile", "p"});
  EXPECT_DOUBLE_EQ(t.y[0], 1.0);
  EXPECT_DOUBLE_EQ(t.y[1], -2.0);
  EXPECT_EQ(t.unit, "mm");
  EXPECT_THROW(load_trace({file.path(), "aba", "p"}), DataError);
}

}  // namespace
}  // namespace rtw::plot
