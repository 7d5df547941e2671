// The trust module (rtw/trust/trust.hpp, calibrate.hpp): the extent of a response, the local
// power, the validity companion's rules, the SD model file, the calibration, and the companions
// of two estimators (the Wiener filter's own SD, the double integrator's margins).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <deque>
#include <fstream>
#include <numbers>
#include <random>

#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/dsp/stages.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/stage/stage.hpp"
#include "rtw/trust/calibrate.hpp"
#include "rtw/trust/trust.hpp"
#include "rtw/wiener/stages.hpp"
#include "rtw/wiener/wiener.hpp"
#include "test_util.hpp"

namespace {

using rtw::DataError;
using rtw::Domain;
using rtw::Frames;
using rtw::Header;
namespace stage = rtw::stage;
namespace trust = rtw::trust;
using Eigen::Index;
using Eigen::VectorXd;

constexpr double kPi = std::numbers::pi;

// Runs a stage over frames pushed in blocks of `block`, returning the concatenated output.
Frames run_blocks(stage::Stage& s, const Frames& in, Index block) {
  std::vector<Frames> parts;
  for (Index i = 0; i < in.rows(); i += block) {
    parts.push_back(s.push(in.middleRows(i, std::min(block, in.rows() - i))));
    for (Frames d = s.drain(); d.rows() > 0; d = s.drain()) parts.push_back(d);
  }
  parts.push_back(s.finish());
  for (Frames d = s.drain(); d.rows() > 0; d = s.drain()) parts.push_back(d);
  Index n = 0, cols = 0;
  for (const auto& p : parts) n += p.rows(), cols = std::max<Index>(cols, p.cols());
  Frames out(n, cols);
  for (Index at = 0; const auto& p : parts) {
    if (p.rows() == 0) continue;
    out.middleRows(at, p.rows()) = p;
    at += p.rows();
  }
  return out;
}

int column(const Header& h, const std::string& name) {
  return h.channel_index(name);
}

// ---------------------------------------------------------------------------------------------
// energy_extent

// h[centre + k] = a^k for k >= 0 (a causal response: output j uses x[j - k], the past): the
// energy outside lags 0..L is a^(2 (L + 1)) of the whole (an infinite geometric series, the
// finite one's remainder below 1e-80), so the extent is the smallest L with a^(2 L + 2) <= tail,
// all of it before.
TEST(EnergyExtent, CausalGeometricResponse) {
  const double a = 0.9, tail = 0.01;
  const Index n = 4001, centre = 2000;
  VectorXd h = VectorXd::Zero(n);
  for (Index k = 0; centre + k < n; ++k) h(centre + k) = std::pow(a, static_cast<double>(k));
  const auto expected = static_cast<Index>(std::ceil(std::log(tail) / (2 * std::log(a)))) - 1;
  ASSERT_EQ(expected, 21);  // 0.9^44 = 0.0097 <= 0.01 < 0.9^42 = 0.0122: far from a tie
  const trust::Extent e = trust::energy_extent(h, centre, tail);
  EXPECT_EQ(e.before, expected);
  EXPECT_EQ(e.after, 0);
  // Mirrored (h[centre - k] = a^k): output j uses x[j + k], the future: all of it after.
  const trust::Extent m = trust::energy_extent(h.reverse(), n - 1 - centre, tail);
  EXPECT_EQ(m.before, 0);
  EXPECT_EQ(m.after, expected);
}

// h = a^|k|: total (1 + a^2) / (1 - a^2); the span -L..L leaves 2 a^(2L+2) / (1 + a^2) outside,
// the span -L..L+1 leaves a^(2L+2). The shortest span that leaves at most `tail` is the answer.
TEST(EnergyExtent, TwoSidedGeometricResponse) {
  const double a = 0.9, tail = 0.01;
  const Index n = 4001, centre = 2000;
  VectorXd h(n);
  for (Index i = 0; i < n; ++i) h(i) = std::pow(a, static_cast<double>(std::abs(i - centre)));
  // The shortest span: the smallest total length m = before + after + 1.
  Index best_before = -1, best_after = -1;
  for (Index m = 1; m < n && best_before < 0; ++m) {
    const Index l = (m - 1) / 2;
    const bool symmetric = (m - 1) % 2 == 0;
    const double outside =
        symmetric ? 2 * std::pow(a, 2.0 * l + 2) / (1 + a * a) : std::pow(a, 2.0 * l + 2);
    if (outside <= tail) {
      best_before = symmetric ? l : l + 1;  // the greedy growth takes the positive lag first
      best_after = l;
    }
  }
  ASSERT_EQ(best_before, 22);
  ASSERT_EQ(best_after, 21);
  // Two spans are equally short (one lag more on either side); either is the answer.
  const trust::Extent e = trust::energy_extent(h, centre, tail);
  EXPECT_EQ(e.before + e.after, best_before + best_after);
  EXPECT_TRUE((e.before == best_before && e.after == best_after) ||
              (e.before == best_after && e.after == best_before))
      << e.before << " " << e.after;
}

// A box on lags -3..+5 inside zeros: tail 0 takes the whole support and not one zero beyond.
TEST(EnergyExtent, TailZeroGivesTheWholeSupport) {
  VectorXd h = VectorXd::Zero(101);
  const Index centre = 50;
  for (Index k = -3; k <= 5; ++k) h(centre + k) = 0.25;
  const trust::Extent e = trust::energy_extent(h, centre, 0.0);
  EXPECT_EQ(e.before, 5);
  EXPECT_EQ(e.after, 3);
  // A zero response has no extent.
  const trust::Extent z = trust::energy_extent(VectorXd::Zero(11), 5);
  EXPECT_EQ(z.before, 0);
  EXPECT_EQ(z.after, 0);
}

// ---------------------------------------------------------------------------------------------
// LocalPower

// The direct computation: the whole signal band-passed by filtfilt, squared, the mean over the
// samples within half = floor(window rate / 2) of each (fewer at the ends).
VectorXd direct_power(const VectorXd& x, double rate, double window, double low, double high) {
  VectorXd y = x;
  if (low > 0 || high > 0) {
    using rtw::dsp::BandType;
    const bool high_ok = high > 0 && high < rate / 2;
    const rtw::dsp::Sos sos =
        low > 0 && high_ok ? rtw::dsp::design_butterworth(4, BandType::bandpass, {low, high}, rate)
        : low > 0          ? rtw::dsp::design_butterworth(4, BandType::highpass, {low}, rate)
                           : rtw::dsp::design_butterworth(4, BandType::lowpass, {high}, rate);
    y = rtw::dsp::filtfilt(sos, x);
  }
  const Index n = x.size(), half = static_cast<Index>(window * rate / 2);
  VectorXd p(n);
  for (Index i = 0; i < n; ++i) {
    const Index lo = std::max<Index>(0, i - half), hi = std::min<Index>(n - 1, i + half);
    double s = 0;
    for (Index k = lo; k <= hi; ++k) s += y(k) * y(k);
    p(i) = s / static_cast<double>(hi - lo + 1);
  }
  return p;
}

TEST(LocalPower, EqualsTheDirectComputationForEveryBlockSize) {
  const double rate = 200, window = 0.5;
  const Index n = 5000;
  VectorXd x = rtw::test::random_frames(n, 1, 11).col(0);
  for (Index i = 0; i < n; ++i) x(i) *= 1 + 0.8 * std::sin(2 * kPi * 0.1 * i / rate);
  const std::vector<std::pair<double, double>> bands = {
      {5, 20}, {0, 0}, {0, 3}, {30, 0}, {40, 100}};
  std::vector<VectorXd> expected;
  for (const auto& [lo, hi] : bands) expected.push_back(direct_power(x, rate, window, lo, hi));
  for (Index block : {Index{1}, Index{7}, Index{4096}, n}) {
    trust::LocalPower p(rate, window, bands);
    const Eigen::MatrixXd got = stage::run_kernel(p, x, block);
    ASSERT_EQ(got.rows(), n) << "block " << block;
    ASSERT_EQ(got.cols(), static_cast<Index>(bands.size()));
    for (std::size_t b = 0; b < bands.size(); ++b) {
      const double scale = expected[b].maxCoeff();
      ASSERT_GT(scale, 0);
      EXPECT_LE((got.col(static_cast<Index>(b)) - expected[b]).cwiseAbs().maxCoeff(), 1e-12 * scale)
          << "band " << bands[b].first << "-" << bands[b].second << " block " << block;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The validity companion

// y[j] = sum_k taps[k] x[j - k] (zero before the record), output held back `lag` frames as a
// block filter would.
class CausalFir : public stage::Kernel {
 public:
  CausalFir(VectorXd taps, Index lag) : taps_(std::move(taps)), lag_(lag) {}
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    for (Index i = 0; i < x.rows(); ++i) {
      history_.push_back(x(i, 0));
      double y = 0;
      const auto m = static_cast<Index>(history_.size());
      for (Index k = 0; k < taps_.size() && k < m; ++k)
        y += taps_(k) * history_[static_cast<std::size_t>(m - 1 - k)];
      held_.push_back(y);
    }
    const Index ready = std::max<Index>(0, static_cast<Index>(held_.size()) - lag_);
    return pop(ready);
  }
  Eigen::MatrixXd finish() override { return pop(static_cast<Index>(held_.size())); }

 private:
  Eigen::MatrixXd pop(Index n) {
    Eigen::MatrixXd out(n, 1);
    for (Index i = 0; i < n; ++i) out(i, 0) = held_.front(), held_.pop_front();
    return out;
  }
  VectorXd taps_;
  Index lag_;
  std::vector<double> history_;
  std::deque<double> held_;
};

std::unique_ptr<stage::Stage> fir_stage(const VectorXd& taps, Index lag) {
  stage::ChannelStage::Spec s;
  s.channels = {"x"};
  s.derive = [](const Header&, const stage::Channel& c) { return stage::Channel{"est", c.unit}; };
  s.kernel = [taps, lag](const Header&, const std::vector<int>&) {
    return std::make_unique<CausalFir>(taps, lag);
  };
  return std::make_unique<stage::ChannelStage>(std::move(s));
}

trust::Method fixed_extent(Index before, Index after) {
  trust::Method m;
  m.extent = [before, after](const Header&) { return trust::Extent{before, after}; };
  return m;
}

Header x_speed_header() {
  Header h = Header::make(2, Domain::time, 100);
  h.set_channels({"x", "speed"}, {"m/s^2", "m/s"});
  return h;
}

Frames clean_frames(Index n) {
  Frames f = rtw::test::random_frames(n, 2, 3);
  f.col(1).setConstant(20);  // m/s: well above the minimum speed
  return f;
}

// The validity a stream with flawed input samples `flaws` should get: output j is valid when
// j - before >= 0, j + after < n and no flaw lies in j - before .. j + after.
std::vector<double> expected_validity(Index n, Index before, Index after,
                                      const std::vector<Index>& flaws) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (Index j = 0; j < n; ++j) {
    bool ok = j - before >= 0 && j + after < n;
    for (Index f : flaws) ok = ok && !(f >= j - before && f <= j + after);
    v[static_cast<std::size_t>(j)] = ok ? 1.0 : 0.0;
  }
  return v;
}

std::vector<double> column_values(const Frames& f, int c) {
  std::vector<double> v(static_cast<std::size_t>(f.rows()));
  for (Index i = 0; i < f.rows(); ++i) v[static_cast<std::size_t>(i)] = f(i, c);
  return v;
}

TEST(TrustStage, CleanStreamInvalidOnlyAtTheEnds) {
  const Index n = 300, before = 17, after = 5;
  auto s = trust::with_trust(fir_stage(VectorXd::Ones(1), 9), fixed_extent(before, after), {});
  const Header h = s->header(x_speed_header());
  ASSERT_EQ(h.names(), (std::vector<std::string>{"x", "speed", "est", "est_valid"}));
  EXPECT_EQ(h.units()[3], "-");
  ASSERT_TRUE(h.get("trust_est"));
  EXPECT_NE(h.get("trust_est")->find("(17 and 5 samples)"), std::string::npos)
      << *h.get("trust_est");
  const Frames in = clean_frames(n);
  const Frames out = run_blocks(*s, in, 64);
  ASSERT_EQ(out.rows(), n);
  EXPECT_EQ(out.leftCols(2), in);
  // The identity kernel: the estimate is the input, but for the record's ends, faded in and out
  // over min(0.25 s, extent) samples before the estimator saw them (those are never valid).
  EXPECT_EQ(Eigen::MatrixXd(out.col(2).segment(before, n - before - after)),
            Eigen::MatrixXd(in.col(0).segment(before, n - before - after)));
  EXPECT_NE(out(0, 2), in(0, 0));
  const auto v = column_values(out, 3);
  for (Index j = 0; j < n; ++j)
    EXPECT_EQ(v[static_cast<std::size_t>(j)], (j < before || j >= n - after) ? 0.0 : 1.0)
        << "sample " << j;
}

// Slow samples [a, b) invalidate exactly the outputs that use one: [a - after, b + before).
TEST(TrustStage, SlowSpeedInvalidatesItsNeighbourhood) {
  const Index n = 400, before = 12, after = 4, a = 150, b = 170;
  trust::TrustOptions o;
  o.validity.min_speed = 1.0;
  auto s = trust::with_trust(fir_stage(VectorXd::Ones(1), 3), fixed_extent(before, after), o);
  s->header(x_speed_header());
  Frames in = clean_frames(n);
  in.col(1).segment(a, b - a).setConstant(0.5);
  in(b, 1) = 1.0;  // exactly the minimum: allowed
  const auto v = column_values(run_blocks(*s, in, 50), 3);
  for (Index j = 0; j < n; ++j) {
    const bool ends = j < before || j >= n - after;
    const bool slow = j >= a - after && j < b + before;
    EXPECT_EQ(v[static_cast<std::size_t>(j)], ends || slow ? 0.0 : 1.0) << "sample " << j;
  }
  // --min-speed 0: no check.
  o.validity.min_speed = 0;
  auto unchecked =
      trust::with_trust(fir_stage(VectorXd::Ones(1), 3), fixed_extent(before, after), o);
  unchecked->header(x_speed_header());
  EXPECT_EQ(column_values(run_blocks(*unchecked, in, 50), 3),
            expected_validity(n, before, after, {}));
}

// An input sample that its own X_valid marks invalid, a clipped one and a NaN one invalidate
// the same neighbourhoods; any value of X_valid but exactly 1 is invalid.
TEST(TrustStage, FlawedInputSamplesInvalidateTheirNeighbourhood) {
  const Index n = 500, before = 9, after = 21;
  trust::TrustOptions o;
  o.validity.clip = 10;
  Header h = Header::make(3, Domain::time, 100);
  h.set_channels({"x", "speed", "x_valid"}, {"m/s^2", "m/s", "-"});
  Frames in(n, 3);
  in.leftCols(2) = clean_frames(n);
  in.col(2).setOnes();
  in(100, 2) = 0;
  in(200, 2) = 0.5;
  in(250, 2) = std::nan("");
  in(300, 0) = 10;    // at the clipping level: clipped
  in(301, 0) = -9.9;  // below it: sound
  in(400, 0) = std::nan("");
  const std::vector<Index> flaws = {100, 200, 250, 300, 400};
  auto s = trust::with_trust(fir_stage(VectorXd::Ones(1), 0), fixed_extent(before, after), o);
  const Header out_h = s->header(h);
  ASSERT_EQ(out_h.names(), (std::vector<std::string>{"x", "speed", "x_valid", "est", "est_valid"}));
  const Frames out = run_blocks(*s, in, 33);
  EXPECT_EQ(column_values(out, 4), expected_validity(n, before, after, flaws));
}

// A causal FIR of m taps, its extent measured from its impulse response (Method::response):
// output j uses x[j - m + 1] .. x[j], so `before` is m - 1 and `after` 0; a flaw at sample f
// invalidates f .. f + m - 1.
TEST(TrustStage, MeasuredResponseGivesTheDirection) {
  const Index n = 400, m = 6, flaw = 200;
  const VectorXd taps = VectorXd::Constant(m, 1.0 / m);
  trust::Method method;
  method.response = [taps](const Header&) {
    CausalFir k(taps, 0);
    return trust::impulse_response(k, 128);
  };
  trust::TrustOptions o;
  o.validity.band_low = 0;  // the response itself
  o.validity.clip = 100;
  auto s = trust::with_trust(fir_stage(taps, 2), method, o);
  const Header h = s->header(x_speed_header());
  EXPECT_NE(h.get("trust_est")->find("(5 and 0 samples)"), std::string::npos)
      << *h.get("trust_est");
  Frames in = clean_frames(n);
  in(flaw, 0) = 1000;
  const Frames out = run_blocks(*s, in, 16);
  const auto v = column_values(out, 3);
  for (Index j = 0; j < n; ++j)
    EXPECT_EQ(v[static_cast<std::size_t>(j)], j < m - 1 || (j >= flaw && j < flaw + m) ? 0 : 1)
        << "sample " << j;
}

TEST(TrustStage, NoTrustReturnsThePlainStage) {
  auto plain = fir_stage(VectorXd::Ones(1), 3);
  stage::Stage* raw = plain.get();
  trust::TrustOptions o;
  o.none = true;
  auto s = trust::with_trust(std::move(plain), fixed_extent(3, 3), o);
  EXPECT_EQ(s.get(), raw);
  EXPECT_EQ(s->header(x_speed_header()).names(), (std::vector<std::string>{"x", "speed", "est"}));
  o.sd_model = "some.sd";
  EXPECT_THROW(trust::with_trust(fir_stage(VectorXd::Ones(1), 3), fixed_extent(3, 3), o),
               rtw::UsageError);
}

// With an SD model of an input and an estimate feature too (their local powers lag as block
// filters do).
TEST(TrustStage, EveryBlockSizeGivesTheSameOutput) {
  const Index n = 120;
  trust::SdModel m;
  m.unit = m.input_unit = "m/s^2";
  m.window = 0.1;
  m.floor = 0.01;
  m.features = {{trust::SdFeature::Source::input, 5, 20, 0.5},
                {trust::SdFeature::Source::estimate, 0, 0, 0.25}};
  rtw::test::TempFile model;
  trust::write_sd_model(model.path(), m);
  trust::TrustOptions o;
  o.validity.clip = 2.5;  // a few random samples are clipped
  o.sd_model = model.path();
  Frames in = clean_frames(n);
  in.col(1).segment(60, 5).setConstant(0.1);
  auto make = [&] {
    auto s = trust::with_trust(fir_stage(VectorXd::LinSpaced(4, 1, 4), 7), fixed_extent(6, 3), o);
    EXPECT_EQ(s->header(x_speed_header()).names(),
              (std::vector<std::string>{"x", "speed", "est", "est_valid", "est_sd"}));
    return s;
  };
  const Frames whole = run_blocks(*make(), in, n);
  ASSERT_EQ(whole.rows(), n);
  ASSERT_EQ(whole.cols(), 5);
  EXPECT_GT(whole.col(4).minCoeff(), std::sqrt(m.floor));
  for (Index block = 1; block <= n; ++block)
    ASSERT_EQ(run_blocks(*make(), in, block), whole) << "block " << block;
}

TEST(TrustStage, ANameClashIsADataError) {
  Header h = Header::make(3, Domain::time, 100);
  h.set_channels({"x", "speed", "est_valid"}, {"m/s^2", "m/s", "-"});
  auto s = trust::with_trust(fir_stage(VectorXd::Ones(1), 0), fixed_extent(1, 1), {});
  const std::string e = rtw::test::error_of([&] { s->header(h); });
  EXPECT_NE(e.find("'est_valid' already"), std::string::npos) << e;
  EXPECT_THROW(s->header(h), DataError);
}

// ---------------------------------------------------------------------------------------------
// The SD model file

trust::SdModel some_model() {
  trust::SdModel m;
  m.window = 0.3;
  m.floor = 1.0 / 3 * 1e-8;
  m.unit = "m";
  m.input_unit = "m/s^2";
  m.method = "profile from aba against reference";
  m.features = {{trust::SdFeature::Source::input, 1, 2, 0.1 / 7},
                {trust::SdFeature::Source::estimate, 0, 1, 2.5e-3},
                {trust::SdFeature::Source::input, 0, 0, 0}};
  m.fitted_on = {"a.rtw:b.rtw", "c.rtw:d.rtw"};
  return m;
}

TEST(SdModel, WriteReadRoundTrip) {
  const trust::SdModel m = some_model();
  rtw::test::TempFile f;
  trust::write_sd_model(f.path(), m);
  EXPECT_EQ(f.contents().rfind("RTWS1\n", 0), 0U);
  const trust::SdModel r = trust::read_sd_model(f.path());
  EXPECT_EQ(r.window, m.window);
  EXPECT_EQ(r.floor, m.floor);
  EXPECT_EQ(r.unit, m.unit);
  EXPECT_EQ(r.input_unit, m.input_unit);
  EXPECT_EQ(r.method, m.method);
  EXPECT_EQ(r.fitted_on, m.fitted_on);
  ASSERT_EQ(r.features.size(), m.features.size());
  for (std::size_t k = 0; k < m.features.size(); ++k) {
    EXPECT_EQ(r.features[k].source, m.features[k].source);
    EXPECT_EQ(r.features[k].low, m.features[k].low);
    EXPECT_EQ(r.features[k].high, m.features[k].high);
    EXPECT_EQ(r.features[k].gain, m.features[k].gain);
  }
  EXPECT_EQ(trust::print_sd_model(r), trust::print_sd_model(m));
  // sd = sqrt(floor + sum gain_k p_k).
  const VectorXd p = (VectorXd(3) << 2.0, 3.0, 5.0).finished();
  EXPECT_DOUBLE_EQ(m.sd(p), std::sqrt(m.floor + 2.0 * 0.1 / 7 + 3.0 * 2.5e-3));
}

// The message of reading a model file with `text`, and its source.
std::pair<std::string, std::string> read_error(const std::string& text, const std::string& path) {
  std::ofstream(path) << text;
  try {
    trust::read_sd_model(path);
  } catch (const DataError& e) {
    return {e.what(), e.source()};
  }
  return {"", ""};
}

TEST(SdModel, MalformedFilesAreDataErrors) {
  rtw::test::TempFile f;
  const std::string good = trust::print_sd_model(some_model());
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"RTWX1\n" + good.substr(6), "not an SD model"},
      {replaced("floor: ", "flour: "), "key 'floor' missing"},
      {replaced("unit: m\n", ""), "key 'unit' missing"},
      {replaced("kind: sd", "kind: wiener"), "kind is not 'sd'"},
      {replaced("floor: ", "floor: -"), "floor must not be negative"},
      {replaced("window: 0.3", "window: 0"), "window must be positive"},
      {replaced("window: 0.3", "window: abc"), "window: a finite number expected"},
      {replaced("input 1 2 ", "input 1 2 -"), "GAIN >= 0"},
      {replaced("input 1 2 ", "input 2 1 "), "LOW < HIGH"},
      {replaced("estimate 0 1", "output 0 1"), "the source is input or estimate"},
      {replaced("estimate 0 1 0.0025", "estimate 0 1"), "SOURCE LOW HIGH GAIN expected"},
      {replaced("estimate 0 1 0.0025", "estimate 0 1 0.0025 7"), "SOURCE LOW HIGH GAIN expected"},
  };
  for (const auto& [text, message] : cases) {
    const auto [what, source] = read_error(text, f.path());
    EXPECT_NE(what.find(message), std::string::npos) << "got '" << what << "' for\n" << text;
    EXPECT_EQ(source, f.path());
  }
  const auto [what, source] = read_error("", "/nonexistent/dir/model.sd");
  EXPECT_EQ(source, "/nonexistent/dir/model.sd");
}

