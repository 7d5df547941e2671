// rtw-align's steps (paper, section 3.2): double integrate the ABA, take it to the reference's
// distance grid, band-limit both, cross-correlate, then sample the shifted reference at every
// ABA frame and band-pass it like the ABA.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "rtw/align/align.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/glitch.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/error.hpp"
#include "rtw/io/json.hpp"

namespace rtw::align {
namespace {

struct Pair {
  int aba, ref;
  std::string out_name;
};

int find_channel(const Header& h, const std::string& name, const std::string& source) {
  return with_source(source, [&] { return h.channel_index(name); });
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

}  // namespace

void validate(const AlignOptions& o) {
  if (!(o.max_shift > 0)) throw UsageError("--max-shift must be positive");
  if (!(o.band_hi > o.band_lo) || !(o.band_lo > 0))
    throw UsageError("--bandpass LO HI needs 0 < LO < HI");
  if (!o.rigid) validate(o.drift);
  if (!(o.max_jump > 0) || o.max_jump > 1e4) throw UsageError("--max-jump must lie in (0, 1e4] m");
  if (!(std::abs(o.delay) <= 1)) throw UsageError("--delay must lie in [-1, 1] s");
  if (o.delay != 0 && !o.phase_delay.empty())
    throw UsageError("give --delay or --phase-delay, not both");
  if (!(o.sleepers >= 0) || o.sleepers > 100)
    throw UsageError("--sleepers must lie in [0, 100] m (0: none)");
  if (!(o.max_shift > 0) || o.max_shift > 1e4)
    throw UsageError("--max-shift must lie in (0, 1e4] m");
}

namespace {

// align() on frames `offset` onwards of a recording (sample numbers are reported as the
// recording's); report.first_frame is the first kept frame, counted in `aba`.
Signal align_frames(const Signal& aba, const std::string& aba_src, const Signal& ref,
                    const std::string& ref_src, const AlignOptions& o, AlignReport& report,
                    Eigen::Index offset) {
  // The options first (exit 2 whatever the data), then the data.
  validate(o);
  check_inputs(aba, aba_src, ref, ref_src);
  const std::vector<Pair> pairs = choose_pairs(aba.header, aba_src, ref.header, ref_src, o);
  const int pos_channel = find_channel(aba.header, o.position, aba_src);
  const double rate = aba.header.rate(), ref_rate = ref.header.rate(), h = 1.0 / ref_rate;
  report = {};
  report.mode = o.rigid ? "rigid" : "drift";
  const auto names = aba.header.names();
  const bool has_speed = std::find(names.begin(), names.end(), o.speed) != names.end();
  const Eigen::VectorXd speed =
      has_speed ? Eigen::VectorXd(aba.frames.col(find_channel(aba.header, o.speed, aba_src)))
                : Eigen::VectorXd();
  const double ref_lo = ref.header.start(), ref_hi = ref.header.axis(ref.frames.rows() - 1);
  report.delay = o.delay;
  report.phase_delay = o.phase_delay;
  report.sleepers = o.sleepers;
  // The frames near the reference (only they can correlate; this also bounds the distance grid
  // by the reference), their position glitches bridged.
  Eigen::VectorXd position = aba.frames.col(pos_channel);
  const auto [near_first, near_last] = frames_near(position, ref_lo, ref_hi, 2 * o.max_shift);
  if (near_first < 0)
    throw DataError(ref_src + ": does not overlap the journey's positions (" +
                    format_number(position.minCoeff()) + " to " +
                    format_number(position.maxCoeff()) + " m)");
  const Eigen::Index near_n = near_last - near_first + 1;
  position.segment(near_first, near_n) =
      clean_position(position.segment(near_first, near_n), has_speed ? &speed : nullptr, near_first,
                     offset, rate, aba.header.start(), o.max_jump, aba_src, report);
  // The correlation pairs each ABA sample with the position it responds to; the output samples
  // the reference at each frame's own position.
  const Eigen::VectorXd responds_at = o.delay != 0 ? delayed(position, o.delay * rate) : position;

  // Steps 1 and 2: double integration (drift-suppressed) of the whole journey, then the frames
  // near the reference on the reference's distance grid.
  Eigen::MatrixXd displacement(aba.frames.rows(), static_cast<Eigen::Index>(pairs.size()));
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    displacement.col(static_cast<Eigen::Index>(p)) =
        dsp::integrate(aba.frames.col(pairs[p].aba), rate, Domain::time, {.times = 2});
    // The vehicle's phase lag undone, each frequency by its own delay (drift.hpp).
    if (!o.phase_delay.empty())
      displacement.col(static_cast<Eigen::Index>(p)) =
          advance(displacement.col(static_cast<Eigen::Index>(p)), rate, o.phase_delay);
  }
  report.frames_outside = aba.frames.rows() - near_n;
  if (near_n < 16) throw DataError(aba_src + ": too few samples near the reference to align");
  report.frames_reversed = count_reversed(position.segment(near_first, near_n));
  const dsp::SpaceSignal space = with_source(aba_src, [&] {
    return dsp::to_space(responds_at.segment(near_first, near_n),
                         displacement.middleRows(near_first, near_n),
                         {.spacing = h, .drop_reversals = true});
  });
  // Step 3: the same wavelength band for both.
  if (!(o.wavelength_max > o.wavelength_min) || o.wavelength_min <= 2 * h)
    throw UsageError("--wavelengths MIN MAX needs 2 * spacing < MIN < MAX");
  const dsp::Sos band = dsp::design_butterworth(
      o.order, dsp::BandType::bandpass, {1.0 / o.wavelength_max, 1.0 / o.wavelength_min}, ref_rate);
  const Eigen::Index n = space.values.rows();
  // A shift past the reference's length plus the journey's overlaps nothing: the search (and
  // its buffers) is bounded by the data, whatever the option and the reference's spacing.
  const auto m = static_cast<Eigen::Index>(
      std::min(std::ceil(o.max_shift / h), static_cast<double>(ref.frames.rows() + n)));
  std::vector<Eigen::VectorXd> signals, windows, bandlimited, refs;
  Eigen::Index i0 = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    Eigen::VectorXd d =
        bandlimit(band, space.values.col(static_cast<Eigen::Index>(p)), aba_src + ": the journey");
    Eigen::VectorXd r = bandlimit(band, ref.frames.col(pairs[p].ref), ref_src + ": the reference");
    if (o.sleepers > 0) {  // both alike, so that the notches cannot shift the peak
      d = remove_sleeper_lines(d, ref_rate, o.sleepers, 1 / o.wavelength_min);
      r = remove_sleeper_lines(r, ref_rate, o.sleepers, 1 / o.wavelength_min);
    }
    Eigen::VectorXd padded = Eigen::VectorXd::Zero(n + m);
    padded.tail(n) = taper(d.array() - d.mean());
    signals.push_back(padded);
    const Eigen::Index nominal =
        static_cast<Eigen::Index>(std::llround((space.start - ref.header.start()) / h));
    if (nominal + n + m < 0 || nominal - m >= ref.frames.rows())
      throw DataError(ref_src + ": does not overlap the journey's positions (" +
                      format_number(space.start) + " to " +
                      format_number(space.start + static_cast<double>(n - 1) * h) + " m)");
    const Eigen::Index lo = std::clamp<Eigen::Index>(nominal - m, 0, ref.frames.rows() - 1),
                       hi = std::clamp<Eigen::Index>(nominal + n + m, 0, ref.frames.rows() - 1);
    const auto raw = ref.frames.col(pairs[p].ref).segment(lo, hi - lo + 1);
    if (raw.maxCoeff() == raw.minCoeff())
      throw DataError(ref_src + ": channel " + ref.header.names()[pairs[p].ref] +
                      " is flat over the journey's span; nothing to correlate");
    windows.push_back(reference_window(r, ref.header.start(), h, space.start, n, m, i0));
    bandlimited.push_back(std::move(d));
    refs.push_back(std::move(r));
  }
  // Step 4: one shift from all pairs together, or one per pair; in drift mode the curve through
  // the local shifts, starting from it.
  const double delta = ref.header.start() + static_cast<double>(i0) * h - space.start;
  auto subset = [](const std::vector<Eigen::VectorXd>& v, std::size_t first, std::size_t count) {
    return std::vector<Eigen::VectorXd>(v.begin() + static_cast<std::ptrdiff_t>(first),
                                        v.begin() + static_cast<std::ptrdiff_t>(first + count));
  };
  auto estimate = [&](std::size_t first, std::size_t count) {
    Shift s = estimate_shift(subset(windows, first, count), subset(signals, first, count),
                             static_cast<int>(m));
    if (s.at_limit)
      throw DataError(aba_src + ": the best shift lies at the --max-shift limit of " +
                      format_number(o.max_shift) + " m; the true shift may be larger");
    const double shift_m = -(delta + s.lag * h);
    DriftResult drift;
    if (!o.rigid)
      drift = estimate_drift(subset(bandlimited, first, count), space.start,
                             subset(refs, first, count), ref.header.start(), h, shift_m, o.drift);
    return std::tuple<Shift, double, DriftResult>{s, shift_m, drift};
  };
  const std::size_t groups = o.per_channel ? pairs.size() : 1;
  for (std::size_t g = 0; g < groups; ++g) {
    auto [s, shift_m, drift] = estimate(o.per_channel ? g : 0, o.per_channel ? 1 : pairs.size());
    if (!o.rigid && !drift.resolved) {
      report.mode = "rigid";
      report.warnings.push_back("drift not resolved (" + drift.reason + "); the rigid shift of " +
                                format_number(shift_m) + " m is applied");
    }
    for (std::size_t p = 0; p < pairs.size(); ++p)
      if (!o.per_channel || p == g)
        report.pairs.push_back({aba.header.names()[pairs[p].aba], ref.header.names()[pairs[p].ref],
                                pairs[p].out_name, shift_m, s, drift});
  }
  // A fallback on one group is a fallback on all: one journey gets one kind of correction.
  if (report.mode == "rigid")
    for (auto& p : report.pairs) p.drift.resolved = false;
  report.shift_m = report.pairs[0].shift_m;
  report.low_confidence =
      std::any_of(report.pairs.begin(), report.pairs.end(),
                  [](const PairReport& p) { return p.shift.confidence < kLowConfidence; });

