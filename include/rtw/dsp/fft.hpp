// The FFT of librtw: real and complex transforms, the next efficient length, correlation and
// convolution, overlap-save for long FIR filters, and OpenCV's DFT for the callers whose results
// are pinned to its bits. Two backends, one module, so a change of backend is an edit here:
// - Eigen's FFT (KISS FFT underneath): fast_size, rfft/irfft, fft/ifft, correlate, convolve.
//   The default synthetic data set is drawn with it (OpenCV's DFT changes its bytes). Plans
//   (twiddle tables) are cached per thread and length for the thread's life, so repeated
//   lengths cost no set-up and threads share nothing.
// - OpenCV's DFT: the `cv_` functions and OverlapSave. The alignment, the Wiener filter, the
//   CNN's linear paths and the FIR taps use it because the study's tables depend on its exact
//   bits (Eigen's transform changed them in the last digit).
#pragma once

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "rtw/stage/stage.hpp"

namespace rtw::dsp {

// The smallest length >= n of the form 2^a 3^b 5^c with a >= 2: the radices KISS FFT has
// butterflies for, and a multiple of 4, which its real transforms need to run at half the cost
// of a complex one. 4 for n <= 4.
Eigen::Index fast_size(Eigen::Index n);

// The one-sided spectrum X[k] = sum_j x[j] e^{-2 pi i j k / n}, k = 0..n/2, of x zero-padded to
// n samples (n < 0: x.size(); x.size() > n is an error). numpy.fft.rfft(x, n).
Eigen::VectorXcd rfft(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Index n = -1);
Eigen::VectorXcf rfft(const Eigen::Ref<const Eigen::VectorXf>& x, Eigen::Index n = -1);

// The real signal of n samples whose one-sided spectrum is X (X.size() = n / 2 + 1), scaled by
// 1 / n; the imaginary parts of the DC bin and (n even) the Nyquist bin are ignored.
// numpy.fft.irfft(X, n).
Eigen::VectorXd irfft(const Eigen::Ref<const Eigen::VectorXcd>& X, Eigen::Index n);
Eigen::VectorXf irfft(const Eigen::Ref<const Eigen::VectorXcf>& X, Eigen::Index n);

// The complex DFT and its inverse (scaled by 1 / n), for callers that hold a whole spectrum.
Eigen::VectorXcd fft(const Eigen::Ref<const Eigen::VectorXcd>& x);
Eigen::VectorXcd ifft(const Eigen::Ref<const Eigen::VectorXcd>& X);

// c[k - lo] = sum_n a[n + k] b[n] for the lags k = lo..hi, a and b zero outside their samples
// (numpy.correlate(a, b, "full") restricted to those lags), by one FFT of a length at which no
// lag wraps around.
Eigen::VectorXd correlate(const Eigen::Ref<const Eigen::VectorXd>& a,
                          const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Index lo,
                          Eigen::Index hi);

// The full linear convolution y[n] = sum_j g[j] x[n - j], n = 0..x.size() + g.size() - 2
// (numpy.convolve(x, g, "full")), by FFT.
Eigen::VectorXd convolve(const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& g);

// OpenCV's DFT, exactly as cv::dft computes it (see the top of this file for why). A "packed"
// spectrum is OpenCV's CCS layout of a real signal's DFT in n reals: Re X0, then Re Xk, Im Xk for
// k = 1..(n-1)/2, then Re X(n/2) if n is even.

// cv::getOptimalDFTSize(n): the smallest length >= n that OpenCV's DFT transforms fast.
int cv_fast_size(int n);

// The packed spectrum of x zero-padded to n samples (x.size() > n is an error).
Eigen::VectorXd cv_packed_rfft(const Eigen::Ref<const Eigen::VectorXd>& x, int n);
Eigen::VectorXf cv_packed_rfft(const Eigen::Ref<const Eigen::VectorXf>& x, int n);

// The real signal of X.size() samples whose packed spectrum is X, scaled by 1 / n.
Eigen::VectorXd cv_packed_irfft(const Eigen::Ref<const Eigen::VectorXd>& X);
Eigen::VectorXf cv_packed_irfft(const Eigen::Ref<const Eigen::VectorXf>& X);

// The bin-wise product A B (conj_b: A conj(B)) of two packed spectra (cv::mulSpectrums).
Eigen::VectorXd cv_packed_multiply(const Eigen::Ref<const Eigen::VectorXd>& A,
                                   const Eigen::Ref<const Eigen::VectorXd>& B, bool conj_b = false);
Eigen::VectorXf cv_packed_multiply(const Eigen::Ref<const Eigen::VectorXf>& A,
                                   const Eigen::Ref<const Eigen::VectorXf>& B, bool conj_b = false);

// All n bins of the DFT of x zero-padded to n samples (cv::DFT_COMPLEX_OUTPUT).
Eigen::VectorXcd cv_fft(const Eigen::Ref<const Eigen::VectorXd>& x, int n);

// The bin-wise product A B (conj_b: A conj(B)) of two whole spectra (cv::mulSpectrums).
Eigen::VectorXcd cv_multiply(const Eigen::Ref<const Eigen::VectorXcd>& A,
                             const Eigen::Ref<const Eigen::VectorXcd>& B, bool conj_b = false);

// The real signal whose whole (Hermitian) spectrum is X, scaled by 1 / X.size()
// (cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT on a complex row).
Eigen::VectorXd cv_ifft_real(const Eigen::Ref<const Eigen::VectorXcd>& X);

// y[n] = sum_j g[j] x[n + lead - j] on several channels, x zero outside the signal, by FFT
// overlap-save with blocks of about eight FIR lengths: memory is bounded by the block whatever
// the stream's length, and the output has as many frames as the input. By OpenCV's DFT.
class OverlapSave : public stage::Kernel {
 public:
  OverlapSave(const Eigen::VectorXd& taps, int lead, int channels);
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  Eigen::MatrixXd drain(bool final);
  int taps_, lead_, fft_, step_;
  Eigen::VectorXd spectrum_;  // the taps' DFT in OpenCV's packed (CCS) layout
  Eigen::MatrixXd buffer_;    // the last taps_ - 1 inputs (history), then the pending ones
  Eigen::Index in_ = 0, out_ = 0, skip_ = 0;
};

}  // namespace rtw::dsp
