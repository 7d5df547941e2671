// Polyphase resampling as scipy.signal.resample_poly (scipy/signal/_signaltools.py) and the
// firwin/kaiser filter it designs, so that the numbers agree with SciPy to rounding.
#include "rtw/dsp/resample.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/dsp/channels.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "rtw/error.hpp"
#include "rtw/parallel.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

namespace {

// Modified Bessel function I0 by its power series (converges fast for Kaiser betas).
double bessel_i0(double x) {
  const double q = x * x / 4;
  double term = 1, sum = 1;
  for (int k = 1; k < 500; ++k) {
    term *= q / (static_cast<double>(k) * k);
    sum += term;
    if (term < sum * 1e-18) break;
  }
  return sum;
}

Eigen::Index floor_div(Eigen::Index a, Eigen::Index b) {
  Eigen::Index q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

}  // namespace

Ratio rational_factor(double from_rate, double to_rate) {
  if (!(from_rate > 0) || !(to_rate > 0) || !std::isfinite(from_rate) || !std::isfinite(to_rate))
    throw UsageError("rates must be positive");
  const double x = to_rate / from_rate;
  // Continued fraction of x: the first convergent within 1e-12 relative is the reduced factor.
  long h0 = 0, h1 = 1, k0 = 1, k1 = 0;
  double r = x;
  for (int i = 0; i < 64; ++i) {
    const double a = std::floor(r);
    if (a > 1e12) break;
    const long ai = static_cast<long>(a);
    const long h2 = ai * h1 + h0, k2 = ai * k1 + k0;
    if (h2 > 1000000000L || k2 > 1000000000L) break;
    h0 = h1, h1 = h2, k0 = k1, k1 = k2;
    if (std::abs(static_cast<double>(h1) / static_cast<double>(k1) - x) <= 1e-12 * x) {
      if (h1 > kMaxResampleFactor || k1 > kMaxResampleFactor) break;
      return {h1, k1};
    }
    const double frac = r - a;
    if (frac <= 0) break;
    r = 1 / frac;
  }
  throw UsageError("the rate change " + format_number(from_rate) + " -> " + format_number(to_rate) +
                   " needs an up or down factor above " + std::to_string(kMaxResampleFactor) +
                   " (the filter would be too long); choose rates with a simpler ratio");
}

Eigen::VectorXd firwin_kaiser(Eigen::Index numtaps, double cutoff, double beta) {
  const double alpha = 0.5 * static_cast<double>(numtaps - 1);
  const double i0b = bessel_i0(beta);
  Eigen::VectorXd h(numtaps);
  for (Eigen::Index i = 0; i < numtaps; ++i) {
    const double m = static_cast<double>(i) - alpha;
    const double y = std::numbers::pi * (m == 0 ? 1e-20 : cutoff * m);
    const double sinc = std::sin(y) / y;
    const double r = (static_cast<double>(i) - alpha) / alpha;
    const double w = numtaps == 1 ? 1.0 : bessel_i0(beta * std::sqrt(1 - r * r)) / i0b;
    h(i) = cutoff * sinc * w;
  }
  return h / h.sum();
}

Eigen::VectorXd resample_filter(long up, long down, const ResampleOptions& o) {
  const long max_rate = std::max(up, down);
  const long half = o.half_length >= 0 ? o.half_length : 10 * max_rate;
  return firwin_kaiser(2 * half + 1, 1.0 / static_cast<double>(max_rate), o.beta) *
         static_cast<double>(up);
}

Eigen::Index resample_length(Eigen::Index n, long up, long down) {
  const Eigen::Index t = n * up;
  return t / down + (t % down ? 1 : 0);
}

Eigen::VectorXd resample_poly(Eigen::Ref<const Eigen::VectorXd> x, long up, long down,
                              const ResampleOptions& o) {
  PolyphaseResampler r(up, down, 1, o, 1);
  return stage::run_kernel(r, x, std::max<Eigen::Index>(1, x.size())).col(0);
}

PolyphaseResampler::PolyphaseResampler(long up, long down, int channels, const ResampleOptions& o,
                                       int threads)
    : channels_(channels) {
  if (up < 1 || down < 1) throw UsageError("up and down must be >= 1");
  if (up > kMaxResampleFactor || down > kMaxResampleFactor)
    throw UsageError("up and down must be at most " + std::to_string(kMaxResampleFactor));
  if (o.half_length > 20 * kMaxResampleFactor)
    throw UsageError("--half-length must be at most " + std::to_string(20 * kMaxResampleFactor));
  if (!(o.beta >= 0) || !std::isfinite(o.beta)) throw UsageError("--window-beta must be >= 0");
  const long g = std::gcd(up, down);
  up_ = up / g, down_ = down / g;
  threads_ = cli::resolve_threads(threads);
  const Eigen::VectorXd h = resample_filter(up_, down_, o);
  half_ = (h.size() - 1) / 2;
  phase_.resize(up_);
  for (long ph = 0; ph < up_; ++ph) {
    const long taps = ph <= 2 * half_ ? (2 * half_ - ph) / up_ + 1 : 0;
    auto& g_ph = phase_[ph];
    g_ph.resize(taps);
    for (long j = 0; j < taps; ++j) g_ph[taps - 1 - j] = h(ph + j * up_);
  }
  base_ = -(half_ / up_ + 2);
  in_.assign(channels_, std::vector<double>(-base_, 0.0));
  out_.assign(channels_, {});
}

Eigen::MatrixXd PolyphaseResampler::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  append(x);
  return take();
}