// ---------------------------------------------------------------------------------------------
// The calibration

// An input whose local power varies ten times over 20 s, an estimate whose error has the
// variance floor + gain x (the input's local power in 5-20 Hz): the model rtw-calibrate fits
// predicts, through with_trust, the true SD within 10 %, and +-1.645 SD covers 90 % of the
// errors of a fresh journey.
struct Journey {
  VectorXd x, truth, y, true_sd;
};

constexpr double kRate = 200, kFloor = 1e-6, kGain = 4e-5;

Journey journey(Index n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Journey j;
  j.x.resize(n), j.truth.resize(n), j.y.resize(n), j.true_sd.resize(n);
  for (Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kRate;
    // Power 1 .. 10 (5.5 +- 4.5).
    j.x(i) = std::sqrt(5.5 + 4.5 * std::sin(2 * kPi * t / 20)) * normal(rng);
    j.truth(i) = 1e-3 * std::sin(2 * kPi * 0.7 * t);
  }
  trust::LocalPower p(kRate, 0.5, {{5, 20}});
  const Eigen::MatrixXd power = stage::run_kernel(p, j.x);
  for (Index i = 0; i < n; ++i) {
    j.true_sd(i) = std::sqrt(kFloor + kGain * power(i, 0));
    j.y(i) = j.truth(i) + j.true_sd(i) * normal(rng);
  }
  return j;
}

