// rtw-plot's library: series specs, traces, envelopes, the rendered PNG.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "rtw/error.hpp"
#include "rtw/plot/plot.hpp"
#include "test_util.hpp"

namespace rtw::plot {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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
    if (c != column) {
      EXPECT_EQ(e.hi[c], 0.0) << c;
    }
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

TEST(TickLabel, FixedWhereShortScientificBeyond) {
  EXPECT_EQ(tick_label(0.25, 0.05), "0.25");
  EXPECT_EQ(tick_label(1040, 20), "1040");
  EXPECT_EQ(tick_label(1e-20, 0.1), "0.0");  // zero within rounding
  EXPECT_EQ(tick_label(1e308, 5e307), "1e+308");
  EXPECT_EQ(tick_label(-1.5e307, 5e306), "-1.5e+307");
  EXPECT_EQ(tick_label(0, 5e307), "0");
  EXPECT_EQ(tick_label(2e-9, 1e-9), "2e-09");
}

TEST(Render, FiniteDataNearTheDoubleRangeIsDrawnToTheEdges) {
  // Samples alternating between -1e308 and 1e308: every column's envelope spans the panel.
  Eigen::VectorXd y(4000);
  for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = i % 2 ? 1e308 : -1e308;
  Figure f;
  f.panels = {{trace(y, 1000)}};
  cv::Mat img = render(f);
  // Blue-ish pixels in the top and the bottom fifth of the panel, in its middle column.
  const int x = 110 + (f.width - 140) / 2;
  int top = 0, bottom = 0;
  for (int row = 50; row < 50 + f.panel_height; ++row) {
    auto p = img.at<cv::Vec3b>(row, x);
    if (p[0] > 150 && p[2] < 100) (row < 50 + f.panel_height / 5 ? top : bottom) += 1;
  }
  EXPECT_GT(top, 10);
  EXPECT_GT(bottom, 10);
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

// Reducing as the samples stream (rtw-plot's way, bounded memory) against the whole series
// (load_traces, the way before).

// The series t reduced by r, sample by sample.
Trace reduced(const Trace& t, Reducer r) {
  for (Eigen::Index i = 0; i < t.y.size(); ++i) r.push(t.y[i]);
  Trace out = t;
  out.bins = r.take();
  out.y.resize(0);
  return out;
}

// Uniform noise in [-1, 1] with `spikes` one-sample spikes of 3 to 10 (either sign); their
// indices in *at.
Eigen::VectorXd spiky(Eigen::Index n, int spikes, unsigned seed, std::vector<Eigen::Index>* at) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), size(3, 10);
  std::uniform_int_distribution<Eigen::Index> where(0, n - 1);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) y[i] = u(rng);
  for (int k = 0; k < spikes; ++k) {
    const Eigen::Index i = where(rng);
    y[i] = u(rng) < 0 ? -size(rng) : size(rng);
    if (at) at->push_back(i);
  }
  return y;
}

// NaN-aware equality of envelopes (an empty column is NaN in both).
void expect_same(const Envelope& a, const Envelope& b, const std::string& what) {
  ASSERT_EQ(a.lo.size(), b.lo.size());
  int differ = 0;
  for (std::size_t c = 0; c < a.lo.size(); ++c) {
    const bool same_lo = (std::isnan(a.lo[c]) && std::isnan(b.lo[c])) || a.lo[c] == b.lo[c];
    const bool same_hi = (std::isnan(a.hi[c]) && std::isnan(b.hi[c])) || a.hi[c] == b.hi[c];
    if (!same_lo || !same_hi) ++differ;
  }
  EXPECT_EQ(differ, 0) << what;
}

