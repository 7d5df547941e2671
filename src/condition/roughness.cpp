#include "rtw/condition/roughness.hpp"

#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <numbers>
#include <unsupported/Eigen/FFT>

#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"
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

Eigen::VectorXd band_levels(const Eigen::Ref<const Eigen::VectorXd>& z, double spacing,
                            double sample_distance) {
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
  std::vector<std::complex<double>> spec;
  Eigen::FFT<double> fft;
  fft.fwd(spec, y);
  // One-sided periodogram: the mean squares of the bins add up to that of the stretch.
  const double scale = 2.0 / (nn * w2), period = nn * spacing;
  for (std::size_t b = 0; b < bands.size(); ++b) {
    if (bands[b].shortest < 2 * sample_distance || bands[b].longest > period / 4) continue;
    const auto k_lo = static_cast<std::size_t>(std::ceil(period / bands[b].longest));
    const auto k_hi = std::min(static_cast<std::size_t>(std::ceil(period / bands[b].shortest)),
                               static_cast<std::size_t>(n / 2));
    double power = 0;
    for (std::size_t k = k_lo; k < k_hi; ++k) power += scale * std::norm(spec[k]);
    out[static_cast<Eigen::Index>(b)] = 10 * std::log10(std::max(power, 1e-300) / 1e-12);
  }
  return out;
}

RoughnessSpectrum roughness_spectrum(const TrackProfile& p, const RoughnessOptions& o) {
  if (!(o.section > 0)) throw UsageError("--section must be positive");
  RoughnessSpectrum s;
  s.bands = roughness_bands();
  const auto nb = static_cast<Eigen::Index>(s.bands.size());
  const Eigen::Index per = std::lround(o.section / p.spacing);
  const double eps = 1e-6 * p.spacing;
  Eigen::VectorXd power_sum = Eigen::VectorXd::Zero(nb), count = Eigen::VectorXd::Zero(nb);
  for (double k = std::ceil((p.start - eps) / o.section);; k += 1) {
    const double a = k * o.section;
    const auto i0 = static_cast<Eigen::Index>(std::lround((a - p.start) / p.spacing));
    if (i0 + per > p.z.size()) break;
    Section sec{a, a + o.section, band_levels(p.z.segment(i0, per), p.spacing, p.sample_distance)};
    for (Eigen::Index b = 0; b < nb; ++b)
      if (std::isfinite(sec.level[b]))
        power_sum[b] += std::pow(10.0, sec.level[b] / 10), ++count[b];
    s.sections.push_back(std::move(sec));
  }
  if (s.sections.empty())
    throw DataError("the profile (" + format_number(p.start) + " to " + format_number(p.end()) +
                    " m) covers no whole section of " + format_number(o.section) + " m");
  s.all = Eigen::VectorXd::Constant(nb, std::nan(""));
  for (Eigen::Index b = 0; b < nb; ++b)
    if (count[b] > 0) s.all[b] = 10 * std::log10(power_sum[b] / count[b]);
  return s;
}

std::string roughness_csv(const RoughnessSpectrum& s) {
  auto fixed = [](double v, int decimals) {
    if (!std::isfinite(v)) return std::string("nan");
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return std::string(buf);
  };
  std::vector<std::string> head = {"wavelength", "limit"};
  for (const auto& sec : s.sections) head.push_back("s" + format_number(sec.start + 0.0));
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
      if (std::isfinite(sec.level[bi])) worst = std::max(worst, sec.level[bi]);
    }
    row.push_back(fixed(s.all[bi], 2));
    row.push_back(fixed(worst - s.bands[b].limit_db, 2));
    out += csv_line(row);
  }
  return out;
}

}  // namespace rtw::condition
