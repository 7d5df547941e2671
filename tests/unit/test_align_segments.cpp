// rtw-align over a recording that passes several surveyed segments (align_stage): each pass is
// aligned within the bounds of the one-segment drift tests, a segment not passed is reported as
// such, and one reference gives exactly align()'s output on the whole journey.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <random>

#include "drift_laws.hpp"
#include "rtw/align/align.hpp"
#include "rtw/error.hpp"
#include "sine_rail.hpp"
#include "test_util.hpp"

namespace rtw::align {
namespace {

// A surveyed segment [lo, hi] of the line and the position error the vehicle reports over it,
// as a function of the distance s from lo (the drift cases of drift_laws.hpp).
struct Surveyed {
  double lo, hi;
  std::function<double(double s)> error;
  double rms_bound, max_bound;  // m: the drift case's bounds
};

// Three segments of 80 m along a 1.2 km line, each with its own shift and drift; a fourth
// reference lies beyond the line's end.
std::vector<Surveyed> segments() {
  const auto& c = test::drift_cases();
  auto seg = [](double lo, const test::DriftCase& d, double shift) {
    return Surveyed{lo, lo + 80, [e = d.error, shift](double s) { return shift + e(s); },
                    d.rms_bound, d.max_bound};
  };
  return {seg(150, c[0], 1.3), seg(520, c[1], -0.8), seg(900, c[2], 2.1)};
}

// The reported position's error at true position x: each segment's error over its segment and
// 40 m on each side (the frames rtw-align holds for it), linear between those stretches.
double error_at(const std::vector<Surveyed>& segs, double x) {
  constexpr double kAround = 40;
  auto at = [&](std::size_t k, double y) { return segs[k].error(y - segs[k].lo); };
  for (std::size_t k = 0; k < segs.size(); ++k) {
    if (x <= segs[k].hi + kAround) {
      const double from = segs[k].lo - kAround;
      if (x >= from || k == 0) return at(k, x);
      const double prev = segs[k - 1].hi + kAround;
      const double f = (x - prev) / (from - prev);
      return (1 - f) * at(k - 1, prev) + f * at(k, from);
    }
  }
  return at(segs.size() - 1, x);
}

struct Recording {
  Signal aba;
  std::vector<double> true_position;
  std::vector<Signal> references;  // one per segment, then the one not passed
};

// The vehicle over [0, length] m at about 9 m/s (a slow fluctuation), 2667 Hz, two rails of
// sines, the ABA with white noise of 0.5 m/s^2 (as the drift tests).
Recording make_recording(const std::vector<Surveyed>& segs, double length, unsigned seed) {
  test::SineRail left(seed, 25, 2e-4), right(seed + 100, 25, 2e-4);
  const double rate = 2667, speed = 9, wobble = 0.8, period = 9;
  const auto n = static_cast<Eigen::Index>(length / speed * rate);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Recording r;
  r.aba.header = Header::make(3, Domain::time, rate);
  r.aba.header.set_channels({"aba_left", "aba_right", "position"}, {"m/s^2", "m/s^2", "m"});
  r.aba.frames.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate, w = 2 * M_PI / period;
    const double x = speed * t + wobble / w * std::sin(w * t);
    const double v = speed + wobble * std::cos(w * t), acc = -wobble * w * std::sin(w * t);
    r.true_position.push_back(x);
    int c = 0;
    for (const auto* rail : {&left, &right})
      r.aba.frames(i, c++) = rail->height(x, 2) * v * v + rail->height(x, 1) * acc + 0.5 * g(rng);
    r.aba.frames(i, 2) = x + error_at(segs, x);
  }
  auto reference = [&](double lo, double hi) {
    const double spacing = 0.002, start = lo + 0.0007;  // the trolley's grid off the k h grid
    const auto m = static_cast<Eigen::Index>((hi - lo) / spacing);
    Signal s{Header::make(2, Domain::space, 500), Frames(m, 2)};
    s.header.set_start(start);
    s.header.set_channels({"profile_left", "profile_right"}, {"m", "m"});
    for (Eigen::Index i = 0; i < m; ++i)
      s.frames(i, 0) = left.height(start + static_cast<double>(i) * spacing),
                  s.frames(i, 1) = right.height(start + static_cast<double>(i) * spacing);
    return s;
  };
  for (const auto& s : segs) r.references.push_back(reference(s.lo, s.hi));
  r.references.push_back(reference(length + 500, length + 580));
  return r;
}

// Runs the stage over `aba` in blocks of 4096 frames (as the driver reads): the output.
Signal run_stage(stage::Stage& st, const Signal& aba) {
  Signal out{st.header(aba.header), Frames()};
  std::vector<Frames> parts;
  for (Eigen::Index i = 0; i < aba.frames.rows(); i += 4096)
    parts.push_back(
        st.push(aba.frames.middleRows(i, std::min<Eigen::Index>(4096, aba.frames.rows() - i))));
  parts.push_back(st.finish());
  Eigen::Index rows = 0;
  for (const auto& p : parts) rows += p.rows();
  out.frames.resize(rows, out.header.channels());
  rows = 0;
  for (const auto& p : parts) out.frames.middleRows(rows, p.rows()) = p, rows += p.rows();
  if (auto h = st.late_header()) out.header = *h;
  return out;
}

struct Files {
  std::vector<std::unique_ptr<test::TempFile>> files;
  std::vector<std::string> paths;
  explicit Files(const std::vector<Signal>& signals) {
    for (const auto& s : signals) {
      files.push_back(std::make_unique<test::TempFile>());
      test::write_stream(files.back()->path(), s.header, s.frames);
      paths.push_back(files.back()->path());
    }
  }
};

TEST(AlignSegments, EachPassAlignedWithinTheDriftBoundsAndTheMissedOneReported) {
  const auto segs = segments();
  const Recording rec = make_recording(segs, 1200, 7);
  const Files files(rec.references);
  for (bool rigid : {false, true}) {
    SegmentsReport report;
    AlignOptions o;
    o.rigid = rigid;
    const auto st = align_stage(files.paths, o, report);
    const Signal out = run_stage(*st, rec.aba);
    // Every frame written, the references NaN outside the segments.
    ASSERT_EQ(out.frames.rows(), rec.aba.frames.rows());
    ASSERT_EQ(out.header.names().back(), "position_recorded");
    ASSERT_EQ(out.header.names()[out.header.names().size() - 2], "profile_right");
    const Eigen::Index recorded = out.frames.cols() - 1;
    EXPECT_EQ(out.header.get("align_position").value_or(""), "corrected");
    // The position moves on without a jump: its steps depart from the true ones no more than
    // the recorded steps do, and a correction ramped in over the held context (at least kContext
    // seconds) adds to that.
    double departure = 0, recorded_departure = 0, largest_correction = 0;
    for (Eigen::Index i = 1; i < out.frames.rows(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double true_step = rec.true_position[k] - rec.true_position[k - 1];
      departure =
          std::max(departure, std::abs(out.frames(i, 2) - out.frames(i - 1, 2) - true_step));
      largest_correction =
          std::max(largest_correction, std::abs(out.frames(i, recorded) - out.frames(i, 2)));
      recorded_departure =
          std::max(recorded_departure,
                   std::abs(out.frames(i, recorded) - out.frames(i - 1, recorded) - true_step));
      EXPECT_EQ(out.frames(i, recorded), rec.aba.frames(i, 2)) << i;
    }
    EXPECT_GT(largest_correction, 0.05);
    EXPECT_LT(departure,
              recorded_departure + largest_correction / (kContext * rec.aba.header.rate()));
    ASSERT_EQ(report.passes.size(), 4u);
    EXPECT_EQ(report.references, 4u);
    EXPECT_EQ(report.passes[3].status, "not passed");
    EXPECT_EQ(report.passes[3].reference, files.paths[3]);
    Eigen::Index finite_total = 0;
    for (Eigen::Index i = 0; i < out.frames.rows(); ++i)
      finite_total += std::isfinite(out.frames(i, 3));
    Eigen::Index in_passes = 0;
    for (std::size_t k = 0; k < segs.size(); ++k) {
      const SegmentPass& p = report.passes[k];
      ASSERT_EQ(p.status, "aligned") << k << " " << p.error;
      EXPECT_EQ(p.reference, files.paths[k]);
      EXPECT_EQ(p.align.mode, rigid ? "rigid" : "drift") << k;
      // The frames held: the segment plus margins, not the recording.
      const double held_m = rec.true_position[static_cast<std::size_t>(p.frame_last)] -
                            rec.true_position[static_cast<std::size_t>(p.frame_first)];
      EXPECT_LT(held_m, segs[k].hi - segs[k].lo + 2 * (2 * o.max_shift + kContext * 10.0)) << k;
      double sum = 0, worst = 0;
      Eigen::Index count = 0;
      for (Eigen::Index i = p.frame_first; i <= p.frame_last; ++i) {
        if (!std::isfinite(out.frames(i, 3))) continue;
        const double x = out.frames(i, 2), raw = out.frames(i, recorded);
        EXPECT_NEAR(x, raw - p.align.pairs[0].correction(raw), 1e-12) << i;
        const double e = x - rec.true_position[static_cast<std::size_t>(i)];
        sum += e * e, worst = std::max(worst, std::abs(e)), ++count;
        EXPECT_TRUE(std::isfinite(out.frames(i, 4)));
      }
      in_passes += count;
      // Nearly the whole segment kept.
      EXPECT_GT(static_cast<double>(count) / rec.aba.header.rate() * 9,
                0.9 * (segs[k].hi - segs[k].lo))
          << k;
      const double rms = std::sqrt(sum / static_cast<double>(count));
      if (rigid) {
        // The rigid shift lies within the range of the segment's error.
        double lo = 1e9, hi = -1e9;
        for (double d = 0; d <= segs[k].hi - segs[k].lo; d += 0.5)
          lo = std::min(lo, segs[k].error(d)), hi = std::max(hi, segs[k].error(d));
        EXPECT_GT(p.align.shift_m, lo) << k;
        EXPECT_LT(p.align.shift_m, hi) << k;
      } else {
        EXPECT_LT(rms, segs[k].rms_bound) << k;
        EXPECT_LT(worst, segs[k].max_bound) << k;
      }
    }
    EXPECT_EQ(in_passes, finite_total);
    const std::string json = report.json();
    EXPECT_NE(json.find("\"status\": \"not passed\""), std::string::npos);
    EXPECT_NE(json.find("\"passes_aligned\": 3"), std::string::npos);
  }
}

// A journey that stays within kContext seconds of its segment (as every journey of rtw-synth's
// data sets) is aligned bit for bit as align() aligns it whole; a longer one, to rounding.
TEST(AlignSegments, OneReferenceIsAlignOnTheWholeJourney) {
  for (double length : {160.0, 320.0}) {
    const std::vector<Surveyed> one = {{40, 120, segments()[0].error, 0, 0}};
    const Recording rec = make_recording(one, length, 8);
    const Files files({rec.references[0]});
    const bool exact = length < 200;
    for (bool rigid : {false, true}) {
      AlignOptions o;
      o.rigid = rigid;
      AlignReport whole_report;
      const Signal whole = align(rec.aba, "", rec.references[0], files.paths[0], o, whole_report);
      SegmentsReport report;
      const auto st = align_stage(files.paths, o, report);
      const Signal streamed = run_stage(*st, rec.aba);
      ASSERT_EQ(streamed.frames.rows(), whole.frames.rows()) << length;
      EXPECT_EQ(streamed.header.names(), whole.header.names());
      EXPECT_EQ(streamed.header.start(), whole.header.start()) << length;
      ASSERT_EQ(report.passes.size(), 1u);
      if (exact) {
        EXPECT_TRUE((streamed.frames.array() == whole.frames.array()).all());
        EXPECT_EQ(streamed.header.get("align_shift"), whole.header.get("align_shift"));
        // The report is align()'s, with the segments added.
        const std::string a = whole_report.json(), b = report.json();
        EXPECT_EQ(b.substr(0, a.size() - 2), a.substr(0, a.size() - 2));
      } else {
        EXPECT_LT((streamed.frames - whole.frames).cwiseAbs().maxCoeff(), 1e-12) << length;
        EXPECT_NEAR(report.passes[0].align.shift_m, whole_report.shift_m, 1e-9);
        EXPECT_LT(report.passes[0].frame_last - report.passes[0].frame_first + 1,
                  rec.aba.frames.rows());
      }
    }
  }
}

TEST(AlignSegments, OneReferenceNotPassedIsTodaysErrorAndSeveralAreNot) {
  const auto segs = segments();
  const Recording rec = make_recording({segs[0]}, 300, 9);
  const Files files({rec.references.back()});  // beyond the line's end
  SegmentsReport report;
  auto st = align_stage(files.paths, {}, report);
  try {
    run_stage(*st, rec.aba);
    ADD_FAILURE() << "accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("does not overlap"), std::string::npos) << e.what();
  }
  SegmentsReport all;
  AlignOptions o;
  o.all_frames = true;
  st = align_stage(files.paths, o, all);
  const Signal out = run_stage(*st, rec.aba);
  EXPECT_EQ(out.frames.rows(), rec.aba.frames.rows());
  EXPECT_TRUE(out.frames.col(3).array().isNaN().all());
  ASSERT_EQ(all.passes.size(), 1u);
  EXPECT_EQ(all.passes[0].status, "not passed");
}

}  // namespace
}  // namespace rtw::align