  // Steps 5 and 6: the reference at every frame's corrected position, trimmed, band-passed.
  // The longest run of frames whose corrected positions all lie on the reference.
  Eigen::Index first = -1, last = -1, run_start = -1;
  for (Eigen::Index i = 0; i <= position.size(); ++i) {
    bool inside = i < position.size();
    for (const auto& p : report.pairs) {
      if (!inside) break;
      const double x = position[i] - p.correction(position[i]);
      inside = x >= ref_lo && x <= ref_hi;
    }
    if (inside && run_start < 0) run_start = i;
    if (!inside && run_start >= 0) {
      if (first < 0 || i - 1 - run_start > last - first) first = run_start, last = i - 1;
      run_start = -1;
    }
  }
  if (first < 0) throw DataError(ref_src + ": the shifted reference does not overlap the journey");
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
  const dsp::Sos time_band =
      dsp::design_butterworth(o.order, dsp::BandType::bandpass, {o.band_lo, o.band_hi}, rate);
  if (kept <= dsp::default_padlen(time_band))
    throw DataError(aba_src + ": the overlap is too short");
  Signal out{aba.header, Frames(kept, aba.frames.cols() + static_cast<Eigen::Index>(pairs.size()))};
  out.frames.leftCols(aba.frames.cols()) = aba.frames.middleRows(first, kept);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto& pr = report.pairs[p];
    Eigen::VectorXd correction(kept);
    for (Eigen::Index i = 0; i < kept; ++i) correction[i] = pr.correction(position[first + i]);
    if (p == 0) {
      const double mean = correction.mean();
      report.correction_rms = std::sqrt((correction.array() - mean).square().mean());
      report.correction_p2p = correction.maxCoeff() - correction.minCoeff();
    }
    Eigen::VectorXd at = position.segment(first, kept) - correction;
    Eigen::VectorXd sampled =
        dsp::to_time(ref_lo, ref_rate, ref.frames.col(pairs[p].ref), at, dsp::Interp::linear);
    out.frames.col(aba.frames.cols() + static_cast<Eigen::Index>(p)) =
        dsp::filtfilt(time_band, sampled);
    out.header.add_channel(pr.out_name, "m");
  }
  out.header.set_start(aba.header.axis(first));
  out.header.set("align_shift", format_number(report.shift_m));
  out.header.set("align_mode", report.mode);
  out.header.set("align_correction_rms", format_number(report.correction_rms));
  report.time_start = aba.header.axis(first);
  report.time_end = aba.header.axis(last);
  report.overlap_start = std::min(position[first], position[last]);
  report.overlap_end = std::max(position[first], position[last]);
  report.first_frame = first;
  return out;
}

}  // namespace

