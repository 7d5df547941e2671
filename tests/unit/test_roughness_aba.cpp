// rtw-roughness --from-aba and --fit-transfer (roughness_from_aba, fit_aba_transfer): a sine of
// known amplitude through a known rational transfer lands in its band at its level; the interval
// covers a known band power at its confidence; the noise alone gives upper bounds; the fit
// recovers a known transfer behind a known contact filter at two speeds, with dirt spikes on the
// reference and a tone at a fixed wavelength in the ABA; the chi-square quantile against its
// exact forms; the transfer file round trip and its errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"
#include "test_util.hpp"

namespace rtw::condition {
namespace {

constexpr double kRate = 2000, kSpeed = 5;

// A transfer |H|^2 = h2(f) at 1/24-octave centres from 1 Hz to 1 kHz, no contact filter.
template <class F>
AbaTransfer transfer(F h2) {
  AbaTransfer t;
  t.contact_length = 0;
  for (double f = 1; f <= 1000; f *= std::pow(2.0, 1.0 / 24)) {
    t.frequency.push_back(f), t.gain2.push_back(h2(f));
    t.spread.push_back(0), t.windows.push_back(100);
  }
  return t;
}

// A journey at constant speed `speed` from track position 0: its ABA `aba(i)`, position, speed.
template <class F>
Signal journey(double seconds, F aba, double speed = kSpeed) {
  const auto n = static_cast<Eigen::Index>(seconds * kRate);
  Signal s{Header::make(3, Domain::time, kRate), Frames(n, 3)};
  s.header.set_channels({"aba", "position", "speed"}, {"m/s^2", "m", "m/s"});
  for (Eigen::Index i = 0; i < n; ++i)
    s.frames(i, 0) = aba(i), s.frames(i, 1) = speed * static_cast<double>(i) / kRate,
                s.frames(i, 2) = speed;
  return s;
}

TEST(Chi2Quantile, ExactForms) {
  // Two degrees of freedom: an exponential of mean 2. One: the square of a standard normal
  // (its 95 % quantile 1.959963984540054^2). The median of a large nu: nu (1 - 2 / (9 nu))^3
  // to O(1 / nu) (Wilson-Hilferty).
  for (double p : {0.001, 0.05, 0.5, 0.95, 0.999})
    EXPECT_NEAR(chi2_quantile(p, 2), -2 * std::log(1 - p), 1e-9 * -2 * std::log(1 - p)) << p;
  EXPECT_NEAR(chi2_quantile(0.95, 1), std::pow(1.959963984540054, 2), 1e-9);
  EXPECT_NEAR(chi2_quantile(0.5, 4000), 4000 * std::pow(1 - 2.0 / 36000, 3), 1e-3);
}

TEST(RoughnessFromAba, SineThroughTheSecondDerivative) {
  // A 10 um sine of 8 cm wavelength at 5 m/s (62.5 Hz); the ABA its second time derivative,
  // the transfer (2 pi f)^4 in power: 20 log10(10 / sqrt 2) = 16.99 dB in the 80 mm band.
  const double amplitude = 10e-6, f0 = kSpeed / 0.08, w0 = 2 * M_PI * f0;
  const Signal s = journey(24, [&](Eigen::Index i) {
    return -w0 * w0 * amplitude * std::sin(w0 * static_cast<double>(i) / kRate);
  });
  const auto t = transfer([](double f) { return std::pow(2 * M_PI * f, 4); });
  FromAbaOptions o;
  o.noise.density = 1e-12;
  const auto sp = roughness_from_aba(s, "aba", t, TrackOptions{}, RoughnessOptions{}, o);
  ASSERT_EQ(sp.sections.size(), 5u);  // 0-100 m, 120 m travelled
  const auto bands = roughness_bands();
  for (const auto& sec : sp.sections)
    for (std::size_t b = 0; b < bands.size(); ++b) {
      const auto i = static_cast<Eigen::Index>(b);
      if (bands[b].centre == 0.08) {
        EXPECT_NEAR(sec.level[i], 16.99, 0.5) << sec.start;
        EXPECT_LT(sec.lo[i], sec.level[i]);
        EXPECT_GT(sec.hi[i], sec.level[i]);
      } else if (std::isfinite(sec.level[i])) {
        EXPECT_LT(sec.level[i], 16.99 - 20) << sec.start << " " << bands[b].centre;
      }
    }
}

// The exact band power of a white profile density `density` (m^2/Hz in time) at kSpeed, as the
// estimator's 0.5 Hz bins of 2 s windows hold it; 0 for a band of fewer than 4 bins.
double band_power(const Band& b, double density) {
  const double df = 0.5;
  int bins = 0;
  for (int k = 1; k * df < 1000; ++k) {
    const double wavelength = kSpeed / (k * df);
    bins += wavelength <= b.longest && wavelength > b.shortest;
  }
  return bins < 4 ? 0 : density * bins * df;
}

TEST(RoughnessFromAba, IntervalCoversAKnownBandPower) {
  // White ABA of density S through a flat transfer g over white noise of density N: the
  // profile's density in time is (S - N) / g.
  const double S = 4e-4, N = 1e-4, g = 1e6;
  std::mt19937 rng(7);
  std::normal_distribution<double> white(0, std::sqrt(S * kRate / 2));
  const Signal s = journey(800, [&](Eigen::Index) { return white(rng); });
  FromAbaOptions o;
  o.noise.density = N;
  o.window = 10;  // three windows per section: 0.5 Hz bins
  const auto sp = roughness_from_aba(s, "aba", transfer([&](double) { return g; }), {}, {}, o);
  ASSERT_GT(sp.sections.size(), 150u);
  const auto bands = roughness_bands();
  int cells = 0, covered = 0, numbers = 0;
  double error = 0;
  for (std::size_t b = 0; b < bands.size(); ++b) {
    const double power = band_power(bands[b], (S - N) / g);
    if (power == 0) continue;
    const double truth = 10 * std::log10(power / 1e-12);
    for (const auto& sec : sp.sections) {
      const auto i = static_cast<Eigen::Index>(b);
      ++cells;
      if (std::isnan(sec.level[i])) {  // an upper bound: it holds the truth or not
        covered += truth <= sec.hi[i];
        continue;
      }
      ++numbers;
      covered += truth >= sec.lo[i] && truth <= sec.hi[i];
      error += sec.level[i] - truth;
    }
  }
  ASSERT_GT(cells, 1000);
  const double coverage = static_cast<double>(covered) / cells;
  EXPECT_GT(coverage, 0.85);
  EXPECT_LT(coverage, 0.95);
  EXPECT_GT(numbers, 0.9 * cells);            // the signal is 5 dB above the noise
  EXPECT_LT(std::abs(error / numbers), 0.3);  // dB
}

TEST(RoughnessFromAba, TheTransfersSpreadWidensTheInterval) {
  std::mt19937 rng(8);
  std::normal_distribution<double> white(0, std::sqrt(4e-4 * kRate / 2));
  const Signal s = journey(100, [&](Eigen::Index) { return white(rng); });
  auto exact = transfer([](double) { return 1e6; });
  auto spread = exact;
  for (auto& v : spread.spread) v = 0.5;  // ln ratio SD 0.5 per window: 2.2 dB
  FromAbaOptions o;
  o.window = 10;
  const auto a = roughness_from_aba(s, "aba", exact, {}, {}, o);
  const auto b = roughness_from_aba(s, "aba", spread, {}, {}, o);
  ASSERT_EQ(a.sections.size(), b.sections.size());
  const Eigen::Index i = 5;  // 125 mm
  for (std::size_t k = 0; k < a.sections.size(); ++k) {
    EXPECT_EQ(a.sections[k].level[i], b.sections[k].level[i]);
    // Three windows: 1.645 x 2.17 dB / sqrt 3 = 2.06 dB (and the median's own), in quadrature.
    const double g =
        1.6448536269514722 * 10 / std::log(10.0) * 0.5 * std::sqrt(1.0 / 3 + M_PI / 2 / 100);
    EXPECT_NEAR(b.sections[k].hi[i] - b.sections[k].level[i],
                std::hypot(a.sections[k].hi[i] - a.sections[k].level[i], g), 1e-9);
  }
}

TEST(RoughnessFromAba, NoiseAloneGivesUpperBounds) {
  const double N = 1e-4;
  std::mt19937 rng(9);
  std::normal_distribution<double> white(0, std::sqrt(N * kRate / 2));
  const Signal s = journey(100, [&](Eigen::Index) { return white(rng); });
  FromAbaOptions o;
  o.noise.density = N;
  const auto sp = roughness_from_aba(s, "aba", transfer([](double) { return 1e6; }), {}, {}, o);
  int cells = 0, bounds = 0;
  for (const auto& sec : sp.sections)
    for (Eigen::Index i = 0; i < sec.hi.size(); ++i)
      if (std::isfinite(sec.hi[i])) {
        ++cells;
        if (std::isnan(sec.level[i])) {
          ++bounds;
          EXPECT_TRUE(std::isnan(sec.lo[i]));
        }
      }
  ASSERT_GT(cells, 200);
  EXPECT_GT(static_cast<double>(bounds) / cells, 0.9);
  // The CSV carries the interval columns.
  EXPECT_EQ(roughness_csv(sp).substr(0, 40), "wavelength,limit,s0,s0_lo,s0_hi,s20,s20_");
}

// A training pair at `speed`: a rough profile in space (white in 3 mm - 1 m, 1 um per band),
// the reference its samples at the frames with dirt spikes (100 um, one frame, 1 per metre),
// the ABA its contact-filtered version (12.5 mm running mean: 25 grid points) through the second
// time derivative, plus a gear-mesh tone of 0.5 m/s^2 at 45 mm wavelength.
Signal training_pair(double speed, unsigned seed) {
  const double length = 300, dx = 0.0005, contact = 0.0125;
  const auto m = static_cast<Eigen::Index>(length / dx);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Eigen::VectorXd z(m);
  double lp = 0;  // a first-order low-pass of white noise: a red profile
  for (Eigen::Index i = 0; i < m; ++i) z[i] = lp = 0.98 * lp + 2e-7 * g(rng);
  // The running mean over the contact length.
  const auto half = static_cast<Eigen::Index>(contact / dx / 2);
  Eigen::VectorXd c = Eigen::VectorXd::Zero(m);
  for (Eigen::Index i = half; i + half < m; ++i) c[i] = z.segment(i - half, 2 * half + 1).mean();
  const auto n = static_cast<Eigen::Index>((length - 1) / speed * kRate);
  Signal s{Header::make(4, Domain::time, kRate), Frames(n, 4)};
  s.header.set_channels({"aba", "position", "speed", "profile"}, {"m/s^2", "m", "m/s", "m"});
  auto at = [&](const Eigen::VectorXd& v, double x) {
    const double u = x / dx;
    const auto k = static_cast<Eigen::Index>(u);
    return v[k] + (u - static_cast<double>(k)) * (v[k + 1] - v[k]);
  };
  const double dt = 1 / kRate;
  std::uniform_real_distribution<double> u(0, 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = 0.5 + speed * static_cast<double>(i) * dt;
    // The second time derivative of the filtered profile by central differences.
    const double a = (at(c, x + speed * dt) - 2 * at(c, x) + at(c, x - speed * dt)) / (dt * dt);
    s.frames(i, 0) = a + 0.5 * std::sin(2 * M_PI * x / 0.045);
    s.frames(i, 1) = x, s.frames(i, 2) = speed;
    s.frames(i, 3) = at(z, x) + (u(rng) < speed * dt ? 100e-6 : 0);
  }
  return s;
}

TEST(FitAbaTransfer, RecoversTheSecondDerivativeBehindTheContactFilter) {
  const std::vector<Signal> pairs = {training_pair(3.5, 1), training_pair(7, 2)};
  TransferFitOptions o;
  o.window = 10;
  o.lines = {0.045};
  o.contact_length = 0.0125;
  o.noise.density = 0;
  o.shortest_reference = 0.01;
  const AbaTransfer t = fit_aba_transfer(pairs, "aba", "profile", TrackOptions{}, o);
  // The central difference's own response: (2 sin(pi f dt) / dt)^4 in power.
  auto exact = [](double f) { return std::pow(2 * std::sin(M_PI * f / kRate) * kRate, 4); };
  int checked = 0;
  for (std::size_t k = 0; k < t.frequency.size(); ++k) {
    const double f = t.frequency[k];
    if (f < 5 || f > 300) continue;
    EXPECT_NEAR(std::log(t.gain2[k] / exact(f)), 0, 0.15) << f;  // 0.65 dB
    ++checked;
  }
  EXPECT_GT(checked, 25);
  // Without the despiking, the spikes' power in the reference takes the transfer down at the
  // short wavelengths; without the line, the tone takes it up near 45 mm.
  TransferFitOptions raw = o;
  raw.despike_length = 0;
  const AbaTransfer spiky = fit_aba_transfer(pairs, "aba", "profile", TrackOptions{}, raw);
  raw = o;
  raw.lines.clear();
  const AbaTransfer toned = fit_aba_transfer(pairs, "aba", "profile", TrackOptions{}, raw);
  auto gain_at = [](const AbaTransfer& a, double f) { return a.at(f, 1e9); };  // C = 1
  EXPECT_LT(gain_at(spiky, 250) / exact(250), 0.7);
  EXPECT_GT(gain_at(toned, 7 / 0.045) / exact(7 / 0.045), 1.5);
  EXPECT_NEAR(std::log(gain_at(t, 7 / 0.045) / exact(7 / 0.045)), 0, 0.15);
}

TEST(AbaTransfer, ContactFilterAndLines) {
  AbaTransfer t = transfer([](double) { return 4.0; });
  t.contact_length = 0.012;
  t.lines = {0.045};
  // sinc^2 of 12 mm over the wavelength: zero at 12 mm, 0.405 at 24 mm (sinc(1/2) = 2 / pi).
  EXPECT_NEAR(t.at(5 / 0.012, 5), 0, 1e-12);
  EXPECT_NEAR(t.at(5 / 0.024, 5), 4 * 4 / (M_PI * M_PI), 1e-9);
  EXPECT_TRUE(t.on_line(7 / 0.046, 7));
  EXPECT_FALSE(t.on_line(7 / 0.05, 7));
  EXPECT_EQ(t.at(0.5, 5), 0);  // below the first centre
}

TEST(AbaTransfer, FileRoundTripAndErrors) {
  AbaTransfer t = transfer([](double f) { return f * f; });
  t.lines = {0.045, 0.0225};
  const AbaTransfer back = parse_transfer(format_transfer(t), "t");
  EXPECT_EQ(back.frequency, t.frequency);
  EXPECT_EQ(back.gain2, t.gain2);
  EXPECT_EQ(back.lines, t.lines);
  EXPECT_EQ(back.windows, t.windows);
  EXPECT_EQ(back.contact_length, t.contact_length);
  auto fails = [](const std::string& text, const std::string& what) {
    try {
      parse_transfer(text, "t.transfer");
      ADD_FAILURE() << text;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  fails("band: 1 2 0 3\nband: 1 2 0 3\n", "t.transfer:2: band frequencies must increase");
  fails("band: 1 2 0 3\n", "fewer than two bands");
  fails("contact_length: x\n", "t.transfer:1: not a number: x");
  fails("colour: 3\n", "unknown key");
  fails("contact_length: 1\ncontact_length: 1\n", "repeated key");
}

TEST(RoughnessFromAba, StopsAndRollBacksAreLeftOutAndTheStreamIsTheWhole) {
  // -1 to 140 m at 5 m/s of white ABA, but a stop at 50 m (a section of unsteady speed) and a
  // roll back from 101 m to 98 m (the windows [80, 100) and [100, 120) entered twice): those
  // three sections are left out, the others kept; read block by block, the same bit for bit.
  std::mt19937 rng(4);
  std::normal_distribution<double> white(0, 1);
  std::vector<double> xs, vs;
  double x = -1;
  auto go = [&](double to, double v) {
    while (v > 0 ? x < to : x > to) x += v / kRate, xs.push_back(x), vs.push_back(v);
  };
  go(49, 5);
  for (double v = 5; v > 0.01; v *= 0.999) x += v / kRate, xs.push_back(x), vs.push_back(v);
  for (double v = 0.01; v < 5; v *= 1.001) x += v / kRate, xs.push_back(x), vs.push_back(v);
  go(101, 5), go(98, -2), go(140, 5);
  const auto n = static_cast<Eigen::Index>(xs.size());
  Signal s{Header::make(3, Domain::time, kRate), Frames(n, 3)};
  s.header.set_channels({"aba", "position", "speed"}, {"m/s^2", "m", "m/s"});
  for (Eigen::Index i = 0; i < n; ++i)
    s.frames(i, 0) = white(rng), s.frames(i, 1) = xs[static_cast<std::size_t>(i)],
                s.frames(i, 2) = vs[static_cast<std::size_t>(i)];
  const auto t = transfer([](double) { return 1e6; });
  const auto whole = roughness_from_aba(s, "aba", t, {}, {}, {});
  std::vector<double> starts;
  for (const auto& sec : whole.sections) starts.push_back(sec.start);
  EXPECT_EQ(starts, (std::vector<double>{0, 20, 60, 120}));
  EXPECT_EQ(whole.left_out, 3);
  test::TempFile file;
  test::write_stream(file.path(), s.header, s.frames);
  Input in(file.path());
  StreamReader reader(in);
  const auto streamed = roughness_from_aba(reader, "aba", t, {}, {}, {});
  EXPECT_EQ(roughness_csv(streamed), roughness_csv(whole));
}

TEST(RoughnessFromAba, BadInput) {
  const auto t = transfer([](double) { return 1.0; });
  Signal s = journey(10, [](Eigen::Index) { return 0.0; });
  EXPECT_THROW(roughness_from_aba(s, "position", t, {}, {}, {}), DataError);  // not an ABA
  Signal nospeed{Header::make(2, Domain::time, kRate), Frames(s.frames.leftCols(2))};
  nospeed.header.set_channels({"aba", "position"}, {"m/s^2", "m"});
  EXPECT_THROW(roughness_from_aba(nospeed, "aba", t, {}, {}, {}), DataError);
  FromAbaOptions bad;
  bad.window = -1;
  EXPECT_THROW(roughness_from_aba(s, "aba", t, {}, {}, bad), UsageError);
  EXPECT_THROW(fit_aba_transfer({}, "aba", "profile", {}, {}), UsageError);
}

}  // namespace
}  // namespace rtw::condition