void write_journey(const Journey& j, const std::string& estimate, const std::string& reference) {
  Header he = Header::make(2, Domain::time, kRate);
  he.set_channels({"x", "y"}, {"m/s^2", "m"});
  Frames fe(j.x.size(), 2);
  fe.col(0) = j.x, fe.col(1) = j.y;
  rtw::test::write_stream(estimate, he, fe);
  Header hr = Header::make(1, Domain::time, kRate);
  hr.set_channels({"truth"}, {"m"});
  rtw::test::write_stream(reference, hr, Frames(j.truth));
}

// The SD a model predicts for a stream's x through with_trust (an identity estimator of x).
VectorXd predicted_sd(const VectorXd& x, const std::string& model) {
  trust::TrustOptions o;
  o.sd_model = model;
  stage::ChannelStage::Spec s;
  s.channels = {"x"};
  s.derive = [](const Header&, const stage::Channel&) { return stage::Channel{"y", "m"}; };
  s.kernel = [](const Header&, const std::vector<int>&) {
    return std::make_unique<CausalFir>(VectorXd::Ones(1), 0);
  };
  auto st =
      trust::with_trust(std::make_unique<stage::ChannelStage>(std::move(s)), fixed_extent(0, 0), o);
  Header h = Header::make(1, Domain::time, kRate);
  h.set_channels({"x"}, {"m/s^2"});
  const Header out = st->header(h);
  EXPECT_EQ(out.names(), (std::vector<std::string>{"x", "y", "y_valid", "y_sd"}));
  EXPECT_EQ(out.units()[3], "m");
  const Frames f = run_blocks(*st, Frames(x), 4096);
  return f.col(column(out, "y_sd"));
}

