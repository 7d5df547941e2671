// The FFT module (rtw/dsp/fft.hpp) against the definitions: the DFT as a sum on small sizes of
// every parity (both backends), correlation and convolution as direct sums, a convolution worked
// by hand.
#include "rtw/dsp/fft.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "rtw/dsp/fir.hpp"

namespace {

using cd = std::complex<double>;

// X[k] = sum_j x[j] e^{-2 pi i j k / n}.
Eigen::VectorXcd dft(const Eigen::VectorXcd& x, double sign = -1) {
  const Eigen::Index n = x.size();
  Eigen::VectorXcd X = Eigen::VectorXcd::Zero(n);
  for (Eigen::Index k = 0; k < n; ++k)
    for (Eigen::Index j = 0; j < n; ++j)
      X[k] += x[j] * std::polar(1.0, sign * 2 * std::numbers::pi * static_cast<double>(j * k % n) /
                                         static_cast<double>(n));
  return X;
}

Eigen::VectorXd signal(Eigen::Index n, double seed) {
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = std::sin(seed * (i + 1) * (i + 3)) + 0.1 * i;
  return x;
}

TEST(Fft, FastSizesAreTheNextMultiplesOfFourWithFactorsTwoThreeFive) {
  EXPECT_EQ(rtw::dsp::fast_size(0), 4);
  EXPECT_EQ(rtw::dsp::fast_size(1), 4);
  EXPECT_EQ(rtw::dsp::fast_size(4), 4);
  EXPECT_EQ(rtw::dsp::fast_size(5), 8);
  EXPECT_EQ(rtw::dsp::fast_size(9), 12);
  EXPECT_EQ(rtw::dsp::fast_size(13), 16);
  EXPECT_EQ(rtw::dsp::fast_size(17), 20);
  EXPECT_EQ(rtw::dsp::fast_size(25), 32);      // 28 = 4 x 7 is not one
  EXPECT_EQ(rtw::dsp::fast_size(4097), 4320);  // 4 x 2^3 3^3 5
  EXPECT_EQ(rtw::dsp::fast_size(8193), 8640);
}

TEST(Fft, RealTransformsMatchTheDefinitionAtEverySmallLength) {
  for (Eigen::Index n = 1; n <= 26; ++n)
    for (Eigen::Index len : {n, (n + 1) / 2}) {  // also zero-padded from a shorter signal
      const Eigen::VectorXd x = signal(len, 0.37 + 0.01 * static_cast<double>(n));
      Eigen::VectorXcd padded = Eigen::VectorXcd::Zero(n);
      padded.head(len) = x.cast<cd>();
      const Eigen::VectorXcd want = dft(padded).head(n / 2 + 1);
      const Eigen::VectorXcd X = rtw::dsp::rfft(x, n);
      ASSERT_EQ(X.size(), n / 2 + 1);
      EXPECT_LT((X - want).cwiseAbs().maxCoeff(), 1e-12 * (1 + n)) << n << " " << len;
      const Eigen::VectorXd back = rtw::dsp::irfft(X, n);
      EXPECT_LT((back - padded.real()).cwiseAbs().maxCoeff(), 1e-13 * (1 + n)) << n;
    }
  // n < 0: the signal's own length.
  EXPECT_EQ(rtw::dsp::rfft(signal(10, 0.2)).size(), 6);
  EXPECT_THROW(rtw::dsp::rfft(signal(10, 0.2), 8), std::invalid_argument);
  EXPECT_THROW(rtw::dsp::irfft(Eigen::VectorXcd::Zero(4), 8), std::invalid_argument);
}

TEST(Fft, InverseRealIgnoresTheImaginaryPartsOfDcAndNyquist) {
  for (Eigen::Index n : {6, 7, 8, 12}) {
    Eigen::VectorXcd X(n / 2 + 1);
    for (Eigen::Index k = 0; k < X.size(); ++k) X[k] = cd(1.0 + k, 0.5 - 0.25 * k);
    // x[j] = (1/n) sum over the Hermitian spectrum, DC and Nyquist taken real.
    Eigen::VectorXcd full = Eigen::VectorXcd::Zero(n);
    full[0] = X[0].real();
    for (Eigen::Index k = 1; k < X.size(); ++k) {
      full[k] = X[k];
      full[n - k] = std::conj(X[k]);
    }
    if (n % 2 == 0) full[n / 2] = X[n / 2].real();
    const Eigen::VectorXd want = (dft(full, +1) / static_cast<double>(n)).real();
    EXPECT_LT((rtw::dsp::irfft(X, n) - want).cwiseAbs().maxCoeff(), 1e-13) << n;
  }
}

TEST(Fft, ComplexTransformsMatchTheDefinition) {
  for (Eigen::Index n = 1; n <= 17; ++n) {
    Eigen::VectorXcd x(n);
    for (Eigen::Index i = 0; i < n; ++i) x[i] = cd(std::cos(0.7 * i * i), std::sin(1.3 * i) - 0.2);
    EXPECT_LT((rtw::dsp::fft(x) - dft(x)).cwiseAbs().maxCoeff(), 1e-12 * (1 + n)) << n;
    const Eigen::VectorXcd want = dft(x, +1) / static_cast<double>(n);
    EXPECT_LT((rtw::dsp::ifft(x) - want).cwiseAbs().maxCoeff(), 1e-13 * (1 + n)) << n;
  }
}

TEST(Fft, ConvolutionOfAWorkedExample) {
  // (1 + 2z + 3z^2)(z + z^2 / 2) = z + 2.5 z^2 + 4 z^3 + 1.5 z^4.
  const Eigen::VectorXd y =
      rtw::dsp::convolve(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, 1, 0.5));
  ASSERT_EQ(y.size(), 5);
  const double want[] = {0, 1, 2.5, 4, 1.5};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(y[i], want[i], 1e-14) << i;
}