TEST(Reduce, OnTheColumnsTheEnvelopeIsExactAtAnyLength) {
  Trace whole = trace(spiky(300007, 300, 1, nullptr), 500);  // 600 m from 12.5 m
  whole.start = 12.5;
  const int columns = plot_columns(1400);
  // The whole span, a range inside it (--range) and one beyond it on both sides.
  for (auto [x0, x1] : std::vector<std::pair<double, double>>{
           {12.5, whole.x_end()}, {100.3, 250.7}, {-50, 700}, {612.0, 800}}) {
    const Trace r = reduced(whole, Reducer::on_columns(x0, x1, columns, whole.start, whole.rate));
    EXPECT_LE(r.bins->size(), static_cast<std::size_t>(columns));
    expect_same(envelope(r, x0, x1, columns), envelope(whole, x0, x1, columns),
                std::to_string(x0) + ".." + std::to_string(x1));
  }
}

TEST(Reduce, OnTheGridASeriesOfAtMostCapacitySamplesIsItsSamples) {
  const std::size_t capacity = 32 * 1260;
  for (Eigen::Index n : {Eigen::Index{1}, Eigen::Index{5000}, Eigen::Index(capacity)}) {
    Trace whole = trace(spiky(n, 5, 2, nullptr), 500);
    const Trace r = reduced(whole, Reducer::on_grid(capacity));
    ASSERT_EQ(r.bins->size(), static_cast<std::size_t>(n));
    for (auto [x0, x1] : std::vector<std::pair<double, double>>{
             {0, whole.x_end()}, {0.3 * whole.x_end(), 0.6 * whole.x_end()}, {-1, 100}})
      expect_same(envelope(r, x0, x1, 1260), envelope(whole, x0, x1, 1260), std::to_string(n));
  }
}

// The bound of the grid: each column's envelope holds the exact one (its own samples) and lies
// within that of the samples less than one bin from its edges; every one-sample spike shows in
// its own column, and in no column further than the next.
TEST(Reduce, OnTheGridALongSeriesIsWithinOneBinOfTheExactEnvelope) {
  const int columns = 1260;
  const std::size_t capacity = kGridPerColumn * columns;
  for (auto [n, axis_factor] : std::vector<std::pair<Eigen::Index, double>>{
           {1000003, 1.0}, {(Eigen::Index{1} << 21) + 1, 1.0}, {777777, 2.5}}) {
    std::vector<Eigen::Index> spikes;
    Trace whole = trace(spiky(n, 400, static_cast<unsigned>(n), &spikes), 2000);
    whole.start = -3.25;
    const double x0 = whole.start, x1 = whole.start + axis_factor * (whole.x_end() - whole.start);
    const Trace r = reduced(whole, Reducer::on_grid(capacity));
    const Bins& b = *r.bins;
    ASSERT_LE(b.size(), capacity);
    ASSERT_GE(b.size(), capacity / 2);
    std::int64_t width = 0;
    for (std::size_t k = 0; k < b.size(); ++k) width = std::max(width, b.last[k] - b.first[k] + 1);
    const double per_column = (x1 - x0) / columns, bin = static_cast<double>(width) / whole.rate;
    EXPECT_LE(bin, per_column / 16) << n;
    const Envelope drawn = envelope(r, x0, x1, columns), exact = envelope(whole, x0, x1, columns);
    // The samples within one bin of each column's edges.
    Envelope near{std::vector<double>(columns, kNaN), std::vector<double>(columns, kNaN)};
    for (Eigen::Index i = 0; i < n; ++i) {
      const double x = whole.start + static_cast<double>(i) / whole.rate;
      const int from = std::max(0, static_cast<int>(std::floor((x - x0 - bin) / per_column)));
      const int to =
          std::min(columns - 1, static_cast<int>(std::floor((x - x0 + bin) / per_column)));
      for (int c = from; c <= to; ++c) {
        near.lo[c] = std::isnan(near.lo[c]) ? whole.y[i] : std::min(near.lo[c], whole.y[i]);
        near.hi[c] = std::isnan(near.hi[c]) ? whole.y[i] : std::max(near.hi[c], whole.y[i]);
      }
    }
    int outside = 0;
    for (int c = 0; c < columns; ++c) {
      if (std::isnan(exact.lo[c])) {
        EXPECT_TRUE(std::isnan(drawn.lo[c])) << c;
        continue;
      }
      ASSERT_FALSE(std::isnan(drawn.lo[c])) << c;
      if (!(drawn.lo[c] <= exact.lo[c] && drawn.hi[c] >= exact.hi[c])) ++outside;
      if (!(drawn.lo[c] >= near.lo[c] && drawn.hi[c] <= near.hi[c])) ++outside;
    }
    EXPECT_EQ(outside, 0) << n;
    // Each spike in its own column; a column reaches beyond the noise only next to a spike's.
    std::vector<bool> spike_near(columns, false);
    for (Eigen::Index i : spikes) {
      const double x = whole.start + static_cast<double>(i) / whole.rate;
      const int c = std::min(columns - 1, static_cast<int>((x - x0) / per_column));
      if (whole.y[i] > 0)
        EXPECT_GE(drawn.hi[c], whole.y[i]) << i;
      else
        EXPECT_LE(drawn.lo[c], whole.y[i]) << i;
      for (int d = -1; d <= 1; ++d)
        if (c + d >= 0 && c + d < columns) spike_near[c + d] = true;
    }
    for (int c = 0; c < columns; ++c)
      if (!spike_near[c] && !std::isnan(drawn.lo[c])) {
        EXPECT_LE(drawn.hi[c], 1.0) << c;
        EXPECT_GE(drawn.lo[c], -1.0) << c;
      }
  }
}

