// Long FIR filters from a sampled response, by FFT overlap-save (rtw/dsp/fir.hpp).
#include "rtw/dsp/fir.hpp"

#include <algorithm>
#include <opencv2/core.hpp>
#include <stdexcept>

namespace rtw::dsp {

Eigen::VectorXd centred_taps(const Eigen::VectorXcd& h, int n) {
  if (n < 2 || n % 2 || h.size() != n / 2 + 1)
    throw std::invalid_argument("centred_taps: n / 2 + 1 bins of an even n expected");
  // The Hermitian spectrum of a real signal, then an inverse complex DFT (numpy.fft.irfft).
  cv::Mat full(1, n, CV_64FC2), t;
  for (int k = 0; k <= n / 2; ++k) {
    const double im = (k == 0 || k == n / 2) ? 0.0 : h[k].imag();
    full.at<cv::Vec2d>(0, k) = {h[k].real(), im};
    if (k > 0 && k < n / 2) full.at<cv::Vec2d>(0, n - k) = {h[k].real(), -im};
  }
  cv::dft(full, t, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  Eigen::VectorXd g(n);
  for (int j = 0; j < n; ++j) g[j] = t.at<double>(0, (j - n / 2 + n) % n);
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

OverlapSave::OverlapSave(const Eigen::VectorXd& taps, int lead, int channels)
    : taps_(static_cast<int>(taps.size())), lead_(lead) {
  if (taps_ < 1 || lead < 0 || lead >= taps_) throw std::invalid_argument("OverlapSave: taps");
  // Blocks of about eight FIR lengths: the cost per output sample is near its minimum there.
  fft_ = cv::getOptimalDFTSize(std::max(8 * taps_, 4096));
  step_ = fft_ - taps_ + 1;
  cv::Mat g = cv::Mat::zeros(1, fft_, CV_64F), s;
  for (int j = 0; j < taps_; ++j) g.at<double>(0, j) = taps[j];
  cv::dft(g, s);  // packed CCS, as mulSpectrums takes it
  spectrum_.assign(s.begin<double>(), s.end<double>());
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
  cv::Mat block(1, fft_, CV_64F), spec, prod, y;
  const cv::Mat g(1, fft_, CV_64F, spectrum_.data());
  while (buffer_.rows() - (taps_ - 1) > 0 && (buffer_.rows() >= fft_ || final)) {
    const Eigen::Index avail = std::min<Eigen::Index>(step_, buffer_.rows() - (taps_ - 1));
    Eigen::MatrixXd out(avail, channels);
    for (Eigen::Index c = 0; c < channels; ++c) {
      block.setTo(0);
      const Eigen::Index len = std::min<Eigen::Index>(fft_, buffer_.rows());
      for (Eigen::Index i = 0; i < len; ++i)
        block.at<double>(0, static_cast<int>(i)) = buffer_(i, c);
      cv::dft(block, spec);
      cv::mulSpectrums(spec, g, prod, 0);
      cv::dft(prod, y, cv::DFT_INVERSE | cv::DFT_SCALE);
      for (Eigen::Index i = 0; i < avail; ++i)
        out(i, c) = y.at<double>(0, static_cast<int>(taps_ - 1 + i));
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
  for (Eigen::Index j = 1; j <= pad; ++j) after.row(j - 1) = 2 * tail_.row(n - 1) - tail_.row(n - 1 - j);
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