TEST(Fft, ConvolutionAndCorrelationEqualTheirSums) {
  for (Eigen::Index na : {1, 5, 64, 301})
    for (Eigen::Index nb : {1, 3, 100}) {
      const Eigen::VectorXd a = signal(na, 0.11), b = signal(nb, 0.29);
      const Eigen::VectorXd y = rtw::dsp::convolve(a, b);
      ASSERT_EQ(y.size(), na + nb - 1);
      for (Eigen::Index i = 0; i < y.size(); ++i) {
        double s = 0;
        for (Eigen::Index j = 0; j < nb; ++j)
          if (i - j >= 0 && i - j < na) s += b[j] * a[i - j];
        EXPECT_NEAR(y[i], s, 1e-11 * (1 + std::abs(s)));
      }
      // Lags within the overlap and far outside it (zero there, no wrap-around).
      const Eigen::Index lo = -nb - 7, hi = na + 5;
      const Eigen::VectorXd c = rtw::dsp::correlate(a, b, lo, hi);
      ASSERT_EQ(c.size(), hi - lo + 1);
      for (Eigen::Index k = lo; k <= hi; ++k) {
        double s = 0;
        for (Eigen::Index n = 0; n < nb; ++n)
          if (n + k >= 0 && n + k < na) s += a[n + k] * b[n];
        EXPECT_NEAR(c[k - lo], s, 1e-11 * (1 + std::abs(s))) << na << " " << nb << " " << k;
      }
    }
  EXPECT_THROW(rtw::dsp::correlate(signal(4, 1), signal(4, 2), 1, 0), std::invalid_argument);
}

TEST(Fft, SinglePrecisionTransformsRoundTrip) {
  const Eigen::VectorXf x = signal(24, 0.5).cast<float>();
  const Eigen::VectorXcf X = rtw::dsp::rfft(x, 30);
  const Eigen::VectorXcd want = rtw::dsp::rfft(x.cast<double>(), 30);
  EXPECT_LT((X.cast<cd>() - want).cwiseAbs().maxCoeff(), 1e-4);
  Eigen::VectorXf padded = Eigen::VectorXf::Zero(30);
  padded.head(24) = x;
  EXPECT_LT((rtw::dsp::irfft(X, 30) - padded).cwiseAbs().maxCoeff(), 1e-5);
}

// The bins 0..n/2 of OpenCV's packed (CCS) layout of n reals.
Eigen::VectorXcd unpack(const Eigen::VectorXd& p) {
  const Eigen::Index n = p.size();
  Eigen::VectorXcd X(n / 2 + 1);
  X[0] = p[0];
  for (Eigen::Index k = 1; 2 * k < n; ++k) X[k] = {p[2 * k - 1], p[2 * k]};
  if (n % 2 == 0 && n > 1) X[n / 2] = p[n - 1];
  return X;
}

TEST(Fft, OpenCvFastSizesAreTheNextProductsOfTwoThreeFive) {
  // The smallest 2^a 3^b 5^c >= n, worked out by hand (and by a three-line Python loop).
  EXPECT_EQ(rtw::dsp::cv_fast_size(1), 1);
  EXPECT_EQ(rtw::dsp::cv_fast_size(7), 8);
  EXPECT_EQ(rtw::dsp::cv_fast_size(13), 15);
  EXPECT_EQ(rtw::dsp::cv_fast_size(17), 18);
  EXPECT_EQ(rtw::dsp::cv_fast_size(4097), 4320);
  EXPECT_EQ(rtw::dsp::cv_fast_size(10007), 10125);
}