// The study's figure (data/Makefile's FIG: a profile in m over a reference profile from another
// file, two ABA panels; space domain) from reduce_traces is the one load_traces gave, pixel for
// pixel: on the columns (regular files, with and without --range) at a length of 250 000
// samples, and on the grid (a short series).
TEST(Reduce, TheStudysFigureIsPixelIdentical) {
  const Eigen::Index n = 250000;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, 1);
  Frames est(n, 5), ref(n - 4321, 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = static_cast<double>(i) / 1000;
    est(i, 0) = 1e-4 * std::sin(x / 3) + 2e-6 * noise(rng);       // profile (m)
    est(i, 1) = 1e-4 * std::sin(x / 3 + 0.01);                    // profile_left (m)
    est(i, 2) = 3 * std::sin(x * 40) + 0.5 * noise(rng);          // aba_decoder
    est(i, 3) = 3 * std::sin(x * 40) + 0.5 * noise(rng);          // aba_left
    est(i, 4) = 2.5 * std::sin(x * 40 + 0.1) + 0.3 * noise(rng);  // aba_physics
    if (i == 123457) est(i, 3) += 40;                             // a dip's peak
  }
  for (Eigen::Index i = 0; i < ref.rows(); ++i)
    ref(i, 0) = 1e-4 * std::sin((static_cast<double>(i) / 1000 + 2.5) / 3);
  Header he = Header::make(5, Domain::space, 1000);
  he.set_channels({"profile", "profile_left", "aba_decoder", "aba_left", "aba_physics"},
                  {"m", "m", "m/s^2", "m/s^2", "m/s^2"});
  Header hr = Header::make(1, Domain::space, 1000);
  hr.set_start(2.5);
  hr.set_channels({"profile_left"}, {"m"});
  test::TempFile est_file, ref_file;
  test::write_stream(est_file.path(), he, est);
  test::write_stream(ref_file.path(), hr, ref);
  const std::vector<SeriesSpec> specs = {
      {est_file.path(), "profile", "predicted"},     {ref_file.path(), "profile_left", "true"},
      {est_file.path(), "aba_decoder", "predicted"}, {est_file.path(), "aba_left", "measured"},
      {est_file.path(), "aba_physics", "predicted"}, {est_file.path(), "aba_left", "measured"}};
  auto figure = [](std::vector<Trace> t, std::optional<std::pair<double, double>> range) {
    Figure f;
    f.title = "Test journey 12, left rail, physics-informed CNN";
    f.range = range;
    f.panels = {{t[0], t[1]}, {t[2], t[3]}, {t[4], t[5]}};
    return render(f);
  };
  for (auto range : std::vector<std::optional<std::pair<double, double>>>{
           std::nullopt, std::pair<double, double>{40.2, 61.7}}) {
    const std::vector<Trace> reduced_traces = reduce_traces(specs, plot_columns(1400), range);
    for (const auto& t : reduced_traces) EXPECT_LE(t.bins->size(), 1260u);
    const cv::Mat before = figure(load_traces(specs), range), now = figure(reduced_traces, range);
    EXPECT_EQ(cv::norm(before, now, cv::NORM_INF), 0) << (range ? "range" : "whole");
  }
  // On the grid (standard input's way): the first 30 000 samples, fewer than its bins.
  std::vector<Trace> whole = load_traces(specs), grid;
  for (auto& t : whole) {
    t.y.conservativeResize(30000);
    grid.push_back(reduced(t, Reducer::on_grid(kGridPerColumn * plot_columns(1400))));
  }
  EXPECT_EQ(cv::norm(figure(whole, std::nullopt), figure(grid, std::nullopt), cv::NORM_INF), 0);
}

