// rtw-align's steps (paper, section 3.2): double integrate the ABA, take it to the reference's
// distance grid, band-limit both, cross-correlate, then sample the shifted reference at every
// ABA frame and band-pass it like the ABA.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "rtw/align/align.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/filter.hpp"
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

}  // namespace

Signal align(const Signal& aba, const std::string& aba_src, const Signal& ref,
             const std::string& ref_src, const AlignOptions& o, AlignReport& report) {
  check_inputs(aba, aba_src, ref, ref_src);
  const std::vector<Pair> pairs = choose_pairs(aba.header, aba_src, ref.header, ref_src, o);
  const int pos_channel = find_channel(aba.header, o.position, aba_src);
  const double rate = aba.header.rate(), ref_rate = ref.header.rate(), h = 1.0 / ref_rate;
  const Eigen::VectorXd position = aba.frames.col(pos_channel);

  // Steps 1 and 2: double integration (drift-suppressed), then the reference's distance grid.
  Eigen::MatrixXd displacement(aba.frames.rows(), static_cast<Eigen::Index>(pairs.size()));
  for (std::size_t p = 0; p < pairs.size(); ++p)
    displacement.col(static_cast<Eigen::Index>(p)) =
        dsp::integrate(aba.frames.col(pairs[p].aba), rate, Domain::time, {.times = 2});
  const dsp::SpaceSignal space = with_source(aba_src, [&] {
    return dsp::to_space(position, displacement, {.spacing = h, .drop_reversals = true});
  });
  // Step 3: the same wavelength band for both.
  if (!(o.wavelength_max > o.wavelength_min) || o.wavelength_min <= 2 * h)
    throw UsageError("--wavelengths MIN MAX needs 2 * spacing < MIN < MAX");
  const dsp::Sos band = dsp::design_butterworth(
      o.order, dsp::BandType::bandpass, {1.0 / o.wavelength_max, 1.0 / o.wavelength_min}, ref_rate);
  const Eigen::Index n = space.values.rows();
  const auto m = static_cast<Eigen::Index>(std::ceil(o.max_shift / h));
  std::vector<Eigen::VectorXd> signals, windows;
  Eigen::Index i0 = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    Eigen::VectorXd d =
        bandlimit(band, space.values.col(static_cast<Eigen::Index>(p)), aba_src + ": the journey");
    Eigen::VectorXd r = bandlimit(band, ref.frames.col(pairs[p].ref), ref_src + ": the reference");
    Eigen::VectorXd padded = Eigen::VectorXd::Zero(n + m);
    padded.tail(n) = taper(d.array() - d.mean());
    signals.push_back(padded);
    const Eigen::Index nominal =
        static_cast<Eigen::Index>(std::llround((space.start - ref.header.start()) / h));
    if (nominal + n + m < 0 || nominal - m >= ref.frames.rows())
      throw DataError(ref_src + ": does not overlap the journey's positions (" +
                      format_number(space.start) + " to " +
                      format_number(space.start + (n - 1) * h) + " m)");
    const Eigen::Index lo = std::clamp<Eigen::Index>(nominal - m, 0, ref.frames.rows() - 1),
                       hi = std::clamp<Eigen::Index>(nominal + n + m, 0, ref.frames.rows() - 1);
    const auto raw = ref.frames.col(pairs[p].ref).segment(lo, hi - lo + 1);
    if (raw.maxCoeff() == raw.minCoeff())
      throw DataError(ref_src + ": channel " + ref.header.names()[pairs[p].ref] +
                      " is flat over the journey's span; nothing to correlate");
    windows.push_back(reference_window(r, ref.header.start(), h, space.start, n, m, i0));
  }
  // Step 4: one shift from all pairs together, or one per pair.
  const double delta = ref.header.start() + static_cast<double>(i0) * h - space.start;
  auto estimate = [&](std::size_t first, std::size_t count) {
    std::vector<Eigen::VectorXd> a(windows.begin() + first, windows.begin() + first + count),
        b(signals.begin() + first, signals.begin() + first + count);
    Shift s = estimate_shift(a, b, static_cast<int>(m));
    if (s.at_limit)
      throw DataError(aba_src + ": the best shift lies at the --max-shift limit of " +
                      format_number(o.max_shift) + " m; the true shift may be larger");
    return std::pair<Shift, double>{s, -(delta + s.lag * h)};
  };
  report = {};
  const std::size_t groups = o.per_channel ? pairs.size() : 1;
  for (std::size_t g = 0; g < groups; ++g) {
    auto [s, shift_m] = estimate(o.per_channel ? g : 0, o.per_channel ? 1 : pairs.size());
    for (std::size_t p = 0; p < pairs.size(); ++p)
      if (!o.per_channel || p == g)
        report.pairs.push_back({aba.header.names()[pairs[p].aba], ref.header.names()[pairs[p].ref],
                                pairs[p].out_name, shift_m, s});
  }
  report.shift_m = report.pairs[0].shift_m;
  report.low_confidence =
      std::any_of(report.pairs.begin(), report.pairs.end(),
                  [](const PairReport& p) { return p.shift.confidence < kLowConfidence; });

  // Steps 5 and 6: the shifted reference at every frame's position, trimmed, band-passed.
  const double ref_lo = ref.header.start(), ref_hi = ref.header.axis(ref.frames.rows() - 1);
  // The longest run of frames whose shifted positions all lie on the reference.
  Eigen::Index first = -1, last = -1, run_start = -1;
  for (Eigen::Index i = 0; i <= position.size(); ++i) {
    bool inside = i < position.size();
    for (const auto& p : report.pairs) {
      if (!inside) break;
      const double x = position[i] - p.shift_m;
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
  const dsp::Sos time_band =
      dsp::design_butterworth(o.order, dsp::BandType::bandpass, {o.band_lo, o.band_hi}, rate);
  if (kept <= dsp::default_padlen(time_band))
    throw DataError(aba_src + ": the overlap is too short");
  Signal out{aba.header, Frames(kept, aba.frames.cols() + static_cast<Eigen::Index>(pairs.size()))};
  out.frames.leftCols(aba.frames.cols()) = aba.frames.middleRows(first, kept);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto& pr = report.pairs[p];
    Eigen::VectorXd at = position.segment(first, kept).array() - pr.shift_m;
    Eigen::VectorXd sampled =
        dsp::to_time(ref_lo, ref_rate, ref.frames.col(pairs[p].ref), at, dsp::Interp::linear);
    out.frames.col(aba.frames.cols() + static_cast<Eigen::Index>(p)) =
        dsp::filtfilt(time_band, sampled);
    out.header.add_channel(pr.out_name, "m");
  }
  out.header.set_start(aba.header.axis(first));
  out.header.set("align_shift", format_number(report.shift_m));
  report.time_start = aba.header.axis(first);
  report.time_end = aba.header.axis(last);
  report.overlap_start = std::min(position[first], position[last]);
  report.overlap_end = std::max(position[first], position[last]);
  return out;
}

