// rtw-align's steps (paper, section 3.2): double integrate the ABA, take it to the reference's
// distance grid, band-limit both, cross-correlate, then sample the shifted reference at every
// ABA frame and band-pass it like the ABA.
#include <algorithm>
#include <cmath>

#include "align_detail.hpp"
#include "rtw/align/align.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/glitch.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/error.hpp"

namespace rtw::align {
namespace detail {

int find_channel(const Header& h, const std::string& name, const std::string& source) {
  return with_source(source, [&] { return h.channel_index(name); });
}

bool has_recorded_position(const Header& h) {
  const auto names = h.names();
  return std::find(names.begin(), names.end(), stage::kRecordedPosition) != names.end();
}

// The channel pairs: as given, or aba_left/aba_right with profile_left/profile_right where
// the streams have them, or the first ABA channel with the first reference channel.
std::vector<Pair> choose_pairs(const Header& aba, const std::string& aba_src, const Header& ref,
                               const std::string& ref_src, const AlignOptions& o) {
  std::vector<std::string> chans = o.channels, refs = o.ref_channels;
  auto has = [](const Header& h, const std::string& n) {
    auto names = h.names();
    return std::find(names.begin(), names.end(), n) != names.end();
  };
  if (chans.empty()) {
    for (const char* side : {"left", "right"})
      if (has(aba, std::string("aba_") + side) && has(ref, std::string("profile_") + side))
        chans.push_back(std::string("aba_") + side);
    if (chans.empty()) chans.push_back(aba.names()[0]);
  }
  if (refs.empty()) {
    for (const auto& c : chans) {
      std::string side = c.size() > 4 && c.starts_with("aba_") ? c.substr(4) : "";
      refs.push_back(!side.empty() && has(ref, "profile_" + side) ? "profile_" + side
                                                                  : ref.names()[0]);
    }
  }
  if (refs.size() != chans.size()) throw UsageError("give one --ref-channel per --channel");
  if (!o.out_names.empty() && o.out_names.size() != chans.size())
    throw UsageError("give one --out-name per --channel");
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < chans.size(); ++i) {
    std::string out =
        o.out_names.empty() ? ref.names()[find_channel(ref, refs[i], ref_src)] : o.out_names[i];
    if (has(aba, out))
      throw DataError(aba_src, "already has a channel '" + out + "' (choose --out-name)");
    pairs.push_back(
        {find_channel(aba, chans[i], aba_src), find_channel(ref, refs[i], ref_src), out});
  }
  return pairs;
}

}  // namespace detail