TEST(Calibration, RecoversAKnownModel) {
  const Index n = static_cast<Index>(600 * kRate);
  const Journey train = journey(n, 21);
  rtw::test::TempFile est, ref, model;
  write_journey(train, est.path(), ref.path());
  trust::CalibrateOptions o;
  o.pairs = {est.path() + ":" + ref.path()};
  o.estimate = "y";
  o.input = "x";
  o.reference = "truth";
  o.features = "input:5:20";
  const trust::SdModel m = trust::calibrate(o);
  EXPECT_EQ(m.unit, "m");
  EXPECT_EQ(m.input_unit, "m/s^2");
  ASSERT_EQ(m.features.size(), 1U);
  EXPECT_NEAR(m.features[0].gain, kGain, 0.1 * kGain);
  EXPECT_NEAR(m.floor, kFloor, 0.2 * kFloor);
  trust::write_sd_model(model.path(), m);

  const Journey test = journey(n, 22);
  const VectorXd sd = predicted_sd(test.x, model.path());
  ASSERT_EQ(sd.size(), n);
  const double worst = (sd.array() / test.true_sd.array() - 1).abs().maxCoeff();
  EXPECT_LT(worst, 0.10) << "the predicted SD against the true error SD";
  const VectorXd e = test.y - test.truth;
  Index inside = 0;
  for (Index i = 0; i < n; ++i) inside += std::abs(e(i)) <= 1.645 * sd(i);
  const double coverage = static_cast<double>(inside) / static_cast<double>(n);
  EXPECT_NEAR(coverage, 0.90, 0.02);
}

