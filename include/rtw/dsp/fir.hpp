// Long FIR filters defined by a frequency response: the taps of a sampled response and their
// application by FFT overlap-save in bounded memory (OpenCV's DFT). Used by the spectral
// integrator (dsp/integrate.hpp) and the Wiener filter (wiener/wiener.hpp).
#pragma once

#include <Eigen/Core>

#include "rtw/stage/stage.hpp"

namespace rtw::dsp {

// The non-causal FIR of a response sampled on the n / 2 + 1 bins k rate / n (n even):
// g[j] = h_t[(j - n/2) mod n], j = 0..n-1, h_t = irfft(h, n) (numpy's irfft: the imaginary
// parts of the DC and Nyquist bins are ignored). Applied with lead n / 2 (below), its response
// at the bins is h.
Eigen::VectorXd centred_taps(const Eigen::VectorXcd& h, int n);

// y[n] = sum_j g[j] x[n + lead - j] on several channels, x zero outside the signal, by FFT
// overlap-save with blocks of about eight FIR lengths: memory is bounded by the block whatever
// the stream's length, and the output has as many frames as the input.
class OverlapSave : public stage::Kernel {
 public:
  OverlapSave(const Eigen::VectorXd& taps, int lead, int channels);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  Eigen::MatrixXd drain(bool final);
  int taps_, lead_, fft_, step_;
  std::vector<double> spectrum_;  // the taps' DFT in OpenCV's packed (CCS) layout
  Eigen::MatrixXd buffer_;        // the last taps_ - 1 inputs (history), then the pending ones
  Eigen::Index in_ = 0, out_ = 0, skip_ = 0;
};

// A kernel run on the signal extended at both ends by odd reflection about its end samples,
// 2 x[0] - x[pad..1] before and 2 x[n-1] - x[n-2..n-1-pad] after (scipy.signal.filtfilt's
// padtype "odd", pad shortened to n - 1 on a short signal), the extension's outputs dropped.
// A long FIR (a Wiener response that grows as w^2) otherwise answers the step from zero to the
// first sample with a transient as large as the signal. The inner kernel must give one output
// per input frame in order (OverlapSave does). Memory: pad + 1 frames besides the inner's.
class OddExtension : public stage::Kernel {
 public:
  OddExtension(std::unique_ptr<stage::Kernel> inner, Eigen::Index pad);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  Eigen::MatrixXd start(const Eigen::MatrixXd& head, Eigen::Index pad);
  Eigen::MatrixXd keep(Eigen::MatrixXd y);
  std::unique_ptr<stage::Kernel> inner_;
  Eigen::Index pad_, lead_pad_ = -1;  // lead_pad_: the pad used before (-1: not started)
  Eigen::MatrixXd head_, tail_;        // the first pad + 1 frames (until started); the last ones
  Eigen::Index inner_out_ = 0, frames_ = 0;
};

// The same sum, directly (the reference for tests; O(n taps)).
Eigen::VectorXd apply_direct(const Eigen::VectorXd& taps, int lead, const Eigen::VectorXd& x);

}  // namespace rtw::dsp