Signal align(const Signal& aba, const std::string& aba_src, const Signal& ref,
             const std::string& ref_src, const AlignOptions& o, AlignReport& report) {
  return align_frames(aba, aba_src, ref, ref_src, o, report, 0);
}

namespace {

// The drift curve as rtw-align(1) documents it: every window, and the knots of the curve.
void write_drift(std::ostream& out, const DriftResult& d) {
  out << "{\"resolved\": " << (d.resolved ? "true" : "false")
      << ", \"reason\": " << json::quote(d.reason)
      << ", \"residual_rms_m\": " << json::number(d.residual_rms)
      << ", \"curvature_per_m\": " << json::number(d.curvature) << ", \"windows\": [";
  for (std::size_t i = 0; i < d.windows.size(); ++i) {
    const auto& w = d.windows[i];
    out << (i ? ", " : "") << "{\"distance_m\": " << json::number(w.distance)
        << ", \"shift_m\": " << json::number(w.shift) << ", \"peak\": " << json::number(w.peak)
        << ", \"confidence\": " << json::number(w.confidence)
        << ", \"accepted\": " << (w.accepted ? "true" : "false")
        << ", \"reason\": " << json::quote(w.reason) << ", \"fitted_m\": " << json::number(w.fitted)
        << "}";
  }
  out << "], \"curve\": {\"start_m\": " << json::number(d.curve.start)
      << ", \"spacing_m\": " << json::number(d.curve.spacing) << ", \"values_m\": [";
  for (std::size_t i = 0; i < d.curve.values.size(); ++i)
    out << (i ? ", " : "") << json::number(d.curve.values[i]);
  out << "]}}";
}

}  // namespace

