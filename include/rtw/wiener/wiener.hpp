// A data-driven linear twin: the Wiener filter H(f) = S_xy(f) / S_xx(f) between an input channel
// x and a target channel y, estimated from Welch cross-spectra of training streams, and applied
// to a stream by FFT overlap-save. It is the strongest simple baseline for either direction of
// the paper's problem (ABA -> profile, profile -> ABA): the best linear time-invariant estimator
// at the spectral resolution of the fit. The response file is rtw-wiener(5).
#pragma once

#include <Eigen/Core>
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "rtw/stream/stream.hpp"

namespace rtw::wiener {

// Welch's method as scipy.signal.csd / welch with window="hann" (periodic), nperseg = segment,
// noverlap = overlap, detrend="constant", scaling="density", one-sided, average="mean".
struct WelchOptions {
  int segment = 0;  // samples per segment (even, >= 8)
  int overlap = 0;  // samples shared by consecutive segments (0 <= overlap < segment)
};

// The auto- and cross-spectral densities of (x, y), averaged over every segment of every pair
// added (a segment-weighted mean over pairs of different lengths, like one long Welch average).
class CrossSpectra {
 public:
  explicit CrossSpectra(WelchOptions o, double rate);
  // Adds the segments of one pair of equally long signals (DataError if shorter than a segment).
  void add(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y);
  // The same, block by block: push the pair's samples as they come, then end_signal(). The
  // spectra are add()'s bit for bit; memory is one segment and a block, whatever the length.
  void push(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y);
  void end_signal();
  // Ends the pair like end_signal(), but a pair shorter than one segment adds nothing and is
  // handed back (its samples, which were all still pending) instead of the DataError.
  struct Pair {
    Eigen::VectorXd x, y;
  };
  std::optional<Pair> end_signal_keep_short();
  // Adds a pair shorter than one segment (at least kMinShortFraction of it; DataError if not
  // or if it is not shorter) as one segment: the mean removed, the periodic Hann window of its
  // own length m, zero-padded to the segment. Its periodograms are normalised by its own
  // window's power (sum of w_m^2, not the segment's): the densities are then unbiased in level
  // for a spectrum smooth over rate / m (the padded segment's resolution); a pair's weight in
  // the mean is its window's power, so a short pair counts about m / segment of a full one.
  void add_short(const Eigen::Ref<const Eigen::VectorXd>& x,
                 const Eigen::Ref<const Eigen::VectorXd>& y);
  static constexpr double kMinShortFraction = 0.5;
  long short_segments() const { return short_segments_; }
  int bins() const { return o_.segment / 2 + 1; }
  long segments() const { return segments_; }
  double rate() const { return rate_; }
  const WelchOptions& options() const { return o_; }
  // The means (units^2/Hz; S_xy = E[conj(X) Y], scipy's csd(x, y)). Throw if nothing was added.
  Eigen::VectorXd sxx() const;
  Eigen::VectorXd syy() const;
  Eigen::VectorXcd sxy() const;

 private:
  WelchOptions o_;
  double rate_;
  Eigen::VectorXd window_, sxx_, syy_;
  Eigen::VectorXcd sxy_;
  long segments_ = 0;
  void add_segment(const double* x, const double* y);
  void accumulate(const Eigen::VectorXd& a, const Eigen::VectorXd& b);
  long short_segments_ = 0;
  double short_power_ = 0;  // sum of the short pairs' sum of w_m^2
  // The density scale of every bin: 1 / (rate x the summed window power), doubled off DC and
  // Nyquist.
  Eigen::VectorXd density_scale() const;
  // The samples of the current pair not yet past every segment that needs them.
  std::vector<double> pending_x_, pending_y_;
  Eigen::Index length_ = 0;  // samples of the current pair so far
};

// How the response is regularised where the coherence is low.
struct Regularisation {
  // Each bin is shrunk by w = 1 / (1 + e^2), e^2 = (1 - g2) / (2 n g2) the normalised random
  // error (variance over |H|^2) of an H estimated from n averages at coherence g2 (Bendat and
  // Piersol, Random Data, ch. 9): the minimum-mean-square weight of a noisy estimate. With
  // shrink false, w = 1.
  bool shrink = true;
  // Bins whose coherence is below this are set to zero (0: none).
  double min_coherence = 0;
};

// A fitted response: what it maps, how it was estimated, and per bin k (frequency k rate /
// segment) the response h[k], the coherence g2[k] and the target's density syy[k].
struct Response {
  Domain domain = Domain::time;
  double rate = 0;
  WelchOptions welch;
  long segments = 0;
  Regularisation regularisation;
  std::string input, input_unit, target, target_unit;
  std::vector<std::string> history;
  Eigen::VectorXcd h;
  Eigen::VectorXd coherence, syy;
  // sqrt(sum_k syy[k] (1 - g2[k]) df): the RMS error of the best linear estimator of the target
  // from the input at this resolution on the fitted data (the coherence bound), in target units.
  double coherence_bound() const;
  // sqrt(sum_k syy[k] df): the target's RMS (without its mean) at this resolution.
  double target_rms() const;
  double frequency(Eigen::Index k) const { return static_cast<double>(k) * rate / welch.segment; }
};

// H = S_xy / S_xx, regularised (0 where S_xx is 0: the DC bin of detrended segments).
Response fit(const CrossSpectra& s, const Regularisation& r = {});

// The response file, rtw-wiener(5): a text header of `key: value` lines, an empty line, then one
// line per bin. write gives the text; read parses it (DataError naming `source`).
std::string serialize(const Response& r);
Response parse_response(const std::string& text, const std::string& source);
Response read_response(const std::string& path);

// The filter of a response: dsp::centred_taps(h, segment) times the periodic Hann window of
// the segment (its peak on the centre tap), applied with lead segment / 2 by dsp::OverlapSave
// (dsp/fir.hpp).
Eigen::VectorXd centred_taps(const Response& r);

}  // namespace rtw::wiener
