// Rational sample-rate change with a polyphase FIR, equal to scipy.signal.resample_poly.
// The paper (section 3.2) resamples the band-passed ABA from 20 625 Hz to 2 667 Hz
// (up/down = 889/6875).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <vector>

#include "rtw/stage/stage.hpp"

namespace rtw::dsp {

// Largest up or down accepted: the FIR has 20 * max(up, down) + 1 taps (SciPy's default), so
// this bounds the filter to 2 000 001 taps (16 MB) instead of allocating gigabytes.
inline constexpr long kMaxResampleFactor = 100000;

struct Ratio {
  long up = 1, down = 1;
};
// The reduced factor up/down with to_rate / from_rate = up / down (to 1e-12 relative).
// Throws UsageError if the rates are not positive or the factor needs up or down above
// kMaxResampleFactor.
Ratio rational_factor(double from_rate, double to_rate);

// scipy.signal.firwin(numtaps, cutoff, window=('kaiser', beta)): low-pass, cut-off relative to
// Nyquist, scaled to unit gain at DC.
Eigen::VectorXd firwin_kaiser(Eigen::Index numtaps, double cutoff, double beta);

struct ResampleOptions {
  double beta = 5.0;      // Kaiser window parameter
  long half_length = -1;  // taps each side of the centre; -1: SciPy's 10 * max(up, down)
};
// The FIR resample_poly uses (already multiplied by up), 2 * half_length + 1 taps.
Eigen::VectorXd resample_filter(long up, long down, const ResampleOptions& o = {});
// resample_poly's output length: ceil(n * up / down).
Eigen::Index resample_length(Eigen::Index n, long up, long down);

// scipy.signal.resample_poly(x, up, down, window=('kaiser', beta)) of a whole signal (zero
// padding at both ends, as SciPy's default padtype='constant').
Eigen::VectorXd resample_poly(Eigen::Ref<const Eigen::VectorXd> x, long up, long down,
                              const ResampleOptions& o = {});

// Streaming polyphase resampler, several channels, memory independent of the stream length
// (the input history of one filter span plus one block). Equal to resample_poly of the whole
// signal: every output sample is one dot product of a phase of the filter with the input.
// Large batches are split over threads.
class PolyphaseResampler : public stage::Kernel {
 public:
  PolyphaseResampler(long up, long down, int channels, const ResampleOptions& o = {},
                     int threads = 0);
  // Input frames x channels in; the output frames ready so far.
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;  // the rest of the output

 private:
  void append(const Eigen::Ref<const Eigen::MatrixXd>& x);
  void end();
  Eigen::MatrixXd take();
  void compute(Eigen::Index available_end);
  long up_, down_, half_;
  int channels_, threads_;
  std::vector<std::vector<double>> phase_;  // phase_[ph]: taps reversed, paired with x ascending
  std::vector<std::vector<double>> in_;     // input history per channel, from base_
  Eigen::Index base_ = 0;                   // input index of in_[c][0] (negative: zeros)
  Eigen::Index n_in_ = 0, next_out_ = 0, n_out_total_ = -1;
  bool finished_ = false;
  std::vector<std::vector<double>> out_;
};

// The same rate change for a position channel, by linear interpolation instead of the
// anti-alias filter: output sample j (at input index j down / up, the instant of the polyphase
// resampler's output j) is the straight line between the input samples on either side, the last
// samples (past the last input sample) continued along the last step. Positions are not a
// signal to band-limit: the filter's phases have DC gains a few parts in a million apart (as
// resample_poly's), which on a position 6 km along a line is +-20 mm from one output to the
// next; it rings on the staircase of positions stored in f32, and it pads the ends with zeros.
// So filtered positions step backwards. Interpolated ones keep a monotone input monotone, leave a
// straight run exact, and differ from the true path by at most a^2 T^2 / 8 in between
// (acceleration a, input step T: 3e-10 m for 1 m/s^2 at 20 625 Hz). As many output samples as
// PolyphaseResampler gives, resample_length(n, up, down), and the same memory: none beyond
// the last input sample.
class LinearRateResampler : public stage::Kernel {
 public:
  LinearRateResampler(long up, long down, int channels);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  long up_, down_;
  int channels_;
  Eigen::Index n_in_ = 0, next_out_ = 0;
  Eigen::RowVectorXd prev_, prev2_;  // input samples n_in_ - 1 and n_in_ - 2
  bool finished_ = false;
};

// The same rate change for validity companions (NAME_valid, rtw/stage/companions.hpp): output
// sample j is 1 when every input sample within the polyphase filter's half-length of it (input
// indices k with |k up - j down| <= half_length, the samples its dot product takes) is valid
// (exactly 1), 0 otherwise; an output whose span reaches past either end of the input (where
// resample_poly pads zeros: its end transient) is 0 too. The identity (up = down) keeps each
// sample's validity. A validity filtered like a signal would be 0.5 next to an invalid span
// and ring above and below 1. As many output samples as PolyphaseResampler, at the same instants;
// memory: the invalid samples' indices within one filter span plus one block.
class ValidityRateResampler : public stage::Kernel {
 public:
  ValidityRateResampler(long up, long down, int channels, const ResampleOptions& o = {});
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  Eigen::MatrixXd emit(Eigen::Index end);
  long up_, down_, half_;
  int channels_;
  Eigen::Index n_in_ = 0, next_out_ = 0;
  std::vector<std::deque<Eigen::Index>> invalid_;  // per channel, ascending input indices
  bool finished_ = false;
};

}  // namespace rtw::dsp