void AlignReport::write_json(std::ostream& out) const {
  const PairReport& p0 = pairs.at(0);
  out << "{\"shift_m\": " << json::number(shift_m) << ", \"peak\": " << json::number(p0.shift.peak)
      << ", \"confidence\": " << json::number(p0.shift.confidence)
      << ", \"next_peak\": " << json::number(p0.shift.next_peak)
      << ", \"overlap_start_m\": " << json::number(overlap_start)
      << ", \"overlap_end_m\": " << json::number(overlap_end)
      << ", \"overlap_start_s\": " << json::number(time_start)
      << ", \"overlap_end_s\": " << json::number(time_end)
      << ", \"low_confidence\": " << (low_confidence ? "true" : "false")
      << ", \"mode\": " << json::quote(mode) << ", \"delay_s\": " << json::number(delay)
      << ", \"phase_delay\": [";
  for (std::size_t i = 0; i < phase_delay.frequency.size(); ++i)
    out << (i ? ", " : "") << "{\"frequency_hz\": " << json::number(phase_delay.frequency[i])
        << ", \"delay_s\": " << json::number(phase_delay.delay[i]) << "}";
  out << "], \"sleeper_spacing_m\": " << json::number(sleepers)
      << ", \"correction_rms_m\": " << json::number(correction_rms)
      << ", \"correction_p2p_m\": " << json::number(correction_p2p)
      << ", \"windows\": " << p0.drift.windows.size()
      << ", \"windows_rejected\": " << p0.drift.rejected << ", \"warnings\": [";
  for (std::size_t i = 0; i < warnings.size(); ++i)
    out << (i ? ", " : "") << json::quote(warnings[i]);
  out << "], \"position_glitches\": " << glitch_count << ", \"glitches\": [";
  for (std::size_t i = 0; i < glitches.size(); ++i)
    out << (i ? ", " : "") << "{\"sample\": " << glitches[i].sample
        << ", \"time_s\": " << json::number(glitches[i].time)
        << ", \"position_m\": " << json::number(glitches[i].position) << "}";
  out << "], \"frames_outside_reference\": " << frames_outside
      << ", \"frames_reversed\": " << frames_reversed << ", \"drift\": ";
  write_drift(out, p0.drift);
  out << ", \"pairs\": [";
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    out << (i ? ", " : "") << "{\"channel\": " << json::quote(p.channel)
        << ", \"ref_channel\": " << json::quote(p.ref_channel)
        << ", \"out_name\": " << json::quote(p.out_name)
        << ", \"shift_m\": " << json::number(p.shift_m)
        << ", \"peak\": " << json::number(p.shift.peak)
        << ", \"confidence\": " << json::number(p.shift.confidence);
    if (i > 0 && p.drift.windows.size() != p0.drift.windows.size()) {
      out << ", \"drift\": ";
      write_drift(out, p.drift);
    }
    out << "}";
  }
  out << "]";
}