TEST(Calibration, AModelOfOtherUnitsIsRefused) {
  trust::SdModel m = some_model();
  m.input_unit = "m/s";
  rtw::test::TempFile model;
  trust::write_sd_model(model.path(), m);
  trust::TrustOptions o;
  o.sd_model = model.path();
  auto s = trust::with_trust(fir_stage(VectorXd::Ones(1), 0), fixed_extent(0, 0), o);
  Header h = Header::make(1, Domain::time, 100);
  h.set_channels({"x"}, {"m"});
  try {
    s->header(h);
    ADD_FAILURE() << "a model of other units was accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("the SD model is for m/s -> m, the estimate is m -> m"),
              std::string::npos)
        << e.what();
    EXPECT_EQ(e.source(), model.path()) << "the error names the model file";
  }
}

// ---------------------------------------------------------------------------------------------
// The estimators' own companions

// y = h * x + white noise of SD sigma, x white: the Wiener filter fitted on 60 s and applied to
// fresh data predicts (its own SD model) an SD whose mean is the RMS error it makes.
TEST(WienerOwnSd, MeanPredictedSdIsTheRmsError) {
  const double rate = 200, sigma = 0.05;
  const VectorXd h = (VectorXd(5) << 0.2, 0.5, 1.0, -0.4, 0.1).finished();
  auto system = [&](Index n, unsigned seed, VectorXd& x, VectorXd& y) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    x.resize(n), y.resize(n);
    for (Index i = 0; i < n; ++i) x(i) = normal(rng);
    for (Index i = 0; i < n; ++i) {
      double v = 0;
      for (Index k = 0; k < h.size() && k <= i; ++k) v += h(k) * x(i - k);
      y(i) = v + sigma * normal(rng);
    }
  };
  VectorXd x, y;
  system(static_cast<Index>(60 * rate), 31, x, y);
  rtw::wiener::WelchOptions w{rtw::wiener::segment_samples(4, rate), 0};
  w.overlap = w.segment / 2;
  rtw::wiener::CrossSpectra cs(w, rate);
  cs.add(x, y);
  rtw::wiener::Response r = rtw::wiener::fit(cs);
  r.input = "x", r.input_unit = "m/s^2", r.target = "y", r.target_unit = "m";
  rtw::test::TempFile response(rtw::wiener::serialize(r));

  const Index n = static_cast<Index>(120 * rate);
  VectorXd xt, yt;
  system(n, 32, xt, yt);
  rtw::wiener::ApplyOptions o;
  o.response = response.path();
  auto s = rtw::wiener::apply_stage(o);
  Header hin = Header::make(1, Domain::time, rate);
  hin.set_channels({"x"}, {"m/s^2"});
  const Header hout = s->header(hin);
  ASSERT_EQ(hout.names(),
            (std::vector<std::string>{"x", "x_wiener", "x_wiener_valid", "x_wiener_sd"}));
  const Frames out = run_blocks(*s, Frames(xt), 4096);
  ASSERT_EQ(out.rows(), n);
  double se = 0, sd = 0;
  Index valid = 0;
  for (Index i = 0; i < n; ++i) {
    if (!stage::is_valid(out(i, 2))) continue;
    const double e = out(i, 1) - yt(i);
    se += e * e, sd += out(i, 3), ++valid;
  }
  ASSERT_GT(valid, n / 2);
  const double rms = std::sqrt(se / valid), mean_sd = sd / valid;
  EXPECT_GT(rms, sigma * 0.9);  // the noise is most of the error
  EXPECT_NEAR(mean_sd, rms, 0.10 * rms) << "rms error " << rms;
}