Eigen::MatrixXd PolyphaseResampler::finish() {
  end();
  return take();
}

void PolyphaseResampler::append(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (finished_) throw DataError("PolyphaseResampler: push after finish");
  if (x.cols() != channels_) throw DataError("PolyphaseResampler: wrong number of channels");
  for (int c = 0; c < channels_; ++c)
    in_[c].insert(in_[c].end(), x.col(c).data(), x.col(c).data() + x.rows());
  n_in_ += x.rows();
  if (up_ == 1 && down_ == 1) return;
  compute(n_in_);
}

void PolyphaseResampler::end() {
  if (finished_) return;
  finished_ = true;
  n_out_total_ = up_ == 1 && down_ == 1 ? n_in_ : resample_length(n_in_, up_, down_);
  if (up_ == 1 && down_ == 1) return;
  if (n_out_total_ > 0) {
    const Eigen::Index kmax = ((n_out_total_ - 1) * down_ + half_) / up_;
    const Eigen::Index zeros = std::max<Eigen::Index>(0, kmax + 1 - n_in_);
    for (auto& b : in_) b.insert(b.end(), zeros, 0.0);
    compute(n_in_ + zeros);
  }
}

void PolyphaseResampler::compute(Eigen::Index avail_end) {
  // Output n needs input up to kmax(n) = floor((n down + half) / up).
  Eigen::Index n_end = floor_div(avail_end * up_ - half_ + down_ - 1, down_);
  if (n_out_total_ >= 0) n_end = std::min(n_end, n_out_total_);
  if (n_end <= next_out_) return;
  const Eigen::Index n0 = next_out_, count = n_end - n0;
  for (auto& o : out_) o.reserve(o.size() + count);
  std::vector<std::size_t> off(channels_);
  for (int c = 0; c < channels_; ++c) off[c] = out_[c].size(), out_[c].resize(off[c] + count);
  auto work = [&](Eigen::Index from, Eigen::Index to) {
    for (int c = 0; c < channels_; ++c) {
      const double* x = in_[c].data();
      double* dst = out_[c].data() + off[c];
      for (Eigen::Index n = from; n < to; ++n) {
        const Eigen::Index t = n * down_ + half_;
        const Eigen::Index kmax = t / up_;
        const auto& g = phase_[t - kmax * up_];
        const Eigen::Index taps = static_cast<Eigen::Index>(g.size());
        const double* xs = x + (kmax - taps + 1 - base_);
        dst[n - n0] = taps ? Eigen::Map<const Eigen::VectorXd>(g.data(), taps)
                                 .dot(Eigen::Map<const Eigen::VectorXd>(xs, taps))
                           : 0.0;
      }
    }
  };
  parallel_ranges(static_cast<std::size_t>(count), count > 16384 ? threads_ : 1,
                  [&](std::size_t lo, std::size_t hi) {
                    work(n0 + static_cast<Eigen::Index>(lo), n0 + static_cast<Eigen::Index>(hi));
                  });
  next_out_ = n_end;
  // Drop input no later output needs.
  const Eigen::Index jmax = 2 * half_ / up_ + 1;
  const Eigen::Index keep_from = std::max(base_, (next_out_ * down_ + half_) / up_ - jmax - 1);
  if (keep_from > base_) {
    for (auto& b : in_) b.erase(b.begin(), b.begin() + (keep_from - base_));
    base_ = keep_from;
  }
}

Eigen::MatrixXd PolyphaseResampler::take() {
  if (up_ == 1 && down_ == 1) {
    // Identity: SciPy returns a copy of the input.
    const Eigen::Index n = static_cast<Eigen::Index>(in_.empty() ? 0 : in_[0].size()) + base_;
    Eigen::MatrixXd y(n, channels_);
    for (int c = 0; c < channels_; ++c) {
      std::copy(in_[c].begin() - base_, in_[c].end(), y.col(c).data());
      in_[c].resize(-base_);
    }
    return y;
  }
  return drain_columns(out_);
}

LinearRateResampler::LinearRateResampler(long up, long down, int channels) : channels_(channels) {
  if (up < 1 || down < 1) throw UsageError("up and down must be >= 1");
  const long g = std::gcd(up, down);
  up_ = up / g, down_ = down / g;
}

