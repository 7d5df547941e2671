// rtw-defects in bounded memory: stats::exact_medians against std::nth_element, and
// find_defects_stream (the journey read block by block, statistics by passes over spilled
// blocks) against an oracle that searches the whole profile at once (one FFT per template over
// the whole journey, medians by std::nth_element, the band by filtfilt, the profile by
// track_profile; the decision rules are the library's): the same detections for several block
// sizes, in the time and space domains, from an ABA and from a profile channel, forwards and
// backwards, with and without a speed channel; find_defects (a journey in memory) as the
// stream; MarksWriter and write_marks against the marks computed frame by frame.
#include <gtest/gtest.h>

#include <functional>

#include <cmath>
#include <complex>
#include <iostream>
#include <random>
#include <unsupported/Eigen/FFT>

#include "../../src/condition/defects_detail.hpp"  // the decision rules the oracle shares
#include "rtw/condition/defects.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/stats/select.hpp"
#include "rtw/synth/synth.hpp"
#include "test_util.hpp"

namespace rtw {
namespace {

// ---------------------------------------------------------------------------------------------
// exact_medians

// The median as the condition tools take it: nth_element at n / 2 of the finite values.
double reference_median(std::vector<double> v) {
  std::erase_if(v, [](double e) { return !std::isfinite(e); });
  if (v.empty()) return std::nan("");
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::vector<double> streamed_medians(const std::vector<std::vector<double>>& series,
                                     std::size_t collect, std::size_t stretch) {
  return stats::exact_medians(
      series.size(),
      [&](const stats::SelectVisit& visit) {
        // The series interleaved in stretches, as the blocks of rtw-defects give them.
        for (std::size_t at = 0;; at += stretch) {
          bool any = false;
          for (std::size_t k = 0; k < series.size(); ++k)
            if (at < series[k].size()) {
              any = true;
              visit(k, series[k].data() + at, std::min(stretch, series[k].size() - at));
            }
          if (!any) break;
        }
      },
      collect);
}

TEST(ExactMedians, AsNthElementWithTiesNaNAndInfinities) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal(0, 1);
  std::uniform_int_distribution<int> small(-3, 3);
  std::vector<std::vector<double>> series;
  for (std::size_t n : {0, 1, 2, 3, 10, 1000, 100001, 250000}) {
    std::vector<double> gauss(n), ties(n), mixed(n), tiny(n);
    for (std::size_t i = 0; i < n; ++i) {
      gauss[i] = 1e-5 * normal(rng);
      ties[i] = small(rng);  // a few values, each many times: the median is a tie
      mixed[i] = i % 7 == 0 ? std::nan("") : i % 11 == 0 ? HUGE_VAL : normal(rng) * 1e3;
      // Signed zeros, subnormals and the extremes.
      const double pick[] = {0.0, -0.0, 4.9e-324, -4.9e-324, 1e308, -1e308, -HUGE_VAL};
      tiny[i] = pick[i % 7] * (i % 3 == 0 ? 1 : -1);
    }
    for (auto* v : {&gauss, &ties, &mixed, &tiny}) series.push_back(*v);
  }
  series.push_back(std::vector<double>(5000, std::nan("")));  // no finite value: NaN
  series.push_back(std::vector<double>(70000, 0.25));         // one value, all 64 bits fixed
  // collect 0: every level of 16 bits counted (the bin of one key); 16: gathered early;
  // the default.
  for (std::size_t collect : {std::size_t{0}, std::size_t{16}, std::size_t{1} << 16})
    for (std::size_t stretch : {std::size_t{1000}, std::size_t{65536}}) {
      const auto got = streamed_medians(series, collect, stretch);
      ASSERT_EQ(got.size(), series.size());
      for (std::size_t k = 0; k < series.size(); ++k) {
        const double want = reference_median(series[k]);
        EXPECT_TRUE(got[k] == want || (std::isnan(got[k]) && std::isnan(want)))
            << "series " << k << " (" << series[k].size() << " values) collect " << collect << ": "
            << got[k] << " != " << want;
      }
      EXPECT_LE(stats::exact_medians_passes(), 5);
      if (collect == 0) {
        EXPECT_EQ(stats::exact_medians_passes(), 4);
      }
    }
}

// ---------------------------------------------------------------------------------------------
// The oracle: the search of the whole profile at once, as rtw-defects did before it streamed.

namespace oracle {

using namespace condition::detail;
using condition::Detection;

// c[i] = sum_j t[j] z[i + j - half] for the interior (NaN where the window leaves the signal),
// by one FFT of the whole profile.
Eigen::VectorXd correlate(const Eigen::VectorXd& z, const Template& m) {
  const Eigen::Index n = z.size();
  std::size_t nfft = 1;
  while (nfft < static_cast<std::size_t>(n) + 4096) nfft <<= 1;
  std::vector<double> x(nfft, 0.0), k(nfft, 0.0), out;
  for (Eigen::Index i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = z[i];
  for (Eigen::Index j = 0; j < m.t.size(); ++j) k[static_cast<std::size_t>(j)] = m.t[j];
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> zf, kf;
  fft.fwd(zf, x);
  fft.fwd(kf, k);
  for (std::size_t i = 0; i < kf.size(); ++i) kf[i] *= zf[i];
  fft.inv(out, kf);
  Eigen::VectorXd c = Eigen::VectorXd::Constant(n, std::nan(""));
  for (Eigen::Index i = m.half; i + m.half < n; ++i)
    c[i] = out[static_cast<std::size_t>(i + m.half)];
  return c;
}

// 1.4826 MAD of the finite values.
double robust_sigma(const Eigen::VectorXd& v) {
  std::vector<double> x;
  for (double e : v)
    if (std::isfinite(e)) x.push_back(e);
  const double m = median(x);
  for (double& e : x) e = std::abs(e - m);
  return 1.4826 * median(x);
}

std::vector<Detection> isolated(const condition::TrackProfile& p, int rail,
                                const condition::DetectOptions& o) {
  const std::vector<Template> bank = template_bank(p.spacing, p.z.size(), o);
  if (bank.empty()) return {};
  const Eigen::Index n = p.z.size();
  std::vector<Eigen::VectorXd> depth, snr;
  for (const auto& m : bank) {
    Eigen::VectorXd d = -correlate(p.z, m) / m.norm2;
    snr.push_back(d / std::max(robust_sigma(d), 1e-15));
    depth.push_back(std::move(d));
  }
  Eigen::VectorXd score = Eigen::VectorXd::Zero(n);
  for (std::size_t k = 0; k < bank.size(); ++k)
    for (Eigen::Index i = 0; i < n; ++i) {
      const double s = std::abs(snr[k][i]);
      if (std::isfinite(s) && std::abs(depth[k][i]) >= o.min_depth && s > score[i]) score[i] = s;
    }
  ResponseView v{n, 0, n, {}, {}, score.data(), p.z.data(), 0, n, p.start, p.spacing};
  for (std::size_t k = 0; k < bank.size(); ++k)
    v.depth.push_back(depth[k].data()), v.snr.push_back(snr[k].data());
  std::vector<Candidate> cand;
  for (Eigen::Index i = 0; i < n; ++i)
    if (is_candidate(v, i, o)) cand.push_back(judge(bank, v, i, rail, o));
  return place(std::move(cand));
}

std::vector<Detection> corrugation(const condition::TrackProfile& p, int rail,
                                   const condition::DetectOptions& o) {
  const auto sos = corrugation_bandpass(p.spacing, o);
  const Eigen::Index n = p.z.size(), w = corrugation_window(p.spacing, o);
  if (sos.rows() == 0 || n <= 2 * w || n <= dsp::effective_padlen(sos, {})) return {};
  const Eigen::VectorXd b = dsp::filtfilt(sos, p.z);
  Eigen::VectorXd cum(n + 1), rms = Eigen::VectorXd::Zero(n);
  cum[0] = 0;
  for (Eigen::Index i = 0; i < n; ++i) cum[i + 1] = cum[i] + b[i] * b[i];
  std::vector<double> inner;
  for (Eigen::Index i = w / 2; i + w / 2 < n; ++i) {
    rms[i] =
        std::sqrt((cum[i + w / 2 + 1] - cum[i - w / 2]) / static_cast<double>(2 * (w / 2) + 1));
    inner.push_back(rms[i]);
  }
  const double base = median(inner),
               level = std::max(o.corrugation_ratio * base, o.corrugation_min_rms);
  std::vector<Detection> out;
  const Eigen::Index min_run = std::lround(o.corrugation_min_length / p.spacing);
  for (Eigen::Index i = 0; i < n;) {
    Eigen::Index j = i;
    while (j < n && rms[j] > level) ++j;
    if (j - i >= min_run && j > i) {
      int crossings = 0;
      for (Eigen::Index k = i + 1; k < j; ++k) crossings += (b[k - 1] < 0) != (b[k] < 0);
      out.push_back(corrugation_patch(rail, p.x(i), p.x(j - 1),
                                      std::vector<double>(rms.data() + i, rms.data() + j),
                                      crossings, base, o));
    }
    i = std::max(j, i + 1);
  }
  return out;
}

condition::JourneyDefects find_defects(const Signal& journey, const condition::DefectsOptions& o) {
  condition::JourneyDefects j;
  for (const auto& [name, rail] : condition::defect_channels(journey.header, o.channels)) {
    condition::TrackProfile p = condition::track_profile(journey, name, o.track);
    j.lo[rail] = p.start, j.hi[rail] = p.end();
    const auto hp = search_highpass(p.spacing, o.detect);
    if (hp.rows() > 0 && p.z.size() > dsp::effective_padlen(hp, {})) p.z = dsp::filtfilt(hp, p.z);
    const auto found =
        assemble(corrugation(p, rail, o.detect), isolated(p, rail, o.detect), o.detect);
    j.defects.insert(j.defects.end(), found.begin(), found.end());
  }
  return j;
}

// The marks of one rail frame by frame: the depth of the last defect whose extent holds the
// frame's track position.
Eigen::VectorXd marks(const Eigen::VectorXd& x, const std::vector<Detection>& defects, int rail) {
  Eigen::VectorXd m = Eigen::VectorXd::Zero(x.size());
  for (Eigen::Index i = 0; i < m.size(); ++i)
    for (const auto& d : defects)
      if (d.rail == rail && std::abs(x[i] - d.position) <= 0.5 * d.length) m[i] = d.depth;
  return m;
}

}  // namespace oracle

// ---------------------------------------------------------------------------------------------
// find_defects_stream

using condition::DefectKind;
using condition::Detection;
using synth::Defect;

// Welds, a dipped joint, squats, a corrugation patch and a run of short dips (merged into a
// patch) on the left rail; the right rail the same shifted by 3 m.
std::vector<Defect> defects_of(int rail) {
  const double s = rail == 0 ? 0 : 3;
  std::vector<Defect> d = {{rail, DefectKind::weld, 20 + s, 0.4, 0.3e-3},
                           {rail, DefectKind::weld, 45 + s, 0.6, -0.2e-3},
                           {rail, DefectKind::dipped_joint, 70 + s, 1.0, 2e-3},
                           {rail, DefectKind::squat, 90 + s, 0.03, 0.2e-3},
                           {rail, DefectKind::corrugation, 110 + s, 3, 30e-6, 0.05}};
  for (int k = 0; k < 6; ++k)
    d.push_back({rail, DefectKind::squat, 128 + s + 0.5 * k, 0.03, 0.15e-3});
  return d;
}

double height(const std::vector<Defect>& ds, double x) {
  double z = 0;
  for (const auto& d : ds) z += d.height(x);
  return z;
}

// A time-domain journey over 160 m of track at 2000 Hz and 7-13 m/s: aba_left (m/s^2, v^2 z''
// of the left rail, plus noise), profile_right (m, the right rail plus noise), position (from
// 250 m, or backwards from 410 m), speed (optional), align_shift 0.125 m.
Signal time_journey(bool backwards, bool with_speed) {
  const double rate = 2000, length = 160, h = 1e-3;
  const auto left = defects_of(0), right = defects_of(1);
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> xs, vs;
  for (double x = 0, t = 0; x < length; t += 1 / rate) {
    const double v = 10 + 3 * std::sin(2 * M_PI * t / 7);
    x += v / rate;
    xs.push_back(x), vs.push_back(v);
  }
  const auto n = static_cast<Eigen::Index>(xs.size());
  const int nc = with_speed ? 4 : 3;
  Signal s{Header::make(nc, Domain::time, rate), Frames(n, nc)};
  if (with_speed)
    s.header.set_channels({"aba_left", "profile_right", "position", "speed"},
                          {"m/s^2", "m", "m", "m/s"});
  else
    s.header.set_channels({"aba_left", "profile_right", "position"}, {"m/s^2", "m", "m"});
  s.header.set("align_shift", "0.125");
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = xs[static_cast<std::size_t>(i)], v = vs[static_cast<std::size_t>(i)];
    const double z2 = (height(left, x + h) - 2 * height(left, x) + height(left, x - h)) / (h * h);
    s.frames(i, 0) = v * v * z2 + 0.02 * g(rng);
    s.frames(i, 1) = height(right, x) + 2e-6 * g(rng);
    s.frames(i, 2) = (backwards ? 410 - x : 250 + x) + 0.125;
    if (with_speed) s.frames(i, 3) = backwards ? -v : v;
  }
  return s;
}

// A space-domain profile (left rail) over 140 m, 2 mm, from 12.3456 m.
Signal space_journey() {
  const double rate = 500, start = 12.3456;
  const auto n = static_cast<Eigen::Index>(140 * rate);
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0, 2e-6);
  const auto left = defects_of(0);
  Signal s{Header::make(1, Domain::space, rate), Frames(n, 1)};
  s.header.set_start(start);
  s.header.set_channels({"profile"}, {"m"});
  for (Eigen::Index i = 0; i < n; ++i)
    s.frames(i, 0) = height(left, static_cast<double>(i) / rate) + g(rng);
  return s;
}

condition::JourneyDefects streamed(const Signal& s, const condition::DefectsOptions& o,
                                   const condition::DefectsStreamOptions& so) {
  test::TempFile file;
  test::write_stream(file.path(), s.header, s.frames);
  Input in(file.path());
  StreamReader reader(in);
  return condition::find_defects_stream(reader, o, so);
}

// The largest relative difference of a depth or a score seen so far.
double worst_depth = 0, worst_score = 0;

// The same detections: count, rail, kind, position and length exactly (grid points), the
// measured values to 1e-8 of themselves (the block filters and FFTs round differently from the
// whole-signal ones; the largest differences seen are printed), and the same CSV.
void expect_same(const condition::JourneyDefects& a, const condition::JourneyDefects& b,
                 const std::string& what) {
  ASSERT_EQ(a.defects.size(), b.defects.size()) << what;
  for (std::size_t k = 0; k < a.defects.size(); ++k) {
    const Detection &u = a.defects[k], &v = b.defects[k];
    SCOPED_TRACE(what + " defect " + std::to_string(k));
    EXPECT_EQ(u.rail, v.rail);
    EXPECT_EQ(u.kind, v.kind);
    EXPECT_EQ(u.position, v.position);
    EXPECT_EQ(u.length, v.length);
    EXPECT_NEAR(u.depth, v.depth, 1e-8 * std::abs(v.depth));
    EXPECT_NEAR(u.score, v.score, 1e-8 * std::abs(v.score));
    EXPECT_NEAR(u.confidence, v.confidence, 1e-8);
    worst_depth = std::max(worst_depth, std::abs(u.depth - v.depth) / std::abs(v.depth));
    worst_score = std::max(worst_score, std::abs(u.score - v.score) / std::abs(v.score));
    EXPECT_NEAR(u.wavelength, v.wavelength, 1e-12);
  }
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(a.lo[r], b.lo[r]) << what;
    EXPECT_EQ(a.hi[r], b.hi[r]) << what;
  }
  EXPECT_EQ(condition::defects_csv(a.defects), condition::defects_csv(b.defects)) << what;
}