// A sum of sines in band, doubly integrated by rtw-integrate's stage: a(t) = sum A sin(w t + p)
// has the zero-mean double integral -sum A / w^2 sin(w t + p).
struct DoubleIntegral {
  static constexpr double rate = 200;
  Index n = static_cast<Index>(120 * rate);
  Frames in;
  VectorXd truth;
  rtw::dsp::IntegrateStageOptions o;
  Header hin, hout;
  Frames out;
  DoubleIntegral() : in(n, 1), truth(n) {
    const std::vector<std::array<double, 3>> sines = {
        {1.0, 2.0, 0.3}, {0.5, 5.3, 1.1}, {0.2, 13.0, 2.0}};
    for (Index i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / rate;
      double a = 0, d = 0;
      for (const auto& [amp, f, phase] : sines) {
        const double w = 2 * kPi * f;
        a += amp * std::sin(w * t + phase);
        d -= amp / (w * w) * std::sin(w * t + phase);
      }
      in(i, 0) = a, truth(i) = d;
    }
    o.integrate.times = 2;
    auto s = rtw::dsp::integrate_stage(o);
    hin = Header::make(1, Domain::time, rate);
    hin.set_channels({"aba"}, {"m/s^2"});
    hout = s->header(hin);
    out = run_blocks(*s, in, 4096);
  }
};

