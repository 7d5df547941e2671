// Long FIR filters from a sampled response (rtw/dsp/fir.hpp). The taps come from OpenCV's
// inverse DFT, as OverlapSave's blocks do (dsp/fft.hpp says why).
#include "rtw/dsp/fir.hpp"

#include <algorithm>
#include <stdexcept>

#include "rtw/dsp/fft.hpp"

namespace rtw::dsp {

Eigen::VectorXd centred_taps(const Eigen::VectorXcd& h, int n) {
  if (n < 2 || n % 2 || h.size() != n / 2 + 1)
    throw std::invalid_argument("centred_taps: n / 2 + 1 bins of an even n expected");
  // The Hermitian spectrum of a real signal, then an inverse complex DFT (numpy.fft.irfft).
  Eigen::VectorXcd full(n);
  for (int k = 0; k <= n / 2; ++k) {
    const double im = (k == 0 || k == n / 2) ? 0.0 : h[k].imag();
    full[k] = {h[k].real(), im};
    if (k > 0 && k < n / 2) full[n - k] = {h[k].real(), -im};
  }
  const Eigen::VectorXd t = cv_ifft_real(full);
  Eigen::VectorXd g(n);
  for (int j = 0; j < n; ++j) g[j] = t[(j - n / 2 + n) % n];
  return g;
}

Eigen::VectorXd apply_direct(const Eigen::VectorXd& taps, int lead, const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size(), m = taps.size();
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < m; ++j) {
      const Eigen::Index s = i + lead - j;
      if (s >= 0 && s < n) y[i] += taps[j] * x[s];
    }
  return y;
}

OddExtension::OddExtension(std::unique_ptr<stage::Kernel> inner, Eigen::Index pad)
    : inner_(std::move(inner)), pad_(pad) {
  if (!inner_ || pad < 0) throw std::invalid_argument("OddExtension: inner kernel and pad");
}

Eigen::MatrixXd OddExtension::start(const Eigen::MatrixXd& head, Eigen::Index pad) {
  lead_pad_ = pad;
  Eigen::MatrixXd b(pad + head.rows(), head.cols());
  for (Eigen::Index j = 0; j < pad; ++j) b.row(j) = 2 * head.row(0) - head.row(pad - j);
  b.bottomRows(head.rows()) = head;
  return keep(inner_->push(b));
}

Eigen::MatrixXd OddExtension::keep(Eigen::MatrixXd y) {
  // Inner output i is input frame i - lead_pad_; keep the signal's frames only.
  const Eigen::Index first = std::max<Eigen::Index>(0, lead_pad_ - inner_out_);
  const Eigen::Index last = std::min<Eigen::Index>(y.rows(), lead_pad_ + frames_ - inner_out_);
  inner_out_ += y.rows();
  if (last <= first) return Eigen::MatrixXd(0, y.cols());
  return y.middleRows(first, last - first);
}

Eigen::MatrixXd OddExtension::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (frames_ == 0) head_ = tail_ = Eigen::MatrixXd(0, x.cols());
  frames_ += x.rows();
  const Eigen::Index t = std::min<Eigen::Index>(pad_ + 1, tail_.rows() + x.rows());
  Eigen::MatrixXd both(tail_.rows() + x.rows(), x.cols());
  both << tail_, x;
  tail_ = both.bottomRows(t);
  if (lead_pad_ >= 0) return keep(inner_->push(x));
  Eigen::MatrixXd head(head_.rows() + x.rows(), x.cols());
  head << head_, x;
  head_ = std::move(head);
  if (head_.rows() < pad_ + 1) return Eigen::MatrixXd(0, x.cols());
  Eigen::MatrixXd y = start(head_, pad_);
  head_.resize(0, x.cols());
  return y;
}

Eigen::MatrixXd OddExtension::finish() {
  std::vector<Eigen::MatrixXd> parts;
  if (lead_pad_ < 0) {
    if (frames_ == 0) return keep(inner_->finish());
    parts.push_back(start(head_, std::min(pad_, frames_ - 1)));
  }
  const Eigen::Index n = tail_.rows(), pad = std::min(pad_, frames_ - 1);
  Eigen::MatrixXd after(pad, tail_.cols());
  for (Eigen::Index j = 1; j <= pad; ++j)
    after.row(j - 1) = 2 * tail_.row(n - 1) - tail_.row(n - 1 - j);
  parts.push_back(keep(inner_->push(after)));
  parts.push_back(keep(inner_->finish()));
  Eigen::Index rows = 0;
  for (const auto& p : parts) rows += p.rows();
  Eigen::MatrixXd out(rows, tail_.cols());
  rows = 0;
  for (const auto& p : parts) {
    out.middleRows(rows, p.rows()) = p;
    rows += p.rows();
  }
  return out;
}

}  // namespace rtw::dsp