std::string AlignReport::json() const {
  std::ostringstream out;
  write_json(out);
  out << "}\n";
  return out.str();
}

void AlignOptions::register_on(cli::Parser& p) {
  p.option("channel", &channels, "ABA",
           "ABA channel to align (repeatable; default aba_left and aba_right, or the first)");
  p.option("ref-channel", &ref_channels, "NAME",
           "reference channel for each --channel (default profile_SIDE, or the first)");
  p.option("out-name", &out_names, "NAME",
           "name of each added channel (default the reference channel's name)");
  p.option("position", &position, "NAME", "position channel in m (default position)");
  p.option("max-shift", &max_shift, "M", "largest shift searched, in m (default 5)");
  // Two options of the same shape: a band as two numbers.
  auto band = [&p](const std::string& name, double* lo, double* hi, const std::string& help) {
    p.option(name, 2, "LO HI", help, [name, lo, hi](auto v) {
      *lo = cli::to_double("--" + name, v[0]);
      *hi = cli::to_double("--" + name, v[1]);
    });
  };
  band("wavelengths", &wavelength_min, &wavelength_max,
       "wavelength band (m) both are limited to for the correlation (default 0.1 3)");
  band("bandpass", &band_lo, &band_hi,
       "band-pass (Hz) of the aligned reference in the time domain (default 1 1000)");
  p.flag("per-channel", &per_channel, "estimate one shift (and curve) per channel pair");
  p.flag("rigid", &rigid, "apply the single shift only (the paper's method), no drift");
  p.option("drift-window", &drift.window, "M", "drift: correlation window (default 6)");
  p.option("drift-hop", &drift.hop, "M", "drift: distance between windows (default 1)");
  p.option("drift-search", &drift.search, "M",
           "drift: local shift searched about the rigid shift (default 1)");
  p.option("drift-refine", &drift.refine, "M",
           "drift: local shift searched about the curve in later passes (default 0.1)");
  p.option("delay", &delay, "S",
           "the ABA's lag behind the rail under the axle, a vehicle calibration (default 0)");
  p.option("phase-delay", 1, "F:S,...",
           "the ABA's phase delay behind the rail per frequency (Hz:s pairs), a vehicle "
           "calibration (instead of --delay)",
           [this](auto v) { phase_delay = parse_phase_delay(v[0]); });
  p.option("sleepers", &sleepers, "M",
           "sleeper spacing whose passing lines are notched out of the correlation (default 0: "
           "none)");
  p.option("drift-knots", &drift.knots, "M", "drift: knot spacing of the curve (default 2)");
  p.option("drift-curvature", &drift.curvature, "PER_M",
           "drift: curvature scale of the smoothness penalty (default 0: by cross-validation)");
  p.option("max-jump", &max_jump, "M",
           "position step beyond the speed's reach that marks a glitch (default 1)");
  p.flag("all-frames", &all_frames,
         "write every frame, the reference channels NaN outside the segments (the default with "
         "several references)");
}