// The extent in the header key trust_NAME is band_extent of the kernel's measured impulse
// response, and the validity is that extent's on a clean record.
TEST(IntegrateTrust, TheExtentIsTheMeasuredResponses) {
  const DoubleIntegral d;
  ASSERT_EQ(d.hout.names(),
            (std::vector<std::string>{"aba", "aba_displacement", "aba_displacement_valid"}));
  ASSERT_EQ(d.out.rows(), d.n);
  const double rate = DoubleIntegral::rate;
  const double fc =
      rtw::dsp::default_drift_cutoff(Domain::time, rtw::dsp::IntegrationMethod::spectral);
  const Index probe = std::max<Index>({1024, 2 * static_cast<Index>(std::ceil(16 / fc * rate / 2)),
                                       2 * static_cast<Index>(rtw::dsp::spectral_taps(rate, fc))});
  auto k = rtw::dsp::integrate_kernel(d.o, d.hin, 1);
  const VectorXd resp = trust::impulse_response(*k, probe);
  const trust::Extent e = trust::band_extent(resp, rate, d.o.trust.validity.band_low);
  EXPECT_GT(e.before, 0);
  EXPECT_GT(e.after, 0);
  const std::string want =
      "(" + std::to_string(e.before) + " and " + std::to_string(e.after) + " samples)";
  ASSERT_TRUE(d.hout.get("trust_aba_displacement"));
  EXPECT_NE(d.hout.get("trust_aba_displacement")->find(want), std::string::npos)
      << *d.hout.get("trust_aba_displacement") << " against " << want;
  for (Index i = 0; i < d.n; ++i)
    ASSERT_EQ(d.out(i, 2), i < e.before || i >= d.n - e.after ? 0.0 : 1.0) << "sample " << i;
}