TEST(Fft, OpenCvTransformsMatchTheDefinitionAtEverySmallLength) {
  for (int n = 1; n <= 26; ++n)
    for (Eigen::Index len :
         {static_cast<Eigen::Index>(n), static_cast<Eigen::Index>((n + 1) / 2)}) {
      const Eigen::VectorXd x = signal(len, 0.41 + 0.01 * n), y = signal(len, 0.23 + 0.02 * n);
      Eigen::VectorXcd px = Eigen::VectorXcd::Zero(n), py = Eigen::VectorXcd::Zero(n);
      px.head(len) = x.cast<cd>();
      py.head(len) = y.cast<cd>();
      const Eigen::VectorXcd X = dft(px), Y = dft(py);
      const double tol = 1e-12 * (1 + n);
      // Packed: the spectrum, the products of bins, the inverse.
      const Eigen::VectorXd P = rtw::dsp::cv_packed_rfft(x, n), Q = rtw::dsp::cv_packed_rfft(y, n);
      ASSERT_EQ(P.size(), n);
      EXPECT_LT((unpack(P) - X.head(n / 2 + 1)).cwiseAbs().maxCoeff(), tol) << n << " " << len;
      const Eigen::VectorXcd XY = X.cwiseProduct(Y), XcY = X.cwiseProduct(Y.conjugate());
      EXPECT_LT(
          (unpack(rtw::dsp::cv_packed_multiply(P, Q)) - XY.head(n / 2 + 1)).cwiseAbs().maxCoeff(),
          10 * tol * (1 + XY.cwiseAbs().maxCoeff()))
          << n;
      EXPECT_LT((unpack(rtw::dsp::cv_packed_multiply(P, Q, true)) - XcY.head(n / 2 + 1))
                    .cwiseAbs()
                    .maxCoeff(),
                10 * tol * (1 + XcY.cwiseAbs().maxCoeff()))
          << n;
      EXPECT_LT((rtw::dsp::cv_packed_irfft(P) - px.real()).cwiseAbs().maxCoeff(), tol) << n;
      // Whole spectra: every bin, the products, back to the real signal.
      const Eigen::VectorXcd F = rtw::dsp::cv_fft(x, n), G = rtw::dsp::cv_fft(y, n);
      ASSERT_EQ(F.size(), n);
      EXPECT_LT((F - X).cwiseAbs().maxCoeff(), tol) << n << " " << len;
      EXPECT_LT((rtw::dsp::cv_multiply(F, G, true) - XcY).cwiseAbs().maxCoeff(),
                10 * tol * (1 + XcY.cwiseAbs().maxCoeff()))
          << n;
      EXPECT_LT((rtw::dsp::cv_multiply(F, G) - XY).cwiseAbs().maxCoeff(),
                10 * tol * (1 + XY.cwiseAbs().maxCoeff()))
          << n;
      EXPECT_LT((rtw::dsp::cv_ifft_real(F) - px.real()).cwiseAbs().maxCoeff(), tol) << n;
    }
  EXPECT_THROW(rtw::dsp::cv_packed_rfft(signal(5, 1), 4), std::invalid_argument);
  EXPECT_THROW(rtw::dsp::cv_fft(signal(5, 1), 4), std::invalid_argument);
}

TEST(Fft, OpenCvSinglePrecisionPackedTransformsRoundTrip) {
  const Eigen::VectorXf x = signal(24, 0.5).cast<float>();
  const Eigen::VectorXf P = rtw::dsp::cv_packed_rfft(x, 30);
  const Eigen::VectorXd want = rtw::dsp::cv_packed_rfft(x.cast<double>(), 30);
  EXPECT_LT((P.cast<double>() - want).cwiseAbs().maxCoeff(), 1e-4);
  Eigen::VectorXf padded = Eigen::VectorXf::Zero(30);
  padded.head(24) = x;
  EXPECT_LT((rtw::dsp::cv_packed_irfft(P) - padded).cwiseAbs().maxCoeff(), 1e-5);
  const Eigen::VectorXf PP = rtw::dsp::cv_packed_multiply(P, P);
  EXPECT_LT((PP.cast<double>() - rtw::dsp::cv_packed_multiply(want, want)).cwiseAbs().maxCoeff(),
            1e-3 * want.cwiseAbs2().maxCoeff());
}

TEST(Fft, OverlapSaveEqualsTheDirectSumAcrossBlocks) {
  // Long enough for several blocks of the 4096-point minimum.
  const Eigen::VectorXd taps = signal(300, 0.05) / 100;
  const Eigen::VectorXd x = signal(10000, 0.013);
  const int lead = 120;
  rtw::dsp::OverlapSave os(taps, lead, 1);
  Eigen::MatrixXd y(0, 1);
  for (Eigen::Index at = 0; at < x.size(); at += 777) {
    const Eigen::Index len = std::min<Eigen::Index>(777, x.size() - at);
    const Eigen::MatrixXd part = os.push(x.segment(at, len));
    Eigen::MatrixXd grown(y.rows() + part.rows(), 1);
    grown << y, part;
    y = grown;
  }
  const Eigen::MatrixXd tail = os.finish();
  Eigen::MatrixXd all(y.rows() + tail.rows(), 1);
  all << y, tail;
  ASSERT_EQ(all.rows(), x.size());
  const Eigen::VectorXd want = rtw::dsp::apply_direct(taps, lead, x);
  EXPECT_LT((all.col(0) - want).cwiseAbs().maxCoeff(), 1e-11 * want.cwiseAbs().maxCoeff());
}

}  // namespace