bool has_kind(const condition::JourneyDefects& j, DefectKind k) {
  return std::any_of(j.defects.begin(), j.defects.end(), [&](auto& d) { return d.kind == k; });
}

TEST(DefectsStream, TimeDomainAbaAndProfileAsTheWholeJourney) {
  condition::DefectsOptions o;
  o.channels = {"aba_left", "profile_right"};
  worst_depth = worst_score = 0;
  for (bool backwards : {false, true}) {
    const bool with_speed = !backwards;
    {
      const Signal s = time_journey(backwards, with_speed);
      const auto whole = oracle::find_defects(s, o);
      const std::string what =
          std::string(backwards ? "backwards" : "forwards") + (with_speed ? "" : " no speed");
      // Both rails found their defects (the test would be idle without).
      EXPECT_GE(whole.defects.size(), 8u) << what;
      EXPECT_TRUE(has_kind(whole, DefectKind::corrugation)) << what;
      EXPECT_TRUE(has_kind(whole, DefectKind::dipped_joint)) << what;
      for (Eigen::Index block : {4096, 65536})
        expect_same(streamed(s, o,
                             {.block = block,
                              .collect = block == 4096 ? std::size_t{64} : std::size_t{65536}}),
                    whole, what + " block " + std::to_string(block));
      // The journey in memory takes the stream's route: the same numbers, bit for bit.
      const auto stream = streamed(s, o, {});
      const auto memory = condition::find_defects(s, o);
      ASSERT_EQ(memory.defects.size(), stream.defects.size()) << what;
      for (std::size_t k = 0; k < memory.defects.size(); ++k) {
        EXPECT_EQ(memory.defects[k].position, stream.defects[k].position) << what;
        EXPECT_EQ(memory.defects[k].depth, stream.defects[k].depth) << what;
        EXPECT_EQ(memory.defects[k].score, stream.defects[k].score) << what;
      }
    }
  }
  std::cout << "largest relative difference to the whole journey: depth " << worst_depth
            << ", score " << worst_score << "\n";
}