TEST(Reduce, FilesAreCheckedAsLoadTracesChecksThem) {
  test::TempFile file, empty;
  Header h = Header::make(1, Domain::time, 100);
  h.set_channels({"a"}, {"m"});
  test::write_stream(file.path(), h, Frames::Ones(10, 1));
  test::write_stream(empty.path(), h, Frames(0, 1));
  EXPECT_NE(test::error_of([&] {
              reduce_traces({{file.path(), "b", "b"}}, 100, {});
            }).find("no channel 'b'"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] {
              reduce_traces({{empty.path(), "a", "a"}}, 100, {});
            }).find("no samples"),
            std::string::npos);
  const auto t = reduce_traces({{file.path(), "a", "a"}, {file.path(), "a", "b"}}, 100, {});
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].label, "b");
  EXPECT_EQ(t[0].unit, "mm");
  EXPECT_EQ(t[0].bins->hi[0], 1000.0);
  EXPECT_EQ(t[0].size(), 10);
}

// The trust companions (rtw-stream(5) "Trust channels"): a stream of a profile with its
// profile_valid and profile_sd, 5000 samples at 500 Hz (10 s from 2 s).
struct TrustStream {
  test::TempFile file;
  Eigen::VectorXd y, valid, sd;
  static constexpr double kStart = 2, kRate = 500;
  TrustStream() : y(5000), valid(5000), sd(5000) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0, 1);
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      y[i] = 1e-4 * std::sin(static_cast<double>(i) / 80) + 1e-6 * noise(rng);
      sd[i] = 2e-6 * (1 + static_cast<double>(i % 97) / 97);
      valid[i] = 1;
    }
    for (Eigen::Index i = 1000; i < 1500; ++i) valid[i] = 0;  // a span of 1 s
    valid[3000] = kNaN;                                       // NaN and 0.5 mean not valid
    valid[3001] = 0.5;
    sd[4200] = kNaN;  // unknown: no band from this sample
    Header h = Header::make(3, Domain::time, kRate);
    h.set_start(kStart);
    h.set_channels({"profile", "profile_valid", "profile_sd"}, {"m", "-", "m"});
    Frames f(y.size(), 3);
    f << y, valid, sd;
    test::write_stream(file.path(), h, f);
  }
  double x(Eigen::Index i) const { return kStart + static_cast<double>(i) / kRate; }
};