std::string AlignReport::json() const {
  std::ostringstream out;
  const PairReport& p0 = pairs.at(0);
  out << "{\"shift_m\": " << json::number(shift_m) << ", \"peak\": " << json::number(p0.shift.peak)
      << ", \"confidence\": " << json::number(p0.shift.confidence)
      << ", \"next_peak\": " << json::number(p0.shift.next_peak)
      << ", \"overlap_start_m\": " << json::number(overlap_start)
      << ", \"overlap_end_m\": " << json::number(overlap_end)
      << ", \"overlap_start_s\": " << json::number(time_start)
      << ", \"overlap_end_s\": " << json::number(time_end)
      << ", \"low_confidence\": " << (low_confidence ? "true" : "false") << ", \"pairs\": [";
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    out << (i ? ", " : "") << "{\"channel\": " << json::quote(p.channel)
        << ", \"ref_channel\": " << json::quote(p.ref_channel)
        << ", \"out_name\": " << json::quote(p.out_name)
        << ", \"shift_m\": " << json::number(p.shift_m)
        << ", \"peak\": " << json::number(p.shift.peak)
        << ", \"confidence\": " << json::number(p.shift.confidence) << "}";
  }
  out << "]}\n";
  return out.str();
}

std::unique_ptr<stage::Stage> align_stage(const std::string& reference, const AlignOptions& o,
                                          AlignReport& report) {
  auto ref = std::make_shared<Signal>();
  auto ref_source = std::make_shared<std::string>();
  auto header = [reference, ref, ref_source](const Header& in) {
    Input rin(reference);
    StreamReader reader(rin);
    *ref_source = reader.source();
    *ref = Signal{reader.header(), with_source(*ref_source, [&] { return reader.read_all(); })};
    return in;
  };
  auto process = [o, ref, ref_source, &report](Signal aba) {
    return align(aba, "", *ref, *ref_source, o, report);
  };
  return std::make_unique<stage::WholeSignalStage>(header, process);
}

}  // namespace rtw::align
