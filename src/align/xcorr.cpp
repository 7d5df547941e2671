// Normalised cross-correlation by OpenCV's DFT (dsp/fft.hpp: the study's numbers depend on its
// bits) and the sub-sample shift between signals (rtw/align/xcorr.hpp).
#include <cmath>
#include <limits>
#include <stdexcept>

#include "rtw/align/xcorr.hpp"
#include "rtw/dsp/fft.hpp"
#include "rtw/error.hpp"

namespace rtw::align {
namespace {

Eigen::VectorXcd padded_spectrum(const Eigen::VectorXd& x, int size) {
  const double mean = x.mean();
  return dsp::cv_fft((x.array() - mean).matrix(), size);
}

double centred_norm(const Eigen::VectorXd& x) {
  return (x.array() - x.mean()).matrix().norm();
}

// Index range [lo, hi] of the lobe around the peak: as far as c keeps falling on each side.
std::pair<Eigen::Index, Eigen::Index> main_lobe(const Eigen::VectorXd& c, Eigen::Index peak) {
  Eigen::Index lo = peak, hi = peak;
  while (lo > 0 && c[lo - 1] <= c[lo]) --lo;
  while (hi + 1 < c.size() && c[hi + 1] <= c[hi]) ++hi;
  return {lo, hi};
}

}  // namespace

Eigen::VectorXd cross_correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int max_lag) {
  if (a.size() < 2 || b.size() < 2)
    throw DataError("cross-correlation needs two signals of 2+ samples");
  const int size = dsp::cv_fast_size(static_cast<int>(a.size() + b.size()) + 2 * max_lag);
  const Eigen::VectorXd r = dsp::cv_ifft_real(
      dsp::cv_multiply(padded_spectrum(a, size), padded_spectrum(b, size), /*conj_b=*/true));
  const double norm = centred_norm(a) * centred_norm(b);
  if (!(norm > 0)) throw DataError("cannot correlate a flat signal");
  Eigen::VectorXd c(2 * max_lag + 1);
  for (int k = -max_lag; k <= max_lag; ++k) c[k + max_lag] = r[(k + size) % size] / norm;
  return c;
}

Eigen::VectorXd local_correlation(const Eigen::Ref<const Eigen::VectorXd>& a,
                                  const Eigen::Ref<const Eigen::VectorXd>& b, int max_lag) {
  const Eigen::Index n = b.size(), lags = 2 * static_cast<Eigen::Index>(max_lag) + 1;
  if (n < 2 || a.size() != n + lags - 1)
    throw std::invalid_argument("local_correlation: a needs b.size() + 2 max_lag samples");
  const int size = dsp::cv_fast_size(static_cast<int>(a.size() + n));
  // Packed real spectra: half the work of complex ones.
  const Eigen::VectorXd r = dsp::cv_packed_irfft(dsp::cv_packed_multiply(
      dsp::cv_packed_rfft(a, size), dsp::cv_packed_rfft(b, size), /*conj_b=*/true));
  // The energy of a under each lag from a running sum of squares.
  Eigen::VectorXd cumulative(a.size() + 1);
  cumulative[0] = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) cumulative[i + 1] = cumulative[i] + a[i] * a[i];
  const double nb = b.norm();
  Eigen::VectorXd c(lags);
  for (Eigen::Index k = 0; k < lags; ++k) {
    const double na = std::sqrt(std::max(0.0, cumulative[k + n] - cumulative[k]));
    c[k] = na > 0 && nb > 0 ? r[k] / (na * nb) : 0.0;
  }
  return c;
}

Shift estimate_shift(const std::vector<Eigen::VectorXd>& signals,
                     const std::vector<Eigen::VectorXd>& references, int max_lag) {
  if (signals.empty() || signals.size() != references.size())
    throw std::invalid_argument("estimate_shift: pairs of signal and reference expected");
  Eigen::VectorXd c = Eigen::VectorXd::Zero(2 * max_lag + 1);
  for (std::size_t i = 0; i < signals.size(); ++i)
    c += cross_correlation(signals[i], references[i], max_lag);
  c /= static_cast<double>(signals.size());

  return find_peak(c, max_lag);
}

Shift find_peak(const Eigen::VectorXd& c, int max_lag) {
  Shift s;
  Eigen::Index peak = 0;
  c.maxCoeff(&peak);
  s.at_limit = peak == 0 || peak == c.size() - 1;
  double delta = 0, vertex = c[peak];
  if (!s.at_limit) {
    const double l = c[peak - 1], m = c[peak], r = c[peak + 1];
    const double curvature = l - 2 * m + r;
    if (curvature < 0) {
      delta = 0.5 * (l - r) / curvature;
      vertex = m - 0.25 * (l - r) * delta;
    }
  }
  s.lag = static_cast<double>(peak - max_lag) + delta;
  s.peak = vertex;
  auto [lo, hi] = main_lobe(c, peak);
  s.next_peak = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < c.size(); ++k) {
    if (k >= lo && k <= hi) continue;
    const bool local_max = (k == 0 || c[k] >= c[k - 1]) && (k + 1 == c.size() || c[k] >= c[k + 1]);
    if (local_max) s.next_peak = std::max(s.next_peak, c[k]);
  }
  s.confidence = s.next_peak > 0 ? s.peak / s.next_peak : std::numeric_limits<double>::infinity();
  return s;
}

}  // namespace rtw::align
