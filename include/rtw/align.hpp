// Alignment of a reference rail profile to the vehicle's data by cross-correlation (paper,
// section 3.2): both signals on the same distance grid, the shift between them estimated to a
// fraction of a sample.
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

}  // namespace rtw::align

#include <string>

#include "rtw/stream.hpp"

namespace rtw::align {

struct AlignOptions {
  std::vector<std::string> channels;      // ABA channels; default aba_left/aba_right or the first
  std::vector<std::string> ref_channels;  // reference channel of each; default by matching side
  std::vector<std::string> out_names;     // names of the added channels; default ref_channels
  std::string position = "position";
  double max_shift = 5;                             // m
  double wavelength_min = 0.1, wavelength_max = 3;  // correlation band (m)
  double band_lo = 1, band_hi = 1000;               // time-domain band-pass of the result (Hz)
  int order = 2;                                    // Butterworth order of both filters
  bool per_channel = false;                         // one shift per channel pair
};

struct PairReport {
  std::string channel, ref_channel, out_name;
  double shift_m = 0;
  Shift shift;
};

struct AlignReport {
  std::vector<PairReport> pairs;
  double shift_m = 0;  // the common shift (or the first pair's with per_channel)
  double overlap_start = 0, overlap_end = 0;  // positions (m) of the kept span
  double time_start = 0, time_end = 0;        // times (s) of the kept span
  bool low_confidence = false;
  std::string json() const;
};

// Aligns the reference (space domain) to the ABA stream (time domain) by the steps of the
// paper's section 3.2 (see rtw-align(1)) and returns the ABA stream, trimmed to where both
// exist, with the aligned, band-passed reference channels added. Throws DataError.
Signal align(const Signal& aba, const std::string& aba_source, const Signal& reference,
             const std::string& reference_source, const AlignOptions& options, AlignReport& report);

}  // namespace rtw::align
