#include "rtw/condition/roughness.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include "rtw/convert/csv.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/fft.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::condition {

std::vector<Band> roughness_bands() {
  const auto& levels = synth::iso3095_levels();
  std::vector<Band> bands;
  for (std::size_t b = 0; b < levels.size(); ++b) {
    // The band edges rtw-synth draws its roughness in (src/synth/profile.cpp).
    const double centre = std::pow(10.0, -(4.0 + static_cast<double>(b)) / 10.0);
    bands.push_back({synth::iso3095_wavelengths()[b], centre * std::pow(10.0, 0.05),
                     centre * std::pow(10.0, -0.05), levels[b]});
  }
  return bands;
}

Eigen::VectorXd band_levels(const Eigen::Ref<const Eigen::VectorXd>& stretch, double spacing,
                            double sample_distance) {
  // A copy: Eigen's vectorised sums depend on where the stretch starts in memory (the scalar
  // head before the first aligned packet), and a section must get the same levels whether it
  // comes from a whole journey or from a stretch held while streaming.
  const Eigen::VectorXd z = stretch;
  const auto bands = roughness_bands();
  const Eigen::Index n = z.size();
  Eigen::VectorXd out =
      Eigen::VectorXd::Constant(static_cast<Eigen::Index>(bands.size()), std::nan(""));
  if (n < 8) return out;
  // The stretch less its mean and linear trend (least squares), Hann-windowed.
  const double nn = static_cast<double>(n), mean_u = 0.5 * (nn - 1);
  double su = 0, suz = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) - mean_u;
    su += u * u, suz += u * z[i];
  }
  const double mean = z.mean(), slope = suz / su;
  std::vector<double> y(static_cast<std::size_t>(n));
  double w2 = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = 0.5 * (1 - std::cos(2 * std::numbers::pi * static_cast<double>(i) / nn));
    w2 += w * w;
    y[static_cast<std::size_t>(i)] = w * (z[i] - mean - slope * (static_cast<double>(i) - mean_u));
  }
  const Eigen::VectorXcd spec = dsp::rfft(Eigen::Map<const Eigen::VectorXd>(y.data(), n));
  // One-sided periodogram: the mean squares of the bins add up to that of the stretch.
  const double scale = 2.0 / (nn * w2), period = nn * spacing;
  for (std::size_t b = 0; b < bands.size(); ++b) {
    if (bands[b].shortest < 2 * sample_distance || bands[b].longest > period / 4) continue;
    const auto k_lo = static_cast<std::size_t>(std::ceil(period / bands[b].longest));
    const auto k_hi = std::min(static_cast<std::size_t>(std::ceil(period / bands[b].shortest)),
                               static_cast<std::size_t>(n / 2));
    double power = 0;
    for (std::size_t k = k_lo; k < k_hi; ++k)
      power += scale * std::norm(spec[static_cast<Eigen::Index>(k)]);
    out[static_cast<Eigen::Index>(b)] = 10 * std::log10(std::max(power, 1e-300) / 1e-12);
  }
  return out;
}

void RoughnessOptions::validate() const {
  if (!(section > 0)) throw UsageError("--section must be positive");
}

