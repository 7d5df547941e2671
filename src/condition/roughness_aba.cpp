// The spectral route of rtw-roughness(1) --from-aba (rtw/condition/roughness.hpp): the profile's
// band power from the ABA's periodograms over the vehicle-track transfer, with its interval.
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <map>

#include "rtw/condition/roughness.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar/identify.hpp"

namespace rtw::condition {

double AbaTransfer::at(double f) const {
  if (!(f >= 0) || gain2.size() < 2) return 0;
  const double k = f / df;
  const auto i = static_cast<Eigen::Index>(std::floor(k));
  if (i + 1 >= gain2.size())
    return i + 1 == gain2.size() && k == static_cast<double>(i) ? gain2[i] : 0;
  const double t = k - static_cast<double>(i);
  // A bin that carries nothing makes its neighbourhood carry nothing.
  if (gain2[i] <= 0 || gain2[i + 1] <= 0) return 0;
  return (1 - t) * gain2[i] + t * gain2[i + 1];
}

double AbaNoise::at(double f) const {
  if (lowpass <= 0) return density;
  const double r4 = std::pow(f / lowpass, 4);
  return density / ((1 + r4) * (1 + r4));  // |LP|^4 of the zero-phase Butterworth
}

AbaTransfer transfer_from_response(const wiener::Response& r, const AbaNoise& noise) {
  if (r.input_unit != "m" || r.target_unit != "m/s^2")
    throw DataError(
        "the response maps " + r.input + " (" + r.input_unit + ") to " + r.target + " (" +
        r.target_unit +
        "); the spectral route needs a forward response, a profile (m) to an ABA (m/s^2)");
  AbaTransfer t;
  t.df = r.rate / r.welch.segment;
  t.gain2 = Eigen::VectorXd::Zero(r.h.size());
  const double n = static_cast<double>(r.segments);
  for (Eigen::Index k = 1; k < r.h.size(); ++k) {
    const double g2 = r.coherence[k], syy = r.syy[k];
    if (!(g2 > 0) || std::norm(r.h[k]) == 0) continue;
    // The shrinkage w = 1 / (1 + e^2) undone (wiener::Regularisation): |H1|^2 = |h / w|^2.
    const double w = r.regularisation.shrink ? 1 / (1 + (1 - g2) / (2 * n * g2)) : 1.0;
    const double ratio = std::norm(r.h[k] / w) / g2;  // S_yy / S_xx
    const double signal = 1 - noise.at(r.frequency(k)) / syy;
    if (signal > 0) t.gain2[k] = ratio * signal;
  }
  return t;
}

namespace {

// The regularised lower incomplete gamma function P(a, x): its series below a + 1, the
// continued fraction of 1 - P above (modified Lentz), both to 1e-14.
double gamma_p(double a, double x) {
  if (x <= 0) return 0;
  const double log_front = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1) {
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000 && std::abs(term) > 1e-14 * sum; ++n)
      term *= x / (a + n), sum += term;
    return sum * std::exp(log_front);
  }
  constexpr double tiny = 1e-300;
  double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b, d = std::abs(d) < tiny ? tiny : d;
    c = b + an / c, c = std::abs(c) < tiny ? tiny : c;
    d = 1 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1) < 1e-14) break;
  }
  return 1 - std::exp(log_front) * h;
}

}  // namespace

