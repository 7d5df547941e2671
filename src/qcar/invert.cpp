// The inverse quarter car (eqs. 7-8): acceleration in, profile out.
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <complex>

#include "rtw/dsp/fft.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {

// Drift suppression: the dsp library's zero-phase 2nd-order Butterworth high-pass
// (= scipy.signal.filtfilt(*butter(2, fc, 'high', fs=rate), x, padtype='odd')), with an odd
// extension of 3 periods of the cut-off (at most n - 1 samples) that keeps the ends free of the
// transient of a step.
Eigen::VectorXd highpass_zero_phase(const Eigen::VectorXd& x, double rate, double cutoff) {
  const Eigen::Index n = x.size();
  if (cutoff <= 0 || n < 2) return x;
  const dsp::Sos sos = dsp::design_butterworth(2, dsp::BandType::highpass, {cutoff}, rate);
  const auto pad =
      std::min<Eigen::Index>(n - 1, static_cast<Eigen::Index>(std::ceil(3.0 * rate / cutoff)));
  return dsp::filtfilt(sos, x, {dsp::PadType::odd, static_cast<int>(pad)});
}

Eigen::VectorXd suppress_drift(const Eigen::VectorXd& x, double rate, double cutoff) {
  if (cutoff <= 0 || x.size() < 2) return x;
  return highpass_zero_phase(x, rate, cutoff);
}

Eigen::VectorXd deconvolve(const QuarterCarParams& p, const Eigen::VectorXd& y, double rate,
                           double lambda, double reference_hz) {
  const Eigen::Index n = y.size();
  if (n == 0) return y;
  // Zero-padding to a power of two >= 2n keeps the circular convolution from wrapping around.
  Eigen::Index nfft = 1;
  while (nfft < 2 * n) nfft *= 2;
  Eigen::VectorXcd Y = dsp::rfft(y, nfft);
  // Frequency response of the exact (first-order hold) discretisation, the operator simulate
  // --method exact applies: H(z) = C (zI - Phi)^-1 (G0 + G1 z) + D.
  const Discrete d = discretise(state_space(p), 1.0 / rate, Hold::linear);
  using CM = Eigen::Matrix<std::complex<double>, 4, 4>;
  using CV = Eigen::Matrix<std::complex<double>, 4, 1>;
  auto response = [&](double omega_T) {
    const std::complex<double> z = std::polar(1.0, omega_T);
    CM m = z * CM::Identity() - d.Phi.cast<std::complex<double>>();
    CV g = d.G0.cast<std::complex<double>>() + z * d.G1.cast<std::complex<double>>();
    return (d.C.cast<std::complex<double>>() * m.partialPivLu().solve(g))(0) + d.D;
  };
  // The gain falls as omega^2 towards DC (the double integration): a weight relative to the
  // gain at the reference frequency (the drift suppression's cut-off) damps only below it.
  const double reg = lambda * std::norm(response(2.0 * M_PI * reference_hz / rate));
  for (Eigen::Index k = 0; k <= nfft / 2; ++k) {
    const std::complex<double> H = response(2.0 * M_PI * static_cast<double>(k) / nfft);
    Y[k] = std::conj(H) * Y[k] / (std::norm(H) + reg);
  }
  return dsp::irfft(Y, nfft).head(n);
}

void check_invertible(const QuarterCarParams& p, const InvertOptions& opt) {
  if (!p.linear() && (opt.regularize || opt.integrator.method == Method::exact))
    throw DataError(
        "--regularize and --method exact need the LTI model: c_h, f_c and k_3 must "
        "be 0");
  // For the nonlinear options the check is on the LTI part: friction only adds damping and a
  // hardening cubic spring stiffness, and the contact law does not enter A* (eq. 7).
  InverseCheck check = check_inverse(p, opt.zero_tol);
  if (!check.stable && !opt.regularize) {
    std::string list;
    for (const auto& l : check.unstable)
      list += (list.empty() ? "" : ", ") + std::to_string(l.real()) + (l.imag() >= 0 ? "+" : "-") +
              std::to_string(std::abs(l.imag())) + "i";
    throw DataError(
        "the inverse model is unstable (non-minimum-phase, usually nonphysical "
        "parameters): eigenvalues of A* with positive real part: " +
        list + "; --regularize solves a regularised deconvolution instead");
  }
}

Eigen::VectorXd invert(const QuarterCarParams& p, const Eigen::VectorXd& aba, double rate,
                       const InvertOptions& opt) {
  check_invertible(p, opt);
  // The acceleration is inverted as it is: high-passing it first would be worse, since the
  // filter's edge transients would be integrated twice into a drift over the whole record. The
  // drift suppression acts on the result.
  if (opt.regularize)
    return suppress_drift(
        deconvolve(p, aba, rate, opt.lambda, opt.highpass > 0 ? opt.highpass : 1.0), rate,
        opt.highpass);
  auto k = invert_kernel(p, rate, opt, 1);
  return stage::run_kernel(*k, aba);
}

}  // namespace rtw::qcar