namespace {

// Frames in recording order, the oldest numbered `base`: appended at the back, released at the
// front. The storage grows to the most frames ever held, never to the recording's length.
class HeldFrames {
 public:
  explicit HeldFrames(Eigen::Index cols = 0) : buf_(0, cols) {}
  Eigen::Index base() const { return base_; }
  Eigen::Index end() const { return base_ + size_; }
  // Appends `in` (its columns first, NaN in the rest).
  void append(const Frames& in) {
    const Eigen::Index n = in.rows();
    if (head_ + size_ + n > buf_.rows()) {
      if (size_ > 0) buf_.topRows(size_) = buf_.middleRows(head_, size_).eval();
      head_ = 0;
      if (size_ + n > buf_.rows())
        buf_.conservativeResize(std::max(2 * buf_.rows(), size_ + n), buf_.cols());
    }
    auto rows = buf_.middleRows(head_ + size_, n);
    rows.leftCols(in.cols()) = in;
    rows.rightCols(buf_.cols() - in.cols()).setConstant(std::nan(""));
    size_ += n;
  }
  // Frames first .. first + count - 1 (recording numbers; they must be held).
  auto rows(Eigen::Index first, Eigen::Index count) {
    return buf_.middleRows(head_ + first - base_, count);
  }
  // Releases the frames before `upto`.
  Frames release(Eigen::Index upto) {
    const Eigen::Index n = std::clamp<Eigen::Index>(upto - base_, 0, size_);
    Frames out = buf_.middleRows(head_, n);
    head_ += n, size_ -= n, base_ += n;
    return out;
  }

 private:
  Frames buf_;
  Eigen::Index head_ = 0, size_ = 0, base_ = 0;
};

// A pass needs this many frames near its segment: fewer are a position glitch into it.
constexpr Eigen::Index kMinNearFrames = 2 * kGlitchRun;

struct Segment {
  std::string path, source;
  Signal signal;
  double lo = 0, hi = 0;  // m: positions of the reference's first and last sample
  bool open = false;      // a pass is being held
  Eigen::Index first = 0, last_near = 0, near = 0;
  bool passed = false;
};

class SegmentStage : public stage::Stage {
 public:
  SegmentStage(std::vector<std::string> references, AlignOptions o, SegmentsReport& report)
      : o_(std::move(o)), report_(report) {
    for (auto& r : references) segments_.push_back({.path = std::move(r)});
  }