namespace {

using detail::find_channel;
using detail::Pair;

void check_inputs(const Signal& aba, const std::string& aba_src, const Signal& ref,
                  const std::string& ref_src) {
  if (aba.header.domain() != Domain::time)
    throw DataError(aba_src, "the ABA stream must be in the time domain");
  if (ref.header.domain() != Domain::space)
    throw DataError(ref_src, "the reference must be in the space domain (a trolley profile)");
  if (aba.frames.rows() < 16) throw DataError(aba_src, "too few samples to align");
  if (ref.frames.rows() < 16) throw DataError(ref_src, "too few samples to align");
}

// The double integration's drift high-pass leaves transients at both ends of the journey; a
// cosine taper over the outer 15 % on each side keeps them out of the correlation.
Eigen::VectorXd taper(Eigen::VectorXd x) {
  const auto n = x.size(), edge = std::max<Eigen::Index>(1, n * 15 / 100);
  for (Eigen::Index i = 0; i < edge; ++i) {
    const double w = 0.5 - 0.5 * std::cos(M_PI * (i + 0.5) / edge);
    x[i] *= w;
    x[n - 1 - i] *= w;
  }
  return x;
}

Eigen::VectorXd bandlimit(const dsp::Sos& sos, const Eigen::VectorXd& x, const std::string& what) {
  if (x.size() <= dsp::default_padlen(sos))
    throw DataError(what + " is too short for the correlation band-pass");
  return dsp::filtfilt(sos, x);
}

// The reference samples whose positions lie in [lo, hi], zero (after mean removal) elsewhere.
Eigen::VectorXd reference_window(const Eigen::VectorXd& r, double r0, double h, double g0,
                                 Eigen::Index n, Eigen::Index m, Eigen::Index& i0) {
  i0 = static_cast<Eigen::Index>(std::llround((g0 - r0) / h));
  Eigen::VectorXd out = Eigen::VectorXd::Zero(n + 2 * m);
  const double mean = r.mean();
  for (Eigen::Index k = 0; k < out.size(); ++k) {
    const Eigen::Index i = i0 - m + k;
    if (i >= 0 && i < r.size()) out[k] = r[i] - mean;
  }
  return out;
}

// Position glitches by the jump rule of rtw/dsp/glitch.hpp (--max-jump and the speed channel),
// bridged and reported; a segment the rule cannot clean is an error naming the sample.
constexpr Eigen::Index kGlitchRun = dsp::kJumpRun;
constexpr std::size_t kGlitchesListed = 100;

Eigen::VectorXd clean_position(Eigen::VectorXd x, const Eigen::VectorXd* full_speed,
                               Eigen::Index offset, Eigen::Index report_offset, double rate,
                               double start, double max_jump, const std::string& src,
                               AlignReport& report) {
  const Eigen::Index n = x.size();
  const double dt = 1.0 / rate;
  start += static_cast<double>(offset) * dt;
  Eigen::VectorXd speed_segment;
  if (full_speed) speed_segment = full_speed->segment(offset, n);
  const dsp::JumpGlitches g =
      dsp::bridge_jump_glitches(x, full_speed ? &speed_segment : nullptr, dt, max_jump);
  if (g.jumps * 20 > n)
    throw DataError(src, std::to_string(g.jumps) + " of " + std::to_string(n) +
                             " position steps exceed what the speed allows; nothing to align");
  for (std::size_t k = 0; k < g.glitches.size(); ++k) {
    const Eigen::Index i = g.glitches[k];
    ++report.glitch_count;
    if (report.glitches.size() < kGlitchesListed)
      report.glitches.push_back(
          {report_offset + offset + i, start + static_cast<double>(i) * dt, g.was[k]});
  }
  if (report.glitch_count * 2 > n)
    throw DataError(src, "most position samples are glitches; nothing to align");
  if (g.step >= 0)
    throw DataError(src, "position jumps by " + format_number(x[g.step] - x[g.step - 1]) +
                             " m at sample " + std::to_string(report_offset + offset + g.step) +
                             " (" + format_number(start + static_cast<double>(g.step) * dt) +
                             " s), more than the speed allows; not a glitch that can be bridged");
  return x;
}

// The position at each frame's time minus `lag` samples (linear; held at both ends): the vehicle
// and track respond to the rail with a lag (their phase at the correlated wavelengths), so the
// ABA at time t belongs to the rail the axle was over at t - delay. A calibration constant of
// the vehicle, like a sensor's latency.
Eigen::VectorXd delayed(const Eigen::VectorXd& x, double lag) {
  const Eigen::Index n = x.size();
  Eigen::VectorXd out(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double u = std::clamp(static_cast<double>(i) - lag, 0.0, static_cast<double>(n - 1));
    const auto k = std::min(static_cast<Eigen::Index>(u), n - 2);
    const double f = u - static_cast<double>(k);
    out[i] = (1 - f) * x[k] + f * x[k + 1];
  }
  return out;
}

// The contiguous frames from the first to the last whose position lies within `margin` of the
// reference: only they can correlate, and they bound the distance grid by the reference.
std::pair<Eigen::Index, Eigen::Index> frames_near(const Eigen::VectorXd& x, double lo, double hi,
                                                  double margin) {
  Eigen::Index first = -1, last = -1;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (x[i] >= lo - margin && x[i] <= hi + margin) {
      if (first < 0) first = i;
      last = i;
    }
  return {first, last};
}

// Samples that move against the direction of travel (first to last): to_space drops them.
Eigen::Index count_reversed(const Eigen::VectorXd& x) {
  const double dir = x[x.size() - 1] >= x[0] ? 1 : -1;
  double furthest = dir * x[0];
  Eigen::Index count = 0;
  for (Eigen::Index i = 1; i < x.size(); ++i) {
    if (dir * x[i] < furthest) ++count;
    furthest = std::max(furthest, dir * x[i]);
  }
  return count;
}

// What every step reads: the inputs, the options, the channel pairs and the two grids.
struct Job {
  const Signal& aba;
  const std::string& aba_src;
  const Signal& ref;
  const std::string& ref_src;
  const AlignOptions& o;
  std::vector<Pair> pairs;
  double rate = 0, ref_rate = 0, h = 0;  // the ABA's rate (Hz), the reference's, its spacing (m)
  double ref_lo = 0, ref_hi = 0;         // m: positions of the reference's first and last sample
};

struct Near {
  Eigen::VectorXd position;     // every frame's; glitches bridged near the reference
  Eigen::VectorXd responds_at;  // the position each frame's ABA responds to (--delay)
  Eigen::Index first = 0, n = 0;
};

// The frames near the reference (only they can correlate; this also bounds the distance grid
// by the reference), their position glitches bridged.
Near near_frames(const Job& j, AlignReport& report, Eigen::Index offset) {
  const Signal& aba = j.aba;
  const std::string& aba_src = j.aba_src;
  const AlignOptions& o = j.o;
  const double rate = j.rate;
  const int pos_channel = find_channel(aba.header, o.position, aba_src);
  const auto names = aba.header.names();
  const bool has_speed = std::find(names.begin(), names.end(), o.speed) != names.end();
  const Eigen::VectorXd speed =
      has_speed ? Eigen::VectorXd(aba.frames.col(find_channel(aba.header, o.speed, aba_src)))
                : Eigen::VectorXd();
  Eigen::VectorXd position = aba.frames.col(pos_channel);
  const auto [near_first, near_last] = frames_near(position, j.ref_lo, j.ref_hi, 2 * o.max_shift);
  if (near_first < 0)
    throw DataError(j.ref_src + ": does not overlap the journey's positions (" +
                    format_number(position.minCoeff()) + " to " +
                    format_number(position.maxCoeff()) + " m)");
  const Eigen::Index near_n = near_last - near_first + 1;
  position.segment(near_first, near_n) =
      clean_position(position.segment(near_first, near_n), has_speed ? &speed : nullptr, near_first,
                     offset, rate, aba.header.start(), o.max_jump, aba_src, report);
  // The correlation pairs each ABA sample with the position it responds to; the output samples
  // the reference at each frame's own position.
  Eigen::VectorXd responds_at = o.delay != 0 ? delayed(position, o.delay * rate) : position;
  return {std::move(position), std::move(responds_at), near_first, near_n};
}

// Steps 1 and 2: double integration (drift-suppressed) of the whole journey, then the frames
// near the reference on the reference's distance grid.
dsp::SpaceSignal displacement_on_grid(const Job& j, const Near& near, AlignReport& report) {
  const Signal& aba = j.aba;
  Eigen::MatrixXd displacement(aba.frames.rows(), static_cast<Eigen::Index>(j.pairs.size()));
  for (std::size_t p = 0; p < j.pairs.size(); ++p) {
    displacement.col(static_cast<Eigen::Index>(p)) =
        dsp::integrate(aba.frames.col(j.pairs[p].aba), j.rate, Domain::time, {.times = 2});
    // The vehicle's phase lag undone, each frequency by its own delay (drift.hpp).
    if (!j.o.phase_delay.empty())
      displacement.col(static_cast<Eigen::Index>(p)) =
          advance(displacement.col(static_cast<Eigen::Index>(p)), j.rate, j.o.phase_delay);
  }
  report.frames_outside = aba.frames.rows() - near.n;
  if (near.n < 16) throw DataError(j.aba_src + ": too few samples near the reference to align");
  report.frames_reversed = count_reversed(near.position.segment(near.first, near.n));
  return with_source(j.aba_src, [&] {
    return dsp::to_space(near.responds_at.segment(near.first, near.n),
                         displacement.middleRows(near.first, near.n),
                         {.spacing = j.h, .drop_reversals = true});
  });
}

// Both sides of the correlation, pair by pair.
struct Correlands {
  std::vector<Eigen::VectorXd> signals;           // the journey's, tapered, zero-padded by m
  std::vector<Eigen::VectorXd> windows;           // the reference's around the journey's span
  std::vector<Eigen::VectorXd> windows_reversed;  // the same of the reference reversed in position
  std::vector<Eigen::VectorXd> bandlimited;       // the journey's on its grid (the drift's input)
  std::vector<Eigen::VectorXd> refs;              // the whole reference's (the drift's input)
  Eigen::Index m = 0;                             // lags searched on each side
  double delta = 0;  // m: the windows' first position minus the journey's grid's
};

// Step 3: the same wavelength band for both.
Correlands band_limit_pairs(const Job& j, const dsp::SpaceSignal& space) {
  const Signal& ref = j.ref;
  const AlignOptions& o = j.o;
  const double h = j.h;
  const dsp::Sos band =
      dsp::design_butterworth(o.order, dsp::BandType::bandpass,
                              {1.0 / o.wavelength_max, 1.0 / o.wavelength_min}, j.ref_rate);
  const Eigen::Index n = space.values.rows();
  Correlands c;
  // A shift past the reference's length plus the journey's overlaps nothing: the search (and
  // its buffers) is bounded by the data, whatever the option and the reference's spacing.
  const auto m = c.m = static_cast<Eigen::Index>(
      std::min(std::ceil(o.max_shift / h), static_cast<double>(ref.frames.rows() + n)));
  Eigen::Index i0 = 0;
  for (std::size_t p = 0; p < j.pairs.size(); ++p) {
    Eigen::VectorXd d = bandlimit(band, space.values.col(static_cast<Eigen::Index>(p)),
                                  j.aba_src + ": the journey");
    Eigen::VectorXd r =
        bandlimit(band, ref.frames.col(j.pairs[p].ref), j.ref_src + ": the reference");
    if (o.sleepers > 0) {  // both alike, so that the notches cannot shift the peak
      d = remove_sleeper_lines(d, j.ref_rate, o.sleepers, 1 / o.wavelength_min);
      r = remove_sleeper_lines(r, j.ref_rate, o.sleepers, 1 / o.wavelength_min);
    }
    Eigen::VectorXd padded = Eigen::VectorXd::Zero(n + m);
    padded.tail(n) = taper(d.array() - d.mean());
    c.signals.push_back(padded);
    const Eigen::Index nominal =
        static_cast<Eigen::Index>(std::llround((space.start - ref.header.start()) / h));
    if (nominal + n + m < 0 || nominal - m >= ref.frames.rows())
      throw DataError(j.ref_src + ": does not overlap the journey's positions (" +
                      format_number(space.start) + " to " +
                      format_number(space.start + static_cast<double>(n - 1) * h) + " m)");
    const Eigen::Index lo = std::clamp<Eigen::Index>(nominal - m, 0, ref.frames.rows() - 1),
                       hi = std::clamp<Eigen::Index>(nominal + n + m, 0, ref.frames.rows() - 1);
    const auto raw = ref.frames.col(j.pairs[p].ref).segment(lo, hi - lo + 1);
    if (raw.maxCoeff() == raw.minCoeff())
      throw DataError(j.ref_src + ": channel " + ref.header.names()[j.pairs[p].ref] +
                      " is flat over the journey's span; nothing to correlate");
    c.windows.push_back(reference_window(r, ref.header.start(), h, space.start, n, m, i0));
    // The profile reversed in position (the band-pass is zero-phase, so reversing the
    // band-limited profile is band-limiting the reversed one): what the journey's correlation
    // with an unrelated profile of the same spectrum looks like, and the match if the survey
    // was stored back to front.
    c.windows_reversed.push_back(
        reference_window(r.reverse(), ref.header.start(), h, space.start, n, m, i0));
    c.bandlimited.push_back(std::move(d));
    c.refs.push_back(std::move(r));
  }
  c.delta = ref.header.start() + static_cast<double>(i0) * h - space.start;
  return c;
}

std::vector<Eigen::VectorXd> subset(const std::vector<Eigen::VectorXd>& v, std::size_t first,
                                    std::size_t count) {
  return std::vector<Eigen::VectorXd>(v.begin() + static_cast<std::ptrdiff_t>(first),
                                      v.begin() + static_cast<std::ptrdiff_t>(first + count));
}

// The verdict on the reference from its correlation peak against its reversal's (a profile
// reversed in position is as good as unrelated: it has the same spectrum, so its peak is what
// chance gives): "reversed" when the reversal correlates clearly better (by the margin a peak
// needs over the next one, kLowConfidence), "unrelated" when the stored one does not correlate
// clearly better and its peak is too low to be believed on its own (a drift window's min_peak),
// empty when it matches. (A periodic profile correlates well with its reversal too; a high peak
// then still decides.)
std::string reference_match(double peak, double reversed_peak, double min_peak) {
  if (reversed_peak > kLowConfidence * peak) return "reversed";
  if (!(peak > kLowConfidence * reversed_peak) && peak < min_peak) return "unrelated";
  return "";
}

// Step 4: one shift from all pairs together, or one per pair; in drift mode the curve through
// the local shifts, starting from it.
void estimate_shifts(const Job& j, const dsp::SpaceSignal& space, const Correlands& c,
                     AlignReport& report) {
  const AlignOptions& o = j.o;
  const std::size_t groups = o.per_channel ? j.pairs.size() : 1;
  for (std::size_t g = 0; g < groups; ++g) {
    const std::size_t first = o.per_channel ? g : 0, count = o.per_channel ? 1 : j.pairs.size();
    const Shift s = estimate_shift(subset(c.windows, first, count), subset(c.signals, first, count),
                                   static_cast<int>(c.m));
    const Shift reversed = estimate_shift(subset(c.windows_reversed, first, count),
                                          subset(c.signals, first, count), static_cast<int>(c.m));
    const std::string match = reference_match(s.peak, reversed.peak, o.drift.min_peak);
    const std::string mismatch =
        match.empty() ? ""
        : match == "reversed"
            ? "the reference correlates better reversed in position (peak " +
                  format_number(reversed.peak) + " against " + format_number(s.peak) +
                  "): is the survey stored back to front?"
            : "the reference correlates no better than reversed in position (peak " +
                  format_number(s.peak) + " against " + format_number(reversed.peak) +
                  "): is it this journey's track?";
    // A reversed survey puts its best shift anywhere, the limit too: say so. (Not "unrelated":
    // a search too short for the true shift finds only chance peaks too.)
    if (s.at_limit)
      throw DataError(j.aba_src + ": the best shift lies at the --max-shift limit of " +
                      format_number(o.max_shift) + " m; the true shift may be larger" +
                      (match == "reversed" ? " (" + mismatch + ")" : ""));
    const double shift_m = -(c.delta + s.lag * j.h);
    DriftResult drift;
    if (!o.rigid)
      drift =
          estimate_drift(subset(c.bandlimited, first, count), space.start,
                         subset(c.refs, first, count), j.ref.header.start(), j.h, shift_m, o.drift);
    if (!o.rigid && !drift.resolved) {
      report.mode = "rigid";
      report.warnings.push_back("drift not resolved (" + drift.reason + "); the rigid shift of " +
                                format_number(shift_m) + " m is applied");
    }
    if (!match.empty() && report.reference_match.empty()) {  // the first group's verdict
      report.reference_match = match;
      report.reversed_peak = reversed.peak;
      report.warnings.push_back(mismatch);
    }
    for (std::size_t p = 0; p < j.pairs.size(); ++p)
      if (!o.per_channel || p == g)
        report.pairs.push_back({j.aba.header.names()[j.pairs[p].aba],
                                j.ref.header.names()[j.pairs[p].ref], j.pairs[p].out_name, shift_m,
                                s, drift});
  }
  // A fallback on one group is a fallback on all: one journey gets one kind of correction.
  if (report.mode == "rigid")
    for (auto& p : report.pairs) p.drift.resolved = false;
  report.shift_m = report.pairs[0].shift_m;
  report.low_confidence =
      !report.reference_match.empty() ||
      std::any_of(report.pairs.begin(), report.pairs.end(),
                  [](const PairReport& p) { return p.shift.confidence < kLowConfidence; });
}

// Steps 5 and 6: the reference at every frame's corrected position, trimmed, band-passed.
Signal aligned_output(const Job& j, const Eigen::VectorXd& position, AlignReport& report) {
  const Signal& aba = j.aba;
  const AlignOptions& o = j.o;
  // The longest run of frames whose corrected positions all lie on the reference.
  Eigen::Index first = -1, last = -1, run_start = -1;
  for (Eigen::Index i = 0; i <= position.size(); ++i) {
    bool inside = i < position.size();
    for (const auto& p : report.pairs) {
      if (!inside) break;
      const double x = position[i] - p.correction(position[i]);
      inside = x >= j.ref_lo && x <= j.ref_hi;
    }
    if (inside && run_start < 0) run_start = i;
    if (!inside && run_start >= 0) {
      if (first < 0 || i - 1 - run_start > last - first) first = run_start, last = i - 1;
      run_start = -1;
    }
  }
  if (first < 0)
    throw DataError(j.ref_src + ": the shifted reference does not overlap the journey");
  const Eigen::Index kept = last - first + 1;
  // Frames dropped as reversals inside the kept span make the mapping doubtful.
  if (count_reversed(position.segment(first, kept)) > 0) {
    report.low_confidence = true;
    report.warnings.push_back(std::to_string(count_reversed(position.segment(first, kept))) +
                              " frames move backwards within the aligned span and were left out "
                              "of the correlation");
  }
  if (report.glitch_count > 0)
    report.warnings.push_back(std::to_string(report.glitch_count) +
                              " position glitches bridged, the first at sample " +
                              std::to_string(report.glitches[0].sample) + " (" +
                              format_number(report.glitches[0].time) + " s)");
  const dsp::Sos time_band = dsp::design_butterworth(o.order, dsp::BandType::bandpass,
                                                     {o.band_lo, o.bandpass_hi(j.rate)}, j.rate);
  if (kept <= dsp::default_padlen(time_band))
    throw DataError(j.aba_src + ": the overlap is too short");
  const Eigen::Index cols = aba.frames.cols(), pairs = static_cast<Eigen::Index>(j.pairs.size());
  const int pos = find_channel(aba.header, o.position, j.aba_src);
  const bool has_recorded = detail::has_recorded_position(aba.header);
  Signal out{aba.header, Frames(kept, cols + pairs + (has_recorded ? 0 : 1))};
  out.frames.leftCols(cols) = aba.frames.middleRows(first, kept);
  for (Eigen::Index p = 0; p < pairs; ++p) {
    const auto& pr = report.pairs[static_cast<std::size_t>(p)];
    Eigen::VectorXd correction(kept);
    for (Eigen::Index i = 0; i < kept; ++i) correction[i] = pr.correction(position[first + i]);
    Eigen::VectorXd at = position.segment(first, kept) - correction;
    if (p == 0) {
      const double mean = correction.mean();
      report.correction_rms = std::sqrt((correction.array() - mean).square().mean());
      report.correction_p2p = correction.maxCoeff() - correction.minCoeff();
      out.frames.col(pos) = at;  // the corrected position: the first pair's (rtw-align(1))
    }
    Eigen::VectorXd sampled = dsp::to_time(j.ref_lo, j.ref_rate, j.ref.frames.col(j.pairs[p].ref),
                                           at, dsp::Interp::linear);
    out.frames.col(cols + p) = dsp::filtfilt(time_band, sampled);
    out.header.add_channel(pr.out_name, "m");
  }
  if (!has_recorded) {
    out.frames.col(cols + pairs) = aba.frames.col(pos).segment(first, kept);
    out.header.add_channel(stage::kRecordedPosition, "m");
  }
  out.header.set(stage::kPositionKey, stage::kPositionCorrected);
  out.header.set_start(aba.header.axis(first));
  out.header.set("align_shift", format_number(report.shift_m));
  out.header.set("align_mode", report.mode);
  out.header.set("align_correction_rms", format_number(report.correction_rms));
  if (!report.reference_match.empty())
    out.header.set("align_reference_match", report.reference_match);
  report.time_start = aba.header.axis(first);
  report.time_end = aba.header.axis(last);
  report.overlap_start = std::min(position[first], position[last]);
  report.overlap_end = std::max(position[first], position[last]);
  report.first_frame = first;
  return out;
}
}  // namespace