namespace {

// The samples of a section on a grid `spacing` apart. A section needs samples for a spectrum
// (band_levels: 8 at least); a shorter one would make the loop of add_sections count sections
// of no samples without end.
Eigen::Index section_samples(const RoughnessOptions& o, double spacing) {
  const double per = std::round(o.section / spacing);
  if (!(per >= 8))
    throw UsageError("--section " + format_number(o.section) +
                     " m is shorter than 8 samples of the profile (" + format_number(spacing) +
                     " m apart)");
  return static_cast<Eigen::Index>(std::min(per, 9e18));
}

DataError none_valid(std::size_t left_out, const std::string& companion) {
  return DataError("every whole section (" + std::to_string(left_out) + ") holds a sample " +
                   companion + " marks invalid: no spectrum");
}

DataError no_section(double first, double last, const RoughnessOptions& o) {
  return DataError("the profile (" + format_number(first) + " to " + format_number(last) +
                   " m) covers no whole section of " + format_number(o.section) + " m");
}

// The sections of a profile stretch z (grid start + i spacing) that lie entirely within
// [lo, hi] (m) and are not in `done`: band levels at every band the stretch resolves (the
// unmeasured short bands are judged at the end, by the whole journey's sample distance).
// (z holds the samples from `base` on of the grid that starts at `start`.)
// With `valid` (beside z: 1 where the profile's validity companion says valid), a section
// holding any other value is left out, its number kept in `left_out`.
void add_sections(const Eigen::VectorXd& z, double start, Eigen::Index base, double spacing,
                  double lo, double hi, const RoughnessOptions& o,
                  std::map<long long, Section>& done, const Eigen::VectorXd* valid = nullptr,
                  std::set<long long>* left_out = nullptr) {
  const Eigen::Index per = section_samples(o, spacing);
  const double eps = 1e-6 * spacing;
  for (double k = std::ceil((std::max(start, lo) - eps) / o.section);; k += 1) {
    const double a = k * o.section;
    if (a + o.section > hi + eps) break;
    const auto i0 = static_cast<Eigen::Index>(std::lround((a - start) / spacing)) - base;
    if (i0 + per > z.size()) break;
    const auto key = static_cast<long long>(k);
    if (i0 < 0 || done.count(key) || (left_out && left_out->count(key))) continue;
    if (valid && !valid->segment(i0, per)
                      .unaryExpr([](double v) { return stage::is_valid(v) ? 1.0 : 0.0; })
                      .isOnes()) {
      left_out->insert(key);
      continue;
    }
    done[key] = Section{a, a + o.section, band_levels(z.segment(i0, per), spacing, 0)};
  }
}

// The spectrum of the sections found: bands shorter than twice the sample distance not
// resolved, the energy mean over the sections in order of position.
RoughnessSpectrum assemble(std::map<long long, Section>& done, double sample_distance,
                           std::size_t left_out = 0) {
  RoughnessSpectrum s;
  s.left_out = static_cast<long long>(left_out);
  s.bands = roughness_bands();
  const auto nb = static_cast<Eigen::Index>(s.bands.size());
  Eigen::VectorXd power_sum = Eigen::VectorXd::Zero(nb), count = Eigen::VectorXd::Zero(nb);
  for (auto& [k, sec] : done) {
    for (Eigen::Index b = 0; b < nb; ++b) {
      if (s.bands[static_cast<std::size_t>(b)].shortest < 2 * sample_distance)
        sec.level[b] = std::nan("");
      if (std::isfinite(sec.level[b]))
        power_sum[b] += std::pow(10.0, sec.level[b] / 10), ++count[b];
    }
    s.sections.push_back(std::move(sec));
  }
  s.all = Eigen::VectorXd::Constant(nb, std::nan(""));
  for (Eigen::Index b = 0; b < nb; ++b)
    if (count[b] > 0) s.all[b] = 10 * std::log10(power_sum[b] / count[b]);
  return s;
}

// The time-domain route: the moving frames (track position, profile) held over about
// kRoughnessChunk metres at a time, mapped onto the grid by dsp::to_space as the whole journey
// would be, and the sections inside the stretch (kRoughnessMargin metres from its ends that are
// not the journey's) computed; the frames a later section needs are kept.
RoughnessSpectrum roughness_of_journey(StreamReader& reader, int c, std::optional<int> vc,
                                       double spacing, const TrackOptions& track,
                                       const RoughnessOptions& o,
                                       std::map<long long, Section>& done,
                                       std::set<long long>& left_out) {
  const Header& h = reader.header();
  const double margin = kRoughnessMargin;
  const double chunk = 3 * o.section + 2 * margin;
  std::vector<double> bx, bz, bv;  // the moving frames held: track position, profile, validity
  double largest_step = 0, lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
  Eigen::Index moving = 0;
  bool first_chunk = true;
  double dir = 0;
  // Maps the held frames and adds the sections they hold; `last`: the journey ends here.
  auto process = [&](bool last) {
    if (bx.size() < 2) return;
    const auto m = static_cast<Eigen::Index>(bx.size());
    const Eigen::Map<const Eigen::VectorXd> x(bx.data(), m);
    Eigen::MatrixXd zv(m, vc ? 2 : 1);
    zv.col(0) = Eigen::Map<const Eigen::VectorXd>(bz.data(), m);
    if (vc) zv.col(1) = Eigen::Map<const Eigen::VectorXd>(bv.data(), m);
    dsp::ToSpaceOptions to{.spacing = spacing, .drop_reversals = true};
    if (vc) to.carry = {dsp::Carry::signal, dsp::Carry::validity};
    const dsp::SpaceSignal sp = dsp::to_space(x, zv, to);
    const Eigen::VectorXd valid = vc ? Eigen::VectorXd(sp.values.col(1)) : Eigen::VectorXd();
    if (dir == 0) dir = bx.back() >= bx.front() ? 1 : -1;
    const double grid_lo = sp.start,
                 grid_hi = sp.start + static_cast<double>(sp.values.rows() - 1) * spacing;
    // The margins at the stretch's ends that are not the journey's (in the direction of travel:
    // the start is the journey's in the first stretch, the end in the last).
    const bool lo_is_end = dir > 0 ? first_chunk : last, hi_is_end = dir > 0 ? last : first_chunk;
    add_sections(sp.values.col(0), sp.start, 0, spacing, grid_lo + (lo_is_end ? -1 : margin),
                 grid_hi - (hi_is_end ? -1 : margin), o, done, vc ? &valid : nullptr, &left_out);
    first_chunk = false;
    // Keep the frames within a section and two margins of the leading end.
    const double lead = bx.back();
    std::size_t drop = 0;
    while (drop < bx.size() && dir * (lead - bx[drop]) > o.section + 2 * margin) ++drop;
    bx.erase(bx.begin(), bx.begin() + static_cast<std::ptrdiff_t>(drop));
    bz.erase(bz.begin(), bz.begin() + static_cast<std::ptrdiff_t>(drop));
    if (vc) bv.erase(bv.begin(), bv.begin() + static_cast<std::ptrdiff_t>(drop));
  };
  MovingFrames frames(h, track, [&](double x, const double* frame, double) {
    if (moving > 0) largest_step = std::max(largest_step, std::abs(x - bx.back()));
    ++moving;
    lowest = std::min(lowest, x), highest = std::max(highest, x);
    bx.push_back(x), bz.push_back(frame[c]);
    if (vc) bv.push_back(frame[*vc]);
    if (std::abs(bx.back() - bx.front()) >= chunk) process(false);
  });
  Frames block;
  while (reader.read(block)) frames.push(block);
  frames.finish();
  process(true);
  if (done.empty()) {
    if (!left_out.empty()) throw none_valid(left_out.size(), h.names()[*vc]);
    const double k0 = std::ceil(lowest / spacing - 1e-9), k1 = std::floor(highest / spacing + 1e-9);
    throw no_section(k0 * spacing, k1 * spacing, o);
  }
  return assemble(done, std::max(largest_step, spacing), left_out.size());
}

}  // namespace