TEST(Companions, TheInvalidSpansAreThoseSamplesXRanges) {
  TrustStream s;
  const auto t = reduce_traces({{s.file.path(), "profile", "p"}}, plot_columns(1400), {});
  ASSERT_EQ(t[0].invalid.size(), 2u);
  // Sample i covers [x_i, x_i + 1 / rate): the span of samples 1000..1499 is [4 s, 5 s).
  EXPECT_EQ(t[0].invalid[0], std::make_pair(s.x(1000), s.x(1500)));
  EXPECT_EQ(t[0].invalid[1], std::make_pair(s.x(3000), s.x(3002)));
  EXPECT_DOUBLE_EQ(t[0].invalid[0].first, 4.0);
  EXPECT_DOUBLE_EQ(t[0].invalid[0].second, 5.0);
  // Within a zoom's range: only the part inside it.
  SeriesSpec zoom{s.file.path(), "profile", "p", std::pair<double, double>{4.5, 6.5}};
  const auto z = reduce_traces({zoom}, plot_columns(1400), {});
  ASSERT_EQ(z[0].invalid.size(), 1u);
  EXPECT_EQ(z[0].invalid[0], std::make_pair(s.x(1250), s.x(1500)));
  // --no-shade; and a series without a companion (the validity channel itself) has none.
  EXPECT_TRUE(reduce_traces({{s.file.path(), "profile", "p"}}, plot_columns(1400), {},
                            {.shade = false, .band = true})[0]
                  .invalid.empty());
  EXPECT_TRUE(reduce_traces({{s.file.path(), "profile_sd", "p"}}, plot_columns(1400), {})[0]
                  .invalid.empty());
}

TEST(Companions, InvalidRunsMergePerColumnAndStayBounded) {
  // Every other sample invalid, 10^6 samples over 100 columns (10^4 samples each): the runs
  // merge into one span that covers every invalid sample.
  SpanRecorder c = SpanRecorder::on_columns(0, 1000, 100, 0, 1000);
  for (int i = 0; i < 1000000; ++i) c.push(i % 2 == 0);
  ASSERT_EQ(c.runs().size(), 1u);
  EXPECT_EQ(c.runs()[0].first, 1);
  EXPECT_EQ(c.runs()[0].last, 999999);
  // Runs farther apart than a column stay apart: one invalid sample every 2.5 columns.
  SpanRecorder apart = SpanRecorder::on_columns(0, 1000, 100, 0, 1000);
  for (int i = 0; i < 1000000; ++i) apart.push(i % 25000 != 7);
  ASSERT_EQ(apart.runs().size(), 40u);
  for (std::size_t k = 0; k < 40; ++k)
    EXPECT_EQ(apart.runs()[k].first, static_cast<std::int64_t>(25000 * k + 7)) << k;
  // On the grid: exact while they fit, then at most `capacity`, every invalid sample inside a
  // run, and the valid gaps merged over shorter than the gap.
  SpanRecorder grid = SpanRecorder::on_grid(64);
  std::vector<std::int64_t> invalid;
  std::mt19937_64 rng(5);
  for (std::int64_t i = 0; i < 200000; ++i) {
    const bool bad = rng() % 1000 == 0;
    if (bad) invalid.push_back(i);
    grid.push(!bad);
    ASSERT_LE(grid.runs().size(), 64u) << i;
  }
  std::size_t k = 0;
  for (std::int64_t i : invalid) {
    while (k < grid.runs().size() && grid.runs()[k].last < i) ++k;
    ASSERT_LT(k, grid.runs().size()) << i;
    EXPECT_GE(i, grid.runs()[k].first) << i;
  }
  for (std::size_t r = 1; r < grid.runs().size(); ++r)
    EXPECT_GT(grid.runs()[r].first - grid.runs()[r - 1].last, grid.gap());
  SpanRecorder few = SpanRecorder::on_grid(64);
  for (int i = 0; i < 100; ++i) few.push(i != 10 && i != 11 && i != 50);
  ASSERT_EQ(few.runs().size(), 2u);
  EXPECT_EQ(few.runs()[0].first, 10);
  EXPECT_EQ(few.runs()[0].last, 11);
  EXPECT_EQ(few.runs()[1].first, 50);
}