TEST(DefectsStream, SpaceDomainProfileAsTheWholeJourney) {
  const Signal s = space_journey();
  condition::DefectsOptions o;
  o.channels = {"profile:left"};
  const auto whole = oracle::find_defects(s, o);
  EXPECT_GE(whole.defects.size(), 5u);
  EXPECT_TRUE(has_kind(whole, DefectKind::corrugation));
  worst_depth = worst_score = 0;
  for (Eigen::Index block : {4096, 8192, 65536})
    expect_same(streamed(s, o, {.block = block}), whole, "space block " + std::to_string(block));
  // Without the search high-pass and with a threshold that lets noise through (many
  // candidates, the ordering of placement matters).
  o.detect.highpass_wavelength = 0;
  o.detect.threshold = 3;
  const auto noisy = oracle::find_defects(s, o);
  EXPECT_GT(noisy.defects.size(), whole.defects.size());
  expect_same(streamed(s, o, {.block = 4096}), noisy, "space threshold 3");
  std::cout << "largest relative difference to the whole journey: depth " << worst_depth
            << ", score " << worst_score << "\n";
}

TEST(DefectsStream, ErrorsAsTheWholeJourney) {
  Signal s = time_journey(false, true);
  condition::DefectsOptions o;
  o.channels = {"profile_right"};
  s.frames.col(3).setConstant(0.5);  // below the minimum speed everywhere
  const auto whole = test::error_of([&] { oracle::find_defects(s, o); });
  const auto stream = test::error_of([&] { streamed(s, o, {}); });
  EXPECT_NE(whole.find("fewer than two frames at or above the minimum speed"), std::string::npos)
      << whole;
  EXPECT_EQ(stream, whole);
  s.header.set_channels({"aba_left", "profile_right", "position", "speed"},
                        {"m/s^2", "V", "m", "m/s"});
  EXPECT_EQ(test::error_of([&] { streamed(s, o, {}); }),
            test::error_of([&] { oracle::find_defects(s, o); }));
}