// What the validity promises at a record cut from a run (sines at full amplitude from the
// first sample, the record's ends faded over 0.25 s): the extent is the band's (--band-low 1 Hz,
// 1 % of the response's energy outside), and the cut puts energy below the band, where the
// double integrator's 1 / w^2 is largest: the first valid samples still hold an error of up to
// a third of the answer's RMS (measured 0.31; without the fade 0.84), which decays to 1 % of
// it within 8 s. The calibrated SD reports it (its feature of the estimate's power below 1 Hz).
TEST(IntegrateTrust, ValidSamplesNearACut) {
  const DoubleIntegral d;
  ASSERT_EQ(d.out.rows(), d.n);
  const double rms = std::sqrt(d.truth.squaredNorm() / static_cast<double>(d.n));
  const auto far = static_cast<Index>(8 * DoubleIntegral::rate);
  Index valid = 0;
  double worst_valid = 0, middle = 0;
  Index middle_n = 0;
  for (Index i = 0; i < d.n; ++i) {
    const double e = std::abs(d.out(i, 1) - d.truth(i));
    if (!stage::is_valid(d.out(i, 2))) continue;
    worst_valid = std::max(worst_valid, e), ++valid;
    if (i >= far && i < d.n - far) middle += e * e, ++middle_n;
  }
  EXPECT_GT(valid, d.n / 2);
  EXPECT_LT(worst_valid, 0.35 * rms) << "the largest error of a valid sample";
  ASSERT_GT(middle_n, 0);
  EXPECT_LT(std::sqrt(middle / static_cast<double>(middle_n)), 0.01 * rms)
      << "the valid samples 8 s from the ends";
}

}  // namespace