TEST(Companions, TheBandIsTheEnvelopeOfYPlusMinusTwoSdPerColumn) {
  TrustStream s;
  const int columns = plot_columns(1400);
  for (const auto& range : std::vector<std::optional<std::pair<double, double>>>{
           std::nullopt, std::pair<double, double>{5.3, 6.1}}) {
    SeriesSpec spec{s.file.path(), "profile", "p", range};
    const Trace t = reduce_traces({spec}, columns, {})[0];
    ASSERT_TRUE(t.band);
    const double x0 = range ? range->first : s.kStart, x1 = range ? range->second : t.x_end();
    // The reference: y - 2 sd and y + 2 sd in mm, whole, as envelope() reduces a series.
    Trace lo = trace((s.y - 2 * s.sd) * 1e3, s.kRate, Domain::time),
          hi = trace((s.y + 2 * s.sd) * 1e3, s.kRate, Domain::time);
    lo.start = hi.start = s.kStart;
    const Envelope lo_env = envelope(lo, x0, x1, columns), hi_env = envelope(hi, x0, x1, columns);
    Trace band = t;
    band.bins = t.band;
    const Envelope drawn = envelope(band, x0, x1, columns);
    int differ = 0, filled = 0;
    for (int c = 0; c < columns; ++c) {
      if (std::isnan(lo_env.lo[c])) {  // no sample in the column, or only the one NaN sd
        EXPECT_TRUE(std::isnan(drawn.lo[c])) << c;
        continue;
      }
      ++filled;
      if (drawn.lo[c] != lo_env.lo[c] || drawn.hi[c] != hi_env.hi[c]) ++differ;
    }
    EXPECT_EQ(differ, 0);
    EXPECT_EQ(filled, range ? 400 : columns);  // 400 samples in the range: a column each
    // The band holds the series: y - 2 sd <= y <= y + 2 sd.
    const Envelope y = envelope(t, x0, x1, columns);
    for (int c = 0; c < columns; ++c)
      if (!std::isnan(drawn.lo[c])) {
        EXPECT_LT(drawn.lo[c], y.lo[c]) << c;
        EXPECT_GT(drawn.hi[c], y.hi[c]) << c;
      }
  }
  EXPECT_FALSE(reduce_traces({{s.file.path(), "profile", "p"}}, columns, {},
                             {.shade = true, .band = false})[0]
                   .band);
}

TEST(Companions, TheZoomSelectsExactlyTheSamplesInItsRange) {
  TrustStream s;
  const int columns = plot_columns(1400);
  // [5.3, 6.1) holds samples 1650 (x = 5.3) to 2049 (x = 6.098).
  SeriesSpec zoom{s.file.path(), "profile", "p", std::pair<double, double>{5.3, 6.1}};
  const auto t = reduce_traces({{s.file.path(), "profile", "p"}, zoom}, columns, {});
  const Bins& b = *t[1].bins;
  ASSERT_GT(b.size(), 0u);
  EXPECT_EQ(b.first.front(), 1650);
  EXPECT_EQ(b.last.back(), 2049);
  EXPECT_EQ(b.samples, 5000);  // the whole series was read, the zoom's bins are its range only
  // Every sample there in one of the 400 columns' bins (fewer samples than columns: one each).
  EXPECT_EQ(b.size(), 400u);
  Trace whole = trace(s.y * 1e3, s.kRate, Domain::time);
  whole.start = s.kStart;
  expect_same(envelope(t[1], 5.3, 6.1, columns), envelope(whole, 5.3, 6.1, columns), "zoom");
  // The first series on the figure's axis, unchanged by the zoom beside it.
  expect_same(envelope(t[0], s.kStart, t[0].x_end(), columns),
              envelope(whole, s.kStart, whole.x_end(), columns), "axis");
}