TEST(DefectsStream, MarksFrameByFrame) {
  const Signal s = time_journey(true, true);
  condition::DefectsOptions o;
  o.channels = {"aba_left", "profile_right"};
  const auto found = oracle::find_defects(s, o);
  ASSERT_FALSE(found.defects.empty());
  // The journey with defect_left and defect_right (the rails of the channels, in their order).
  Signal want{s.header, Frames(s.frames.rows(), s.frames.cols() + 2)};
  want.header.add_channel("defect_left", "m");
  want.header.add_channel("defect_right", "m");
  const Eigen::VectorXd x = condition::track_position(s, "position");
  want.frames << s.frames, oracle::marks(x, found.defects, 0), oracle::marks(x, found.defects, 1);
  const Signal whole = condition::with_marks(s, found.defects, o);
  EXPECT_EQ(whole.header.names(), want.header.names());
  EXPECT_TRUE(whole.frames == want.frames);
  // In blocks, whatever their size.
  const condition::MarksWriter marks(s.header, found.defects, o);
  EXPECT_EQ(marks.header().names(), want.header.names());
  EXPECT_EQ(marks.header().units(), want.header.units());
  for (Eigen::Index block : {1, 777, 100000}) {
    Frames got(0, want.frames.cols());
    for (Eigen::Index at = 0; at < s.frames.rows(); at += block) {
      const Eigen::Index m = std::min(block, s.frames.rows() - at);
      const Frames part = marks(s.frames.middleRows(at, m));
      got.conservativeResize(got.rows() + m, Eigen::NoChange);
      got.bottomRows(m) = part;
    }
    EXPECT_TRUE(got == want.frames) << "block " << block;
  }
  EXPECT_GT((want.frames.rightCols(2).array() != 0).count(), 1000);
  // write_marks: from the file read again, and from the frames kept while streaming.
  test::TempFile in, out_file, out_kept;
  test::write_stream(in.path(), s.header, s.frames);
  condition::write_marks(in.path(), s.header, nullptr, found.defects, o, "test", out_file.path());
  SpillFile kept(static_cast<std::size_t>(s.header.channels()));
  {
    Input input(in.path());
    StreamReader reader(input);
    condition::find_defects_stream(reader, o, {}, &kept);
  }
  EXPECT_EQ(kept.rows(), static_cast<std::size_t>(s.frames.rows()));
  condition::write_marks("-", s.header, &kept, found.defects, o, "test", out_kept.path());
  for (const auto* f : {&out_file, &out_kept}) {
    const Signal got = read_signal(f->path());
    EXPECT_EQ(got.header.names(), want.header.names());
    EXPECT_TRUE(got.frames == want.frames);
  }
}