RoughnessSpectrum roughness_spectrum(const TrackProfile& p, const RoughnessOptions& o) {
  o.validate();
  section_samples(o, p.spacing);  // (its error before any other)
  std::map<long long, Section> done;
  // The whole profile as one stretch whose ends are the journey's.
  add_sections(p.z, p.start, 0, p.spacing, -std::numeric_limits<double>::infinity(),
               std::numeric_limits<double>::infinity(), o, done);
  if (done.empty()) throw no_section(p.start, p.end(), o);
  return assemble(done, p.sample_distance);
}

RoughnessSpectrum roughness_stream(StreamReader& reader, const std::string& channel,
                                   const TrackOptions& track, const RoughnessOptions& o) {
  o.validate();
  track.validate();
  const Header& h = reader.header();
  const int c = h.channel_index(channel);
  const std::string unit = h.units()[static_cast<std::size_t>(c)];
  const bool space = h.domain() == Domain::space;
  if (unit != "m") {
    // An ABA (or a unit track_profile refuses, with its message): the whole journey.
    const Signal s{h, reader.read_all()};
    return roughness_spectrum(track_profile(s, channel, track), o);
  }
  const double spacing = space ? 1.0 / h.rate() : track.spacing;
  const Eigen::Index per = section_samples(o, spacing);
  const std::optional<int> vc = stage::valid_column(h, c);
  std::map<long long, Section> done;
  std::set<long long> left_out;
  Frames block;
  if (space) {  // the grid as it comes: each section once its last sample has arrived
    Eigen::VectorXd held(0), held_valid(0);
    Eigen::Index base = 0, n = 0;
    const double start = h.start();
    auto grow = [&](Eigen::VectorXd& v, int col) {
      Eigen::VectorXd grown(v.size() + block.rows());
      grown << v, block.col(col);
      v = std::move(grown);
    };
    while (reader.read(block)) {
      grow(held, c);
      if (vc) grow(held_valid, *vc);
      n += block.rows();
      // (Indices from the stream's start, as roughness_spectrum counts them.)
      add_sections(
          held, start, base, spacing, start + static_cast<double>(base) * spacing - o.section,
          std::numeric_limits<double>::infinity(), o, done, vc ? &held_valid : nullptr, &left_out);
      // Keep from the first sample a later section may need: one section back from the end.
      const Eigen::Index keep = std::min<Eigen::Index>(held.size(), per + 1);
      base += held.size() - keep;
      held = Eigen::VectorXd(held.tail(keep));
      if (vc) held_valid = Eigen::VectorXd(held_valid.tail(keep));
    }
    if (done.empty()) {
      if (!left_out.empty()) throw none_valid(left_out.size(), h.names()[*vc]);
      throw no_section(start, start + static_cast<double>(n - 1) * spacing, o);
    }
    return assemble(done, spacing, left_out.size());
  }
  return roughness_of_journey(reader, c, vc, spacing, track, o, done, left_out);
}

