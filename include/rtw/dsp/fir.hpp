// Long FIR filters defined by a frequency response: the taps of a sampled response, the odd
// extension that keeps their ends free of transients, and the direct sum that tests the FFT
// route (OverlapSave, dsp/fft.hpp). Used by the spectral integrator (dsp/integrate.hpp) and the
// Wiener filter (wiener/wiener.hpp).
#pragma once

#include <Eigen/Core>

#include "rtw/dsp/fft.hpp"
#include "rtw/stage/stage.hpp"

namespace rtw::dsp {

// The non-causal FIR of a response sampled on the n / 2 + 1 bins k rate / n (n even):
// g[j] = h_t[(j - n/2) mod n], j = 0..n-1, h_t = irfft(h, n) (numpy's irfft: the imaginary
// parts of the DC and Nyquist bins are ignored). Applied with lead n / 2 (below), its response
// at the bins is h.
Eigen::VectorXd centred_taps(const Eigen::VectorXcd& h, int n);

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
  Eigen::MatrixXd head_, tail_;       // the first pad + 1 frames (until started); the last ones
  Eigen::Index inner_out_ = 0, frames_ = 0;
};

// The same sum, directly (the reference for tests; O(n taps)).
Eigen::VectorXd apply_direct(const Eigen::VectorXd& taps, int lead, const Eigen::VectorXd& x);

}  // namespace rtw::dsp