  Header header(const Header& in) override {
    validate(o_);
    if (segments_.empty()) throw UsageError("--reference REF is required");
    if (in.domain() != Domain::time) throw DataError("the ABA stream must be in the time domain");
    std::vector<std::string> names;
    for (auto& s : segments_) {
      Input rin(s.path);
      StreamReader reader(rin);
      s.source = reader.source();
      s.signal = {reader.header(), with_source(s.source, [&] { return reader.read_all(); })};
      if (s.signal.header.domain() != Domain::space)
        throw DataError(s.source, "the reference must be in the space domain (a trolley profile)");
      if (s.signal.frames.rows() < 16) throw DataError(s.source, "too few samples to align");
      s.lo = s.signal.header.start();
      s.hi = s.signal.header.axis(s.signal.frames.rows() - 1);
      std::vector<std::string> these;
      for (const auto& p : choose_pairs(in, "", s.signal.header, s.source, o_))
        these.push_back(p.out_name);
      if (names.empty()) names = these;
      if (these != names)
        throw DataError(s.source, "adds other channels than " + segments_[0].source +
                                      " (give every reference the same channels)");
    }
    in_ = in;
    pos_ = find_channel(in, o_.position, "");
    context_ = static_cast<Eigen::Index>(std::ceil(kContext * in.rate()));
    single_ = segments_.size() == 1 && !o_.all_frames;
    report_ = {};
    report_.references = segments_.size();
    Header out = in;
    for (const auto& n : names) out.add_channel(n, "m");
    held_ = HeldFrames(out.channels());
    return out;
  }

  Frames push(const Frames& in) override {
    const Eigen::Index begin = held_.end();
    held_.append(in);
    const double margin = 2 * o_.max_shift;
    for (Eigen::Index r = 0; r < in.rows(); ++r) {
      const Eigen::Index i = begin + r;
      const double x = in(r, pos_);
      lowest_ = std::min(lowest_, x), highest_ = std::max(highest_, x);
      for (auto& s : segments_) {
        if (x >= s.lo - margin && x <= s.hi + margin) {
          if (!s.open) s.open = true, s.first = std::max(i - context_, held_.base()), s.near = 0;
          s.last_near = i, ++s.near;
        } else if (s.open && i - s.last_near > context_) {
          close(s, i - 1);
        }
      }
    }
    return release(held_.end() - context_);
  }

  Frames finish() override {
    for (auto& s : segments_)
      if (s.open) close(s, held_.end() - 1);
    if (single_ && !written_) {
      if (held_.end() < 16) throw DataError("too few samples to align");
      throw DataError(segments_[0].source + ": does not overlap the journey's positions (" +
                      format_number(lowest_) + " to " + format_number(highest_) + " m)");
    }
    std::stable_sort(
        report_.passes.begin(), report_.passes.end(),
        [](const SegmentPass& a, const SegmentPass& b) { return a.frame_first < b.frame_first; });
    for (const auto& s : segments_)
      if (!s.passed) report_.passes.push_back({.reference = s.path, .written = false});
    return release(held_.end());
  }

  std::optional<Header> late_header() const override { return header_; }
  bool writes_nonfinite() const override { return !single_; }

 private:
  // The pass of `s` over frames s.first .. last ends: it is aligned, and its kept span gets the
  // reference channels.
  void close(Segment& s, Eigen::Index last) {
    s.open = false;
    if (s.near < kMinNearFrames) return;
    s.passed = true;
    SegmentPass pass{.reference = s.path, .frame_first = s.first, .frame_last = last};
    const Eigen::Index n = last - s.first + 1, cols = in_.channels();
    Signal frames{in_, held_.rows(s.first, n).leftCols(cols)};
    // (The start only where it moves, so that one short journey is aligned bit for bit as a
    // whole one.)
    if (s.first > 0) frames.header.set_start(in_.axis(s.first));
    pass.time_first = in_.axis(s.first), pass.time_last = in_.axis(last);
    try {
      const Signal out = align_frames(frames, "", s.signal, s.source, o_, pass.align, s.first);
      pass.status = "aligned";
      const Eigen::Index kept_first = s.first + pass.align.first_frame, kept = out.frames.rows();
      pass.written = !single_ || !written_;
      if (pass.written) {
        held_.rows(kept_first, kept).rightCols(out.frames.cols() - cols) =
            out.frames.rightCols(out.frames.cols() - cols);
      } else {
        pass.align.warnings.push_back(
            "a later pass over the reference, not written (one reference writes its first pass; "
            "--all-frames writes every pass)");
      }
      if (single_ && !written_) {
        header_ = out.header;
        kept_first_ = kept_first, kept_last_ = kept_first + kept - 1;
        written_ = true;
      }
    } catch (DataError& e) {
      if (single_) throw;
      pass.status = "failed";
      pass.error = (e.source().empty() ? std::string() : e.source() + ": ") + e.what();
      pass.written = false;
    }
    report_.passes.push_back(std::move(pass));
  }

