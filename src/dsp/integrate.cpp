// Trapezoidal integration with a zero-phase drift high-pass, whole and streamed
// (rtw/dsp/integrate.hpp).
#include "rtw/dsp/integrate.hpp"

#include <cmath>
#include <numbers>

#include "rtw/dsp/fir.hpp"
#include "rtw/error.hpp"

namespace rtw::dsp {

double default_drift_cutoff(Domain d, IntegrationMethod m) {
  const double trapezoid = d == Domain::time ? 1.0 : 0.3;
  return m == IntegrationMethod::trapezoid ? trapezoid : trapezoid / 4;
}

Eigen::VectorXd cumulative_trapezoid(Eigen::Ref<const Eigen::VectorXd> x, double rate) {
  Eigen::VectorXd y(x.size());
  if (x.size() == 0) return y;
  const double dx = 1.0 / rate;
  y(0) = 0;
  double sum = 0;
  // SciPy: cumsum(d * (y[1:] + y[:-1]) / 2.0), the same operations in the same order.
  for (Eigen::Index i = 1; i < x.size(); ++i) y(i) = sum += dx * (x(i) + x(i - 1)) / 2.0;
  return y;
}

Sos drift_highpass(double rate, Domain d, const IntegrateOptions& o) {
  const double fc = o.cutoff < 0 ? default_drift_cutoff(d, o.method) : o.cutoff;
  if (fc == 0) return Sos(0, 6);
  return design_butterworth(o.order, BandType::highpass, {fc}, rate);
}

Eigen::VectorXd integrate(Eigen::Ref<const Eigen::VectorXd> x, double rate, Domain d,
                          const IntegrateOptions& o) {
  if (o.times < 1 || o.times > 2) throw UsageError("--times must be 1 or 2");
  if (!o.sensor.ideal())
    throw UsageError("the trapezoid method does not deconvolve a sensor: use --method spectral");
  const Sos hp = drift_highpass(rate, d, o);
  Eigen::VectorXd y = x;
  for (int t = 0; t < o.times; ++t) {
    y = cumulative_trapezoid(y, rate);
    if (hp.rows()) y = filtfilt(hp, y, o.pad);
  }
  return y;
}

std::string integrated_unit(const std::string& unit, const std::string& u) {
  auto ends = [&](const std::string& suffix) {
    return unit.size() > suffix.size() &&
           unit.compare(unit.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  for (const std::string& sq : {"/" + u + "^2", "/" + u + "2"})
    if (ends(sq)) return unit.substr(0, unit.size() - sq.size()) + "/" + u;
  if (ends("/" + u)) return unit.substr(0, unit.size() - u.size() - 1);
  if (unit == "-" || unit.empty()) return u;
  return unit + "*" + u;
}

Integrator::Integrator(double rate, Domain d, int channels, const IntegrateOptions& o, int threads)
    : dx_(1.0 / rate), channels_(channels) {
  if (o.times < 1 || o.times > 2) throw UsageError("--times must be 1 or 2");
  // The trapezoid's high-passes run in the time domain: 1 / H(f) has no such form short of a
  // causal inverse, whose pole at 0 the zero-phase high-pass would then have to undo.
  if (!o.sensor.ideal())
    throw UsageError("the trapezoid method does not deconvolve a sensor: use --method spectral");
  const Sos hp = drift_highpass(rate, d, o);
  passes_.resize(o.times);
  // The passes' filters run one after the other: one set of lane buffers serves them all.
  auto workspace = std::make_shared<ZeroPhaseFilter::Workspace>();
  for (auto& s : passes_) {
    s.last = s.sum = Eigen::VectorXd::Zero(channels);
    if (hp.rows()) {
      ZeroPhaseFilter::Options zo;
      zo.pad = o.pad;
      zo.threads = threads;
      zo.workspace = workspace;
      s.hp = std::make_unique<ZeroPhaseFilter>(hp, channels, zo);
    }
  }
}

Eigen::MatrixXd Integrator::feed(std::size_t k, Eigen::MatrixXd x, bool final) {
  if (k == passes_.size()) return x;
  Pass& s = passes_[k];
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (int c = 0; c < channels_; ++c) {
      const double v = x(i, c);
      if (s.started) s.sum(c) += dx_ * (v + s.last(c)) / 2.0;
      s.last(c) = v;
      x(i, c) = s.sum(c);
    }
    s.started = true;
  }
  if (!s.hp) return feed(k + 1, std::move(x), final);
  // What the high-pass has ready goes on to the next pass before its tail is asked for, and
  // each input is released as soon as it is filtered: at most one burst is held per pass.
  Eigen::MatrixXd ready = s.hp->push(x);
  x.resize(0, channels_);
  Eigen::MatrixXd y = feed(k + 1, std::move(ready), false);
  if (!final) return y;
  Eigen::MatrixXd tail = feed(k + 1, s.hp->finish(), true);
  if (y.rows() == 0) return tail;
  Eigen::MatrixXd all(y.rows() + tail.rows(), channels_);
  all << y, tail;
  return all;
}

Eigen::MatrixXd Integrator::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  return feed(0, x, false);
}

Eigen::MatrixXd Integrator::finish() {
  return feed(0, Eigen::MatrixXd(0, channels_), true);
}

std::complex<double> spectral_response(double f, double cutoff, const IntegrateOptions& o) {
  if (f == 0) return 0;
  const double r2n = std::pow(f / cutoff, 2 * o.order);
  const double hp = std::pow(r2n / (1 + r2n), o.times);
  const std::complex<double> h =
      hp * std::pow(std::complex<double>(0, -1 / (2 * std::numbers::pi * f)), o.times);
  return o.sensor.ideal() ? h : h / o.sensor.at(f);
}

int spectral_taps(double rate, double cutoff) {
  const double want = std::ceil(8 * rate / cutoff);
  if (!(want < (1 << 26)))
    throw UsageError("the drift high-pass cut-off is too low for the spectral integrator");
  int n = 2;
  while (n < want) n *= 2;
  return n;
}

std::unique_ptr<stage::Kernel> spectral_integrator(double rate, Domain d, int channels,
                                                   const IntegrateOptions& o) {
  if (o.times < 1 || o.times > 2) throw UsageError("--times must be 1 or 2");
  const double fc = o.cutoff < 0 ? default_drift_cutoff(d, o.method) : o.cutoff;
  if (fc == 0)
    throw UsageError(
        "the spectral integrator needs a drift high-pass (--highpass > 0), "
        "or use --method trapezoid");
  if (!(fc < rate / 2)) throw UsageError("the drift high-pass cut-off must be below Nyquist");
  if (d == Domain::space && !o.sensor.ideal())
    throw DataError(
        "the sensor's response is in time (Hz): deconvolve it on the time-domain stream");
  const int n = spectral_taps(rate, fc);
  Eigen::VectorXcd h(n / 2 + 1);
  for (int k = 0; k < n / 2; ++k) h[k] = spectral_response(k * rate / n, fc, o);
  h[n / 2] = 0;  // the Nyquist bin of a real FIR cannot hold an imaginary response
  return std::make_unique<OverlapSave>(centred_taps(h, n), n / 2, channels);
}

CentralDifference::CentralDifference(double rate, int times, int channels)
    : rate_(rate), times_(times), carry_(0, channels) {
  if (times < 1 || times > 2) throw UsageError("--times must be 1 or 2");
  if (!(rate > 0)) throw UsageError("the rate must be positive");
}

Eigen::MatrixXd CentralDifference::centres(const Eigen::MatrixXd& b) const {
  const Eigen::Index n = std::max<Eigen::Index>(0, b.rows() - 2);
  if (times_ == 1) return (b.bottomRows(n) - b.topRows(n)) * (rate_ / 2);
  return (b.bottomRows(n) - 2 * b.middleRows(1, n) + b.topRows(n)) * (rate_ * rate_);
}

Eigen::MatrixXd CentralDifference::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  Eigen::MatrixXd b(carry_.rows() + x.rows() + (started_ ? 0 : 1), x.cols());
  if (!started_) {
    if (carry_.rows() + x.rows() < 2) {
      carry_.conservativeResize(carry_.rows() + x.rows(), Eigen::NoChange);
      carry_.bottomRows(x.rows()) = x;
      return Eigen::MatrixXd(0, x.cols());
    }
    b.bottomRows(b.rows() - 1) << carry_, x;
    b.row(0) = 2 * b.row(1) - b.row(2);  // odd reflection before the first frame
    started_ = true;
  } else {
    b << carry_, x;
  }
  carry_ = b.bottomRows(2);
  return centres(b);
}

Eigen::MatrixXd CentralDifference::finish() {
  if (!started_) return Eigen::MatrixXd::Zero(carry_.rows(), carry_.cols());  // 0 or 1 frame
  Eigen::MatrixXd b(3, carry_.cols());
  b << carry_, 2 * carry_.row(1) - carry_.row(0);  // odd reflection after the last frame
  return centres(b);
}

std::string differentiated_unit(const std::string& unit, const std::string& u) {
  auto ends = [&](const std::string& suffix) {
    return unit.size() > suffix.size() &&
           unit.compare(unit.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends("*" + u)) return unit.substr(0, unit.size() - u.size() - 1);
  if (ends("/" + u)) return unit + "^2";
  if (unit == "-" || unit.empty()) return "1/" + u;
  return unit + "/" + u;
}

}  // namespace rtw::dsp
