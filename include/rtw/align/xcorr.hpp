// Cross-correlation of signals on one grid and the shift between them to a fraction of a sample
// (paper, section 3.2); the building block of rtw::align::align (align/align.hpp).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rtw::align {

// Normalised cross-correlation c(k) = sum_n a[n + k] b[n] / (|a| |b|) for lags
// k = -max_lag..max_lag (element k + max_lag), computed with OpenCV's DFT. The means are
// removed first, so c lies in [-1, 1].
Eigen::VectorXd cross_correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int max_lag);

struct Shift {
  double lag = 0;         // samples, sub-sample refined: a[n] ~ b[n - lag]
  double peak = 0;        // normalised correlation at the peak (parabola vertex)
  double next_peak = 0;   // highest correlation outside the main lobe of the peak
  double confidence = 0;  // peak / next_peak (infinite when nothing else correlates)
  bool at_limit = false;  // the peak lies on the edge of the searched lags
};

// Confidence below which a shift is flagged as doubtful.
inline constexpr double kLowConfidence = 1.5;

// The shift between signal and reference pairs that share one grid (for example the double
// integrated ABA of both rails against the trolley profile of both rails): the correlations of
// all pairs are averaged, so one vehicle-position error is estimated from all of them, and the
// peak is refined by a parabola through the three samples around it.
Shift estimate_shift(const std::vector<Eigen::VectorXd>& signals,
                     const std::vector<Eigen::VectorXd>& references, int max_lag);

// Windowed normalised cross-correlation: for lags k = -max_lag..max_lag (element k + max_lag),
// c(k) = sum_n b[n] a[n + max_lag + k] / (|b| |a[k + max_lag .. k + max_lag + len(b))|), so each
// lag is normalised by the reference samples it covers (a has b.size() + 2 max_lag samples).
// Used on band-passed signals, whose means are zero: no mean is removed. Computed with one DFT.
Eigen::VectorXd local_correlation(const Eigen::Ref<const Eigen::VectorXd>& a,
                                  const Eigen::Ref<const Eigen::VectorXd>& b, int max_lag);

// The peak of a correlation curve over lags -max_lag..max_lag (c.size() = 2 max_lag + 1), refined
// by a parabola through the three samples around it, with its distinctness (next_peak,
// confidence) as in estimate_shift.
Shift find_peak(const Eigen::VectorXd& c, int max_lag);

}  // namespace rtw::align