namespace {

// A section's start k x section as the value meant: 15 significant digits drop the rounding of
// the product (9 x 0.016 = 0.14400000000000002 reads 0.144), then the shortest form of that.
std::string section_name(double start) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.15g", start + 0.0);  // (+ 0.0: no -0)
  return format_number(std::strtod(buf, nullptr) + 0.0);
}

}  // namespace

std::string roughness_csv(const RoughnessSpectrum& s) {
  auto fixed = [](double v, int decimals) {
    if (!std::isfinite(v)) return std::string("nan");
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return std::string(buf);
  };
  std::vector<std::string> head = {"wavelength", "limit"};
  for (const auto& sec : s.sections) {
    head.push_back("s" + section_name(sec.start));
    if (sec.lo.size() > 0) {
      head.push_back(head.back() + "_lo");
      head.push_back("s" + section_name(sec.start) + "_hi");
    }
  }
  head.push_back("all");
  head.push_back("exceed");
  std::string out = csv_line(head);
  for (std::size_t b = 0; b < s.bands.size(); ++b) {
    const auto bi = static_cast<Eigen::Index>(b);
    std::vector<std::string> row = {format_number(s.bands[b].centre),
                                    fixed(s.bands[b].limit_db, 1)};
    double worst = -std::numeric_limits<double>::infinity();
    for (const auto& sec : s.sections) {
      row.push_back(fixed(sec.level[bi], 2));
      if (sec.lo.size() > 0)
        row.push_back(fixed(sec.lo[bi], 2)), row.push_back(fixed(sec.hi[bi], 2));
      if (std::isfinite(sec.level[bi])) worst = std::max(worst, sec.level[bi]);
    }
    row.push_back(fixed(s.all[bi], 2));
    row.push_back(fixed(worst - s.bands[b].limit_db, 2));
    out += csv_line(row);
  }
  return out;
}

}  // namespace rtw::condition
