// The FFT of librtw (rtw/dsp/fft.hpp): Eigen's FFT, and OpenCV's DFT for the `cv_` functions
// and OverlapSave. With Eigen's transform at every call site on the demo's path four cells of
// the README's demo tables changed in the last digit, so those sites keep OpenCV's exact bits.
#include "rtw/dsp/fft.hpp"

#include <algorithm>
#include <cstring>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <type_traits>
#include <unsupported/Eigen/FFT>

namespace rtw::dsp {
namespace {

// One transform object per thread and scalar: it caches the plans of every length it has seen
// and holds scratch buffers, so it must not be shared between threads.
template <typename S>
Eigen::FFT<S>& engine() {
  thread_local Eigen::FFT<S> f(typename Eigen::FFT<S>::impl_type(), Eigen::FFT<S>::HalfSpectrum);
  return f;
}

template <typename S>
Eigen::Matrix<std::complex<S>, Eigen::Dynamic, 1> forward_real(
    const Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>>& x, Eigen::Index n) {
  if (n < 0) n = x.size();
  if (n < 1 || x.size() > n) throw std::invalid_argument("rfft: 1 <= x.size() <= n expected");
  thread_local std::vector<S> padded;
  padded.assign(static_cast<std::size_t>(n), S(0));
  std::copy(x.data(), x.data() + x.size(), padded.begin());
  Eigen::Matrix<std::complex<S>, Eigen::Dynamic, 1> X(n / 2 + 1);
  if (n == 1)
    X[0] = padded[0];  // KISS FFT has no plan of one point
  else
    engine<S>().fwd(X.data(), padded.data(), n);
  return X;
}

template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, 1> inverse_real(
    const Eigen::Ref<const Eigen::Matrix<std::complex<S>, Eigen::Dynamic, 1>>& X, Eigen::Index n) {
  if (n < 1 || X.size() != n / 2 + 1) throw std::invalid_argument("irfft: n / 2 + 1 bins expected");
  Eigen::Matrix<S, Eigen::Dynamic, 1> x(n);
  if (n == 1)
    x[0] = X[0].real();
  else
    engine<S>().inv(x.data(), X.data(), n);
  return x;
}

}  // namespace

Eigen::Index fast_size(Eigen::Index n) {
  for (Eigen::Index m = std::max<Eigen::Index>(n, 4);; ++m) {
    if (m % 4) continue;
    Eigen::Index r = m / 4;
    for (const Eigen::Index p : {2, 3, 5})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

Eigen::VectorXcd rfft(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Index n) {
  return forward_real<double>(x, n);
}
Eigen::VectorXcf rfft(const Eigen::Ref<const Eigen::VectorXf>& x, Eigen::Index n) {
  return forward_real<float>(x, n);
}
Eigen::VectorXd irfft(const Eigen::Ref<const Eigen::VectorXcd>& X, Eigen::Index n) {
  return inverse_real<double>(X, n);
}
Eigen::VectorXf irfft(const Eigen::Ref<const Eigen::VectorXcf>& X, Eigen::Index n) {
  return inverse_real<float>(X, n);
}

Eigen::VectorXcd fft(const Eigen::Ref<const Eigen::VectorXcd>& x) {
  if (x.size() < 2) return x;  // the DFT of one point is itself; KISS FFT has no such plan
  Eigen::VectorXcd X(x.size());
  engine<double>().fwd(X.data(), x.data(), x.size());
  return X;
}

Eigen::VectorXcd ifft(const Eigen::Ref<const Eigen::VectorXcd>& X) {
  if (X.size() < 2) return X;
  Eigen::VectorXcd x(X.size());
  engine<double>().inv(x.data(), X.data(), X.size());
  return x;
}

Eigen::VectorXd correlate(const Eigen::Ref<const Eigen::VectorXd>& a,
                          const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Index lo,
                          Eigen::Index hi) {
  const Eigen::Index na = a.size(), nb = b.size();
  if (na < 1 || nb < 1 || hi < lo) throw std::invalid_argument("correlate: two signals, lo <= hi");
  // The circular correlation at length N holds lag k at k mod N; the lags that are not zero,
  // -(nb - 1)..na - 1, must not fold onto lo..hi.
  const Eigen::Index N = fast_size(std::max({na + nb - 1, hi + nb, na - lo}));
  const Eigen::VectorXcd A = rfft(a, N), B = rfft(b, N);
  const Eigen::VectorXd r = irfft(A.cwiseProduct(B.conjugate()), N);
  Eigen::VectorXd c(hi - lo + 1);
  for (Eigen::Index k = lo; k <= hi; ++k) c[k - lo] = r[((k % N) + N) % N];
  return c;
}

Eigen::VectorXd convolve(const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& g) {
  if (x.size() < 1 || g.size() < 1) throw std::invalid_argument("convolve: two signals");
  const Eigen::Index m = x.size() + g.size() - 1, N = fast_size(m);
  return irfft(rfft(x, N).cwiseProduct(rfft(g, N)), N).head(m);
}

// The OpenCV functions: each builds the rows the call sites built before (zero-padded rows of
// cv::Mat, cv::dft with the same flags) so the bits are OpenCV's, then copies the result out.
namespace {

template <typename S>
constexpr int cv_type() {
  return std::is_same_v<S, float> ? CV_32F : CV_64F;
}

template <typename S>
using CvVec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

template <typename S>
CvVec<S> from_row(const cv::Mat& m) {
  CvVec<S> v(static_cast<Eigen::Index>(m.total()));
  std::memcpy(v.data(), m.ptr<S>(), v.size() * sizeof(S));
  return v;
}

// A row header on x's samples: OpenCV only reads them.
template <typename S>
cv::Mat row_of(const Eigen::Ref<const CvVec<S>>& x) {
  return cv::Mat(1, static_cast<int>(x.size()), cv_type<S>(), const_cast<S*>(x.data()));
}

cv::Mat complex_row_of(const Eigen::Ref<const Eigen::VectorXcd>& x) {
  return cv::Mat(1, static_cast<int>(x.size()), CV_64FC2,
                 const_cast<std::complex<double>*>(x.data()));
}

template <typename S>
CvVec<S> packed_rfft(const Eigen::Ref<const CvVec<S>>& x, int n) {
  if (n < 1 || x.size() > n) throw std::invalid_argument("cv_packed_rfft: x.size() <= n expected");
  cv::Mat m = cv::Mat::zeros(1, n, cv_type<S>()), s;
  std::copy(x.data(), x.data() + x.size(), m.ptr<S>());
  cv::dft(m, s);
  return from_row<S>(s);
}

template <typename S>
CvVec<S> packed_irfft(const Eigen::Ref<const CvVec<S>>& X) {
  if (X.size() < 1) throw std::invalid_argument("cv_packed_irfft: an empty spectrum");
  cv::Mat r;
  cv::dft(row_of<S>(X), r, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  return from_row<S>(r);
}

template <typename S>
CvVec<S> packed_multiply(const Eigen::Ref<const CvVec<S>>& A, const Eigen::Ref<const CvVec<S>>& B,
                         bool conj_b) {
  if (A.size() != B.size()) throw std::invalid_argument("cv_packed_multiply: sizes differ");
  cv::Mat C;
  cv::mulSpectrums(row_of<S>(A), row_of<S>(B), C, 0, conj_b);
  return from_row<S>(C);
}

Eigen::VectorXcd from_complex_row(const cv::Mat& m) {
  Eigen::VectorXcd v(static_cast<Eigen::Index>(m.total()));
  std::memcpy(static_cast<void*>(v.data()), m.ptr<double>(), v.size() * sizeof(v[0]));
  return v;
}

}  // namespace

int cv_fast_size(int n) {
  return cv::getOptimalDFTSize(n);
}

Eigen::VectorXd cv_packed_rfft(const Eigen::Ref<const Eigen::VectorXd>& x, int n) {
  return packed_rfft<double>(x, n);
}
Eigen::VectorXf cv_packed_rfft(const Eigen::Ref<const Eigen::VectorXf>& x, int n) {
  return packed_rfft<float>(x, n);
}
Eigen::VectorXd cv_packed_irfft(const Eigen::Ref<const Eigen::VectorXd>& X) {
  return packed_irfft<double>(X);
}
Eigen::VectorXf cv_packed_irfft(const Eigen::Ref<const Eigen::VectorXf>& X) {
  return packed_irfft<float>(X);
}
Eigen::VectorXd cv_packed_multiply(const Eigen::Ref<const Eigen::VectorXd>& A,
                                   const Eigen::Ref<const Eigen::VectorXd>& B, bool conj_b) {
  return packed_multiply<double>(A, B, conj_b);
}
Eigen::VectorXf cv_packed_multiply(const Eigen::Ref<const Eigen::VectorXf>& A,
                                   const Eigen::Ref<const Eigen::VectorXf>& B, bool conj_b) {
  return packed_multiply<float>(A, B, conj_b);
}

Eigen::VectorXcd cv_fft(const Eigen::Ref<const Eigen::VectorXd>& x, int n) {
  if (n < 1 || x.size() > n) throw std::invalid_argument("cv_fft: x.size() <= n expected");
  cv::Mat m = cv::Mat::zeros(1, n, CV_64F), s;
  std::copy(x.data(), x.data() + x.size(), m.ptr<double>());
  cv::dft(m, s, cv::DFT_COMPLEX_OUTPUT);
  return from_complex_row(s);
}

Eigen::VectorXcd cv_multiply(const Eigen::Ref<const Eigen::VectorXcd>& A,
                             const Eigen::Ref<const Eigen::VectorXcd>& B, bool conj_b) {
  if (A.size() != B.size()) throw std::invalid_argument("cv_multiply: sizes differ");
  cv::Mat C;
  cv::mulSpectrums(complex_row_of(A), complex_row_of(B), C, 0, conj_b);
  return from_complex_row(C);
}

Eigen::VectorXd cv_ifft_real(const Eigen::Ref<const Eigen::VectorXcd>& X) {
  if (X.size() < 1) throw std::invalid_argument("cv_ifft_real: an empty spectrum");
  cv::Mat r;
  cv::dft(complex_row_of(X), r, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  return from_row<double>(r);
}

OverlapSave::OverlapSave(const Eigen::VectorXd& taps, int lead, int channels)
    : taps_(static_cast<int>(taps.size())), lead_(lead) {
  if (taps_ < 1 || lead < 0 || lead >= taps_) throw std::invalid_argument("OverlapSave: taps");
  // Blocks of about eight FIR lengths: the cost per output sample is near its minimum there.
  fft_ = cv_fast_size(std::max(8 * taps_, 4096));
  step_ = fft_ - taps_ + 1;
  spectrum_ = cv_packed_rfft(taps, fft_);
  // The history before the signal is zero; the first `lead` full-convolution outputs precede
  // output 0.
  buffer_ = Eigen::MatrixXd::Zero(taps_ - 1, channels);
  skip_ = lead_;
}

Eigen::MatrixXd OverlapSave::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (x.cols() != buffer_.cols()) throw std::invalid_argument("OverlapSave: channel count");
  Eigen::MatrixXd b(buffer_.rows() + x.rows(), buffer_.cols());
  b << buffer_, x;
  buffer_.swap(b);
  in_ += x.rows();
  return drain(false);
}

Eigen::MatrixXd OverlapSave::finish() {
  // The outputs up to frame in_ - 1 need inputs up to in_ - 1 + lead: zeros past the end.
  Eigen::MatrixXd z = Eigen::MatrixXd::Zero(lead_, buffer_.cols());
  Eigen::MatrixXd b(buffer_.rows() + z.rows(), buffer_.cols());
  b << buffer_, z;
  buffer_.swap(b);
  return drain(true);
}

// Every full block of fft_ inputs gives step_ full-convolution outputs; at the end, one more
// zero-padded block gives the rest. Outputs before frame 0 (skip_) and after in_ are dropped.
Eigen::MatrixXd OverlapSave::drain(bool final) {
  const Eigen::Index channels = buffer_.cols();
  std::vector<Eigen::MatrixXd> parts;
  Eigen::Index produced = 0;
  while (buffer_.rows() - (taps_ - 1) > 0 && (buffer_.rows() >= fft_ || final)) {
    const Eigen::Index avail = std::min<Eigen::Index>(step_, buffer_.rows() - (taps_ - 1));
    Eigen::MatrixXd out(avail, channels);
    for (Eigen::Index c = 0; c < channels; ++c) {
      const Eigen::Index len = std::min<Eigen::Index>(fft_, buffer_.rows());
      const Eigen::VectorXd y = cv_packed_irfft(
          cv_packed_multiply(cv_packed_rfft(buffer_.col(c).head(len), fft_), spectrum_));
      out.col(c) = y.segment(taps_ - 1, avail);
    }
    // Drop the consumed inputs, keeping taps_ - 1 of history.
    buffer_ = buffer_.bottomRows(buffer_.rows() - avail).eval();
    // Outputs before frame 0 and past the last input are not outputs.
    const Eigen::Index drop = std::min(skip_, avail);
    skip_ -= drop;
    Eigen::Index keep = avail - drop;
    keep = std::min(keep, in_ - out_ - produced);
    if (keep > 0) {
      parts.push_back(out.middleRows(drop, keep));
      produced += keep;
    }
  }
  out_ += produced;
  Eigen::MatrixXd r(produced, channels);
  Eigen::Index row = 0;
  for (const auto& p : parts) {
    r.middleRows(row, p.rows()) = p;
    row += p.rows();
  }
  return r;
}

}  // namespace rtw::dsp