Eigen::MatrixXd LinearRateResampler::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (finished_) throw DataError("LinearRateResampler: push after finish");
  if (x.cols() != channels_) throw DataError("LinearRateResampler: wrong number of channels");
  const Eigen::Index n0 = n_in_, n = x.rows();
  if (n == 0) return Eigen::MatrixXd(0, channels_);
  n_in_ += n;
  // Output j lies at input index j down / up: ready once the sample after it has arrived (or it
  // falls on the last one), j down <= (n_in - 1) up.
  const Eigen::Index end = (n_in_ - 1) * up_ / down_ + 1;
  Eigen::MatrixXd y(end - next_out_, channels_);
  for (Eigen::Index i = 0; next_out_ < end; ++next_out_, ++i) {
    const Eigen::Index t = next_out_ * down_, k = t / up_, r = t - k * up_;
    const double f = static_cast<double>(r) / static_cast<double>(up_);
    for (int c = 0; c < channels_; ++c) {
      const double a = k >= n0 ? x(k - n0, c) : prev_(c);  // prev_: input sample n0 - 1
      y(i, c) = r == 0 ? a : a + f * (x(k + 1 - n0, c) - a);
    }
  }
  prev2_ = n >= 2 ? Eigen::RowVectorXd(x.row(n - 2)) : prev_;
  prev_ = x.row(n - 1);
  return y;
}

Eigen::MatrixXd LinearRateResampler::finish() {
  if (finished_) return Eigen::MatrixXd(0, channels_);
  finished_ = true;
  const Eigen::Index total = resample_length(n_in_, up_, down_);
  Eigen::MatrixXd y(std::max<Eigen::Index>(0, total - next_out_), channels_);
  // The outputs past the last input sample: along its last step (held if there was one sample).
  const Eigen::RowVectorXd step =
      n_in_ >= 2 ? Eigen::RowVectorXd(prev_ - prev2_) : Eigen::RowVectorXd::Zero(channels_);
  for (Eigen::Index i = 0; next_out_ < total; ++next_out_, ++i) {
    const Eigen::Index t = next_out_ * down_;
    const double f = static_cast<double>(t - (n_in_ - 1) * up_) / static_cast<double>(up_);
    y.row(i) = prev_ + f * step;
  }
  return y;
}

ValidityRateResampler::ValidityRateResampler(long up, long down, int channels,
                                             const ResampleOptions& o)
    : channels_(channels), invalid_(static_cast<std::size_t>(channels)) {
  if (up < 1 || down < 1) throw UsageError("up and down must be >= 1");
  const long g = std::gcd(up, down);
  up_ = up / g, down_ = down / g;
  // The half-length PolyphaseResampler's filter has (resample_filter); none for the identity,
  // which copies its input.
  half_ = up_ == 1 && down_ == 1 ? 0
          : o.half_length >= 0   ? o.half_length
                                 : 10 * std::max(up_, down_);
}

Eigen::MatrixXd ValidityRateResampler::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (finished_) throw DataError("ValidityRateResampler: push after finish");
  if (x.cols() != channels_) throw DataError("ValidityRateResampler: wrong number of channels");
  for (int c = 0; c < channels_; ++c)
    for (Eigen::Index i = 0; i < x.rows(); ++i)
      if (!stage::is_valid(x(i, c))) invalid_[static_cast<std::size_t>(c)].push_back(n_in_ + i);
  n_in_ += x.rows();
  // Output j is decided once its last input sample, floor((j down + half) / up), has come.
  const Eigen::Index t = n_in_ * up_ - half_;  // j down < t
  return emit(t > 0 ? (t - 1) / down_ + 1 : 0);
}

Eigen::MatrixXd ValidityRateResampler::finish() {
  if (finished_) return Eigen::MatrixXd(0, channels_);
  finished_ = true;
  return emit(resample_length(n_in_, up_, down_));
}

Eigen::MatrixXd ValidityRateResampler::emit(Eigen::Index end) {
  Eigen::MatrixXd y(std::max<Eigen::Index>(0, end - next_out_), channels_);
  for (Eigen::Index i = 0; next_out_ < end; ++next_out_, ++i) {
    const Eigen::Index t = next_out_ * down_;
    const Eigen::Index kmin = -floor_div(half_ - t, up_), kmax = floor_div(t + half_, up_);
    const bool inside = kmin >= 0 && kmax < n_in_;
    for (int c = 0; c < channels_; ++c) {
      auto& bad = invalid_[static_cast<std::size_t>(c)];
      while (!bad.empty() && bad.front() < kmin) bad.pop_front();
      y(i, c) = inside && (bad.empty() || bad.front() > kmax) ? 1.0 : 0.0;
    }
  }
  return y;
}

}  // namespace rtw::dsp