// Validity companions: a defect whose extent touches a grid point its channel's companion marks
// invalid is dropped; every other detection is the one found without the companion.
Signal with_companion(const Signal& s, const std::string& name,
                      const std::function<bool(Eigen::Index)>& invalid) {
  Signal v{s.header, Frames(s.frames.rows(), s.frames.cols() + 1)};
  v.frames.leftCols(s.frames.cols()) = s.frames;
  v.header.add_channel(name, "-");
  for (Eigen::Index i = 0; i < s.frames.rows(); ++i)
    v.frames(i, s.frames.cols()) = invalid(i) ? 0.0 : 1.0;
  return v;
}

// `plain` less the detections on `rail` that `gone` says.
void expect_dropped(const condition::JourneyDefects& got, const condition::JourneyDefects& plain,
                    int rail, const std::function<bool(const Detection&)>& gone,
                    const std::string& what) {
  std::vector<Detection> want;
  for (const auto& d : plain.defects)
    if (d.rail != rail || !gone(d)) want.push_back(d);
  ASSERT_LT(want.size(), plain.defects.size()) << what;  // (one was dropped)
  ASSERT_EQ(got.defects.size(), want.size()) << what;
  EXPECT_EQ(condition::defects_csv(got.defects), condition::defects_csv(want)) << what;
}