  // The held frames that no pass can still need, up to `upto`: written (one reference: those
  // of its kept span only) and let go.
  Frames release(Eigen::Index upto) {
    for (const auto& s : segments_)
      if (s.open) upto = std::min(upto, s.first);
    const Eigen::Index base = held_.base();
    Frames f = held_.release(upto);
    if (!single_) return f;
    const Eigen::Index lo = std::clamp<Eigen::Index>(kept_first_ - base, 0, f.rows()),
                       hi = std::clamp<Eigen::Index>(kept_last_ + 1 - base, 0, f.rows());
    if (!written_ || hi <= lo) return Frames(0, f.cols());
    return f.middleRows(lo, hi - lo);
  }

  AlignOptions o_;
  SegmentsReport& report_;
  std::vector<Segment> segments_;
  Header in_;
  std::optional<Header> header_;
  HeldFrames held_;
  int pos_ = 0;
  Eigen::Index context_ = 0, kept_first_ = 0, kept_last_ = -1;
  bool single_ = true, written_ = false;
  double lowest_ = std::numeric_limits<double>::infinity(), highest_ = -lowest_;
};

void write_pass(std::ostream& out, const SegmentPass& p) {
  out << "{\"reference\": " << json::quote(p.reference)
      << ", \"status\": " << json::quote(p.status);
  if (p.status != "not passed")
    out << ", \"frame_first\": " << p.frame_first << ", \"frame_last\": " << p.frame_last
        << ", \"time_first_s\": " << json::number(p.time_first)
        << ", \"time_last_s\": " << json::number(p.time_last)
        << ", \"written\": " << (p.written ? "true" : "false");
  if (p.status == "failed") out << ", \"error\": " << json::quote(p.error);
  if (p.status == "aligned") {
    out << ", \"report\": ";
    p.align.write_json(out);
    out << "}";
  }
  out << "}";
}

}  // namespace

std::string SegmentsReport::json() const {
  std::ostringstream out;
  const auto first = std::find_if(passes.begin(), passes.end(),
                                  [](const SegmentPass& p) { return p.status == "aligned"; });
  std::size_t aligned = 0, not_passed = 0;
  for (const auto& p : passes)
    aligned += p.status == "aligned", not_passed += p.status == "not passed";
  if (references == 1 && first != passes.end()) {
    first->align.write_json(out);
    out << ", ";
  } else {
    out << "{";
  }
  out << "\"references\": " << references << ", \"passes_aligned\": " << aligned
      << ", \"passes_failed\": " << passes.size() - aligned - not_passed
      << ", \"references_not_passed\": " << not_passed << ", \"segments\": [";
  for (std::size_t i = 0; i < passes.size(); ++i) {
    out << (i ? ", " : "");
    write_pass(out, passes[i]);
  }
  out << "]}\n";
  return out.str();
}

std::unique_ptr<stage::Stage> align_stage(const std::vector<std::string>& references,
                                          const AlignOptions& o, SegmentsReport& report) {
  return std::make_unique<SegmentStage>(references, o, report);
}

}  // namespace rtw::align