double chi2_quantile(double p, double nu) {
  // P(nu / 2, q / 2) = p by bisection (the CDF is monotone; 200 halvings reach rounding).
  double lo = 0, hi = nu + 40 * std::sqrt(2 * nu) + 100;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (gamma_p(nu / 2, mid / 2) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void FromAbaOptions::validate() const {
  if (!(window > 0)) throw UsageError("--window must be positive");
  if (!(confidence > 0 && confidence < 1)) throw UsageError("--confidence must be in (0, 1)");
  if (!(noise.density >= 0)) throw UsageError("--noise-density must not be negative");
  if (!(noise.lowpass >= 0)) throw UsageError("--lowpass must not be negative");
  if (!(max_speed_change > 0)) throw UsageError("the speed change must be positive");
}

namespace {

// Per band, the sums of one section over its windows.
struct BandSums {
  double total = 0, noise = 0;  // sum over windows of sum_f I / G df, S_n / G df
  double bins = 0;
  int windows = 0;
};

// The Hann window's variance factors: neighbouring bins of one periodogram correlate by
// (2/3)^2 and (1/6)^2 in power, windows overlapping by half by (1/3)^2.
constexpr double kBinFactor = 1 + 2 * (4.0 / 9) + 2 * (1.0 / 36);
constexpr double kOverlapCorrelation = 1.0 / 9;

// Adds one window (frames [i0, i1)) to the section's sums, band by band.
void add_window(const Eigen::VectorXd& aba, Eigen::Index i0, Eigen::Index i1, double rate,
                double speed, double window, const std::vector<Band>& bands,
                const AbaTransfer& transfer, const AbaNoise& noise, std::vector<BandSums>& sums) {
  const Eigen::VectorXd I = qcar::periodogram(aba.segment(i0, i1 - i0), rate);
  const double df = rate / static_cast<double>(i1 - i0);
  for (std::size_t b = 0; b < bands.size(); ++b) {
    if (bands[b].longest > window / 4) continue;
    double total = 0, nn = 0, bins = 0;
    bool carried = true;
    for (Eigen::Index k = 1; k < I.size(); ++k) {
      const double f = static_cast<double>(k) * df, wavelength = speed / f;
      if (wavelength > bands[b].longest) continue;
      if (wavelength <= bands[b].shortest) break;
      const double g = transfer.at(f);
      if (!(g > 0)) {
        carried = false;
        break;
      }
      total += I[k] / g * df, nn += noise.at(f) / g * df, bins += 1;
    }
    if (!carried || bins == 0) continue;
    sums[b].total += total, sums[b].noise += nn, sums[b].bins += bins, ++sums[b].windows;
  }
}

// The level and interval of one band of a section from its sums.
void band_estimate(const BandSums& s, double confidence, double& level, double& lo, double& hi) {
  level = lo = hi = std::nan("");
  if (s.windows == 0) return;
  const double w = s.windows, total = s.total / w, noise = s.noise / w;
  const double overlap = 1 + 2 * kOverlapCorrelation * (w - 1) / w;
  const double nu = 2 * s.bins / (kBinFactor * overlap);
  const double alpha = 1 - confidence;
  const double q_lo = chi2_quantile(alpha / 2, nu), q_hi = chi2_quantile(1 - alpha / 2, nu);
  const double mean_lo = total * nu / q_hi, mean_hi = total * nu / q_lo;
  auto db = [](double p) { return 10 * std::log10(p / 1e-12); };
  if (mean_lo - noise > 0 && total - noise > 0) {
    level = db(total - noise), lo = db(mean_lo - noise), hi = db(mean_hi - noise);
    return;
  }
  // An upper bound: at least the excess the noise alone could show at this confidence.
  hi = db(std::max(mean_hi - noise, noise * (nu / q_lo - 1)));
}

}  // namespace

RoughnessSpectrum roughness_from_aba(const Signal& s, const std::string& aba_channel,
                                     const AbaTransfer& transfer, const TrackOptions& track,
                                     const RoughnessOptions& o, const FromAbaOptions& opt) {
  o.validate();
  track.validate();
  opt.validate();
  const Header& h = s.header;
  if (h.domain() != Domain::time)
    throw DataError("--from-aba needs a time-domain stream (the ABA with its position and speed)");
  const int c = h.channel_index(aba_channel);
  if (h.units()[static_cast<std::size_t>(c)] != "m/s^2")
    throw DataError("channel '" + aba_channel + "' is in " +
                    h.units()[static_cast<std::size_t>(c)] +
                    ", not m/s^2: --from-aba reads an ABA");
  if (!h.find_channel(track.speed))
    throw DataError("no speed channel '" + track.speed +
                    "': --from-aba needs the speed of every window");
  const Eigen::VectorXd x = track_position(s, track.position);
  const Eigen::VectorXd v = s.frames.col(h.channel_index(track.speed)).cwiseAbs();
  const Eigen::VectorXd aba = s.frames.col(c);
  const double rate = h.rate();
  const Eigen::Index n = x.size();
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
  for (Eigen::Index i = 0; i < n; ++i)
    if (v[i] >= track.min_speed && std::isfinite(x[i]))
      lowest = std::min(lowest, x[i]), highest = std::max(highest, x[i]);
  if (!(highest > lowest)) throw DataError("no frame moves at or above the minimum speed");

  RoughnessSpectrum out;
  out.bands = roughness_bands();
  const auto nb = static_cast<Eigen::Index>(out.bands.size());
  // The windows on one grid along the track, [j step, j step + window), step half a window: one
  // pass over the frames finds each window's run of frames (each frame is in two windows).
  const double step = opt.window / 2;
  struct Run {
    Eigen::Index i0 = -1, i1 = -1;
    bool contiguous = true;
  };
  std::map<long long, Run> runs;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(x[i])) continue;
    const auto j = static_cast<long long>(std::floor(x[i] / step));
    for (long long w = j - 1; w <= j; ++w) {
      Run& r = runs[w];
      if (r.i0 < 0)
        r.i0 = i;
      else if (i != r.i1)
        r.contiguous = false;
      r.i1 = i + 1;
    }
  }
  Eigen::VectorXd power_sum = Eigen::VectorXd::Zero(nb), count = Eigen::VectorXd::Zero(nb);
  for (double k = std::ceil(lowest / o.section - 1e-9); (k + 1) * o.section <= highest + 1e-9;
       k += 1) {
    const double a = k * o.section;
    std::vector<BandSums> sums(out.bands.size());
    int used = 0;
    const auto j0 = static_cast<long long>(std::ceil(a / step - 1e-9));
    for (long long j = j0; static_cast<double>(j) * step + opt.window <= a + o.section + 1e-9;
         ++j) {
      // The window's frames: one contiguous run, moving, of steady speed, finite.
      const auto it = runs.find(j);
      if (it == runs.end() || !it->second.contiguous) continue;
      const Eigen::Index i0 = it->second.i0, i1 = it->second.i1;
      if (i1 - i0 < 16) continue;
      const Eigen::VectorXd vw = v.segment(i0, i1 - i0);
      const double mean = vw.mean();
      if (mean < track.min_speed || vw.maxCoeff() - vw.minCoeff() > opt.max_speed_change * mean ||
          !aba.segment(i0, i1 - i0).allFinite())
        continue;
      add_window(aba, i0, i1, rate, mean, opt.window, out.bands, transfer, opt.noise, sums);
      ++used;
    }
    if (used == 0) {
      ++out.left_out;
      continue;
    }
    Section sec{a, a + o.section, Eigen::VectorXd(nb), Eigen::VectorXd(nb), Eigen::VectorXd(nb)};
    for (Eigen::Index b = 0; b < nb; ++b) {
      band_estimate(sums[static_cast<std::size_t>(b)], opt.confidence, sec.level[b], sec.lo[b],
                    sec.hi[b]);
      if (std::isfinite(sec.level[b]))
        power_sum[b] += std::pow(10.0, sec.level[b] / 10), ++count[b];
    }
    out.sections.push_back(std::move(sec));
  }
  if (out.sections.empty()) {
    if (out.left_out > 0)
      throw DataError("no whole section of " + format_number(o.section) +
                      " m has a window of steady speed: no spectrum");
    throw DataError("the journey (" + format_number(lowest) + " to " + format_number(highest) +
                    " m) covers no whole section of " + format_number(o.section) + " m");
  }
  out.all = Eigen::VectorXd::Constant(nb, std::nan(""));
  for (Eigen::Index b = 0; b < nb; ++b)
    if (count[b] > 0) out.all[b] = 10 * std::log10(power_sum[b] / count[b]);
  return out;
}

}  // namespace rtw::condition