TEST(DefectsStream, DefectsTouchingAnInvalidSpanAreDropped) {
  {  // the space domain: one invalid sample in the dipped joint at 70 m (track 82.3456)
    const Signal s = space_journey();
    condition::DefectsOptions o;
    o.channels = {"profile:left"};
    const auto plain = streamed(s, o, {});
    ASSERT_TRUE(has_kind(plain, DefectKind::dipped_joint));
    const double x0 = 12.3456 + 70, spacing = 1.0 / 500;
    const auto i0 = static_cast<Eigen::Index>(std::lround(70 * 500));
    const Signal v = with_companion(s, "profile_valid", [&](Eigen::Index i) { return i == i0; });
    expect_dropped(
        streamed(v, o, {}), plain, 0,
        [&](const Detection& d) { return std::abs(d.position - x0) <= 0.5 * d.length + spacing; },
        "space");
    // An invalid sample away from every defect changes nothing.
    const auto far = static_cast<Eigen::Index>(std::lround(100.5 * 500));
    const Signal w = with_companion(s, "profile_valid", [&](Eigen::Index i) { return i == far; });
    expect_same(streamed(w, o, {}), plain, "space, far");
  }
  {  // the time domain: frames within 0.3 m of the right rail's dipped joint invalid
    const Signal s = time_journey(false, true);
    condition::DefectsOptions o;
    o.channels = {"aba_left", "profile_right"};
    const auto plain = streamed(s, o, {});
    double joint = -1;
    for (const auto& d : plain.defects)
      if (d.rail == 1 && d.kind == DefectKind::dipped_joint) joint = d.position;
    ASSERT_GT(joint, 0);
    const Signal v = with_companion(s, "profile_right_valid", [&](Eigen::Index i) {
      return std::abs(s.frames(i, 2) - joint) <= 0.3;
    });
    expect_dropped(
        streamed(v, o, {}), plain, 1,
        [&](const Detection& d) { return std::abs(d.position - joint) <= 0.5 * d.length + 0.5; },
        "time");
  }
}

}  // namespace
}  // namespace rtw
