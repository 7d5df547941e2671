// Track-geometry indices per section (rtw/condition/indices.hpp).
#include "rtw/condition/indices.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::condition {

std::vector<WavelengthBand> level_bands() {
  return {{0.3, 1, "0.3-1m"},
          {1, 3, "1-3m"},
          {3, 25, "3-25m"},
          {25, 70, "25-70m"},
          {70, 150, "70-150m"}};
}

std::vector<WavelengthBand> reprofiling_bands() {
  return {{0.01, 0.03, "10-30mm"},
          {0.03, 0.1, "30-100mm"},
          {0.1, 0.3, "100-300mm"},
          {0.3, 1, "300-1000mm"}};
}

Eigen::VectorXd band_part(const TrackProfile& p, const WavelengthBand& b) {
  const double rate = 1 / p.spacing;  // samples per metre
  if (!(1 / b.shortest < rate / 2))
    throw DataError("the grid of " + format_number(p.spacing) + " m cannot hold the band " +
                    b.name);
  const dsp::Sos sos =
      dsp::design_butterworth(2, dsp::BandType::bandpass, {1 / b.longest, 1 / b.shortest}, rate);
  return dsp::filtfilt(sos, p.z);
}

Eigen::VectorXd versine(const TrackProfile& p, double chord) {
  const auto half = static_cast<Eigen::Index>(std::llround(chord / (2 * p.spacing)));
  const Eigen::Index n = p.z.size();
  Eigen::VectorXd v = Eigen::VectorXd::Constant(n, std::nan(""));
  for (Eigen::Index i = half; i + half < n; ++i)
    v[i] = p.z[i] - 0.5 * (p.z[i - half] + p.z[i + half]);
  return v;
}

void IndexOptions::validate() const {
  if (!(section > 0)) throw UsageError("the section must be positive");
  for (double c : chords)
    if (!(c > 0)) throw UsageError("a chord must be positive");
  if (!(band_low >= 0 && band_high > band_low))
    throw UsageError("the processing band needs 0 <= LOW < HIGH");
}

namespace {

double largest_abs(const Eigen::Ref<const Eigen::VectorXd>& x) {
  double m = std::nan("");
  for (double v : x)
    if (std::isfinite(v)) m = std::isfinite(m) ? std::max(m, std::abs(v)) : std::abs(v);
  return m;
}

bool carries(const SectionIndices& s, const WavelengthBand& b) {
  return b.shortest >= s.shortest && b.longest <= s.longest;
}

// The wavelengths a section carries: up to the slowest speed over the band's low edge (and the
// section itself), down to the fastest over its high edge and twice the measured samples'
// distance.
void carried(SectionIndices& s, const TrackProfile& p, Eigen::Index i0, Eigen::Index n,
             const IndexOptions& o) {
  s.longest = o.section;
  s.shortest = 2 * std::max(p.sample_distance, p.spacing);
  if (p.speed.size() != p.z.size()) return;
  const auto v = p.speed.segment(i0, n).cwiseAbs();
  s.speed_min = v.minCoeff(), s.speed_max = v.maxCoeff();
  if (o.band_low > 0) s.longest = std::min(s.longest, s.speed_min / o.band_low);
  s.shortest = std::max(s.shortest, s.speed_max / o.band_high);
}

}  // namespace