namespace detail {

Eigen::Index min_near_frames() {
  return 2 * kGlitchRun;
}

Signal align_frames(const Signal& aba, const std::string& aba_src, const Signal& ref,
                    const std::string& ref_src, const AlignOptions& o, AlignReport& report,
                    Eigen::Index offset) {
  check_inputs(aba, aba_src, ref, ref_src);
  validate(o, aba.header.rate(), 1.0 / ref.header.rate());
  const Job j{.aba = aba,
              .aba_src = aba_src,
              .ref = ref,
              .ref_src = ref_src,
              .o = o,
              .pairs = choose_pairs(aba.header, aba_src, ref.header, ref_src, o),
              .rate = aba.header.rate(),
              .ref_rate = ref.header.rate(),
              .h = 1.0 / ref.header.rate(),
              .ref_lo = ref.header.start(),
              .ref_hi = ref.header.axis(ref.frames.rows() - 1)};
  report = {};
  report.mode = o.rigid ? "rigid" : "drift";
  report.delay = o.delay;
  report.phase_delay = o.phase_delay;
  report.sleepers = o.sleepers;
  const Near near = near_frames(j, report, offset);
  const dsp::SpaceSignal space = displacement_on_grid(j, near, report);
  estimate_shifts(j, space, band_limit_pairs(j, space), report);
  return aligned_output(j, near.position, report);
}
}  // namespace detail

Signal align(const Signal& aba, const std::string& aba_src, const Signal& ref,
             const std::string& ref_src, const AlignOptions& o, AlignReport& report) {
  validate(o);  // the options first: exit 2 whatever the data
  return detail::align_frames(aba, aba_src, ref, ref_src, o, report, 0);
}

}  // namespace rtw::align