TEST(Render, ShadingTitlesAndTheZoomPanel) {
  TrustStream s;
  auto traces =
      reduce_traces({{s.file.path(), "profile", "p"},
                     {s.file.path(), "profile", "p", std::pair<double, double>{4.5, 5.5}}},
                    plot_columns(1400), {});
  Figure f;
  f.panels = {{traces[0]}, {traces[1]}};
  f.zoom = {{4.5, 5.5}};
  f.panel_titles = {"Profile", "Profile, zoom: 4.5 to 5.5 s"};
  const cv::Mat img = render(f);
  // Titles take 26 px above each panel; the zoom's own x axis 40 px more.
  const int top = 50 + 26, zoom_top = top + f.panel_height + 30 + 26 + 40;
  EXPECT_EQ(img.rows, zoom_top + f.panel_height + 60);
  // The first panel, 2..12 s: the invalid span [4, 5) s at columns 252..377 of 1260, shaded
  // to the bottom; in the zoom panel, [4.5, 5.5) s, its left half: columns 0..629.
  auto grey = [&](int row, int column) {
    const auto p = img.at<cv::Vec3b>(row, 110 + column);
    return p[0] == p[1] && p[1] == p[2] && p[0] > 190 && p[0] < 230;
  };
  EXPECT_TRUE(grey(top + f.panel_height - 3, 300));
  EXPECT_FALSE(grey(top + f.panel_height - 3, 500));
  EXPECT_TRUE(grey(zoom_top + f.panel_height - 3, 300));
  EXPECT_FALSE(grey(zoom_top + f.panel_height - 3, 900));
  // The titles: dark pixels in the strip above each panel, at the left.
  auto dark_above = [&](int panel_top) {
    int dark = 0;
    for (int row = panel_top - 26; row < panel_top; ++row)
      for (int col = 110; col < 300; ++col)
        if (img.at<cv::Vec3b>(row, col)[0] < 100) ++dark;
    return dark;
  };
  EXPECT_GT(dark_above(top), 50);
  EXPECT_GT(dark_above(zoom_top), 50);
  f.panel_titles = {"", ""};  // no title: nothing there
  f.zoom.reset();
  f.panels.pop_back();
  EXPECT_EQ(render(f).rows, 50 + f.panel_height + 60);
}

TEST(Render, TheLaterSeriesIsDrawnOnTop) {
  // Two equal series: the second (black, 1 px) covers the middle of the first (blue, 2 px).
  const Trace a = trace(Eigen::VectorXd::LinSpaced(3000, -1, 1), 100);
  Figure f;
  f.panels = {{a, a}};
  const cv::Mat img = render(f);
  const int x = 110 + 900;  // far from the legend
  int dark = 0, blue = 0;
  for (int row = 50; row < 50 + f.panel_height; ++row) {
    const auto p = img.at<cv::Vec3b>(row, x);
    if (p[0] < 90 && p[1] < 90 && p[2] < 90) ++dark;
    if (p[0] > 120 && p[2] < 100) ++blue;
  }
  EXPECT_GT(dark, 0);
  EXPECT_GT(blue, 0);
}

TEST(Render, TheLegendGoesToTheCornerTheDataLeaveFree) {
  // A falling line crosses the top-left and bottom-right corners: the legend (its dark label
  // text) moves to the top right; a rising one leaves the top left free, where it stays.
  auto legend_dark = [](const cv::Mat& img, int col0, int col1) {
    int dark = 0;
    for (int row = 56; row < 80; ++row)
      for (int col = col0; col < col1; ++col) {
        const auto p = img.at<cv::Vec3b>(row, col);
        dark += p[0] < 90 && p[1] < 90 && p[2] < 90;
      }
    return dark;
  };
  for (double slope : {-1.0, 1.0}) {
    Figure f;
    f.panels = {{trace(Eigen::VectorXd::LinSpaced(3000, -slope, slope), 100)}};
    const cv::Mat img = render(f);
    // Inside the plot area's frame (x 110 to width - 31).
    const int left = legend_dark(img, 112, 300),
              right = legend_dark(img, f.width - 300, f.width - 40);
    if (slope < 0) {
      EXPECT_EQ(left, 0);
      EXPECT_GT(right, 5);
    } else {
      EXPECT_GT(left, 5);
      EXPECT_EQ(right, 0);
    }
  }
}

}  // namespace
}  // namespace rtw::plot