TrackIndices track_indices(const TrackProfile& p, const IndexOptions& o) {
  o.validate();
  TrackIndices t{level_bands(), reprofiling_bands(), o.chords, {}};
  const double rate = 1 / p.spacing;
  // Each band's part of the whole profile once (the bands the grid can hold and a section can
  // carry); the sections then read their samples of it.
  auto parts = [&](const std::vector<WavelengthBand>& bands) {
    std::vector<Eigen::VectorXd> out;
    for (const auto& b : bands)
      out.push_back(1 / b.shortest < rate / 2 && b.longest <= o.section ? band_part(p, b)
                                                                        : Eigen::VectorXd());
    return out;
  };
  const auto level = parts(t.level), reprofiling = parts(t.reprofiling);
  std::vector<Eigen::VectorXd> chord;
  for (double c : o.chords) chord.push_back(versine(p, c));

  // A section is whole when the grid holds every point of [a, b) (as rtw-roughness counts).
  const double end = p.end() + p.spacing * (1 + 1e-9);
  for (auto k = static_cast<long long>(std::ceil(p.start / o.section - 1e-9));; ++k) {
    const double a = static_cast<double>(k) * o.section, b = a + o.section;
    if (b > end) break;
    const auto i0 = static_cast<Eigen::Index>(std::ceil((a - p.start) / p.spacing - 1e-9));
    const auto i1 = static_cast<Eigen::Index>(std::ceil((b - p.start) / p.spacing - 1e-9));
    const Eigen::Index n = std::min<Eigen::Index>(i1, p.z.size()) - i0;
    if (n < 2) continue;
    if (p.valid.size() == p.z.size() && p.valid.segment(i0, n).minCoeff() < 1) {
      ++t.left_out;
      continue;
    }
    SectionIndices s;
    s.start = a, s.end = b;
    carried(s, p, i0, n, o);
    for (std::size_t j = 0; j < t.level.size(); ++j) {
      const bool ok = carries(s, t.level[j]) && level[j].size() > 0;
      const auto z = ok ? level[j].segment(i0, n) : level[j].segment(0, 0);
      s.rms.push_back(ok ? std::sqrt(z.squaredNorm() / static_cast<double>(n)) : std::nan(""));
      s.peak.push_back(ok ? largest_abs(z) : std::nan(""));
    }
    for (std::size_t j = 0; j < o.chords.size(); ++j)
      s.versine.push_back(o.chords[j] <= s.longest ? largest_abs(chord[j].segment(i0, n))
                                                   : std::nan(""));
    for (std::size_t j = 0; j < t.reprofiling.size(); ++j) {
      const bool ok = carries(s, t.reprofiling[j]) && reprofiling[j].size() > 0;
      const auto z = ok ? reprofiling[j].segment(i0, n) : reprofiling[j].segment(0, 0);
      s.peak_to_valley.push_back(ok ? z.maxCoeff() - z.minCoeff() : std::nan(""));
    }
    s.isolated_peak = largest_abs(p.z.segment(i0, n));
    t.sections.push_back(std::move(s));
  }
  if (t.sections.empty() && t.left_out > 0)
    throw DataError("every one of the " + std::to_string(t.left_out) +
                    " whole sections holds samples the profile's _valid companion marks invalid");
  if (t.sections.empty())
    throw DataError("the profile (" + format_number(p.start) + " to " + format_number(p.end()) +
                    " m) covers no whole section of " + format_number(o.section) + " m");
  return t;
}

std::string indices_csv(const TrackIndices& t) {
  std::ostringstream out;
  out << "start_m,end_m,speed_min,speed_max,shortest_m,longest_m";
  for (const auto& b : t.level) out << ",rms_" << b.name << "_mm,peak_" << b.name << "_mm";
  for (double c : t.chords) out << ",versine_" << format_number(c) << "m_mm";
  for (const auto& b : t.reprofiling) out << ",ptv_" << b.name << "_mm";
  out << ",isolated_peak_mm\n";
  auto cell = [&](double v, double scale) {
    out << ',';
    if (std::isfinite(v)) out << format_number(v * scale);
  };
  for (const auto& s : t.sections) {
    out << format_number(s.start) << ',' << format_number(s.end);
    cell(s.speed_min, 1), cell(s.speed_max, 1), cell(s.shortest, 1), cell(s.longest, 1);
    for (std::size_t j = 0; j < s.rms.size(); ++j) cell(s.rms[j], 1e3), cell(s.peak[j], 1e3);
    for (double v : s.versine) cell(v, 1e3);
    for (double v : s.peak_to_valley) cell(v, 1e3);
    cell(s.isolated_peak, 1e3);
    out << '\n';
  }
  return out.str();
}

}  // namespace rtw::condition
