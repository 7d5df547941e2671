// The IEPE accelerometer of rtw-synth(1): high-passes, 1/f and white noise, clipping.
#include "rtw/synth/sensor.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <vector>

#include "rtw/synth/synth.hpp"

namespace rtw::synth {

namespace {

constexpr double kPi = std::numbers::pi;

PoleZeroSection make_section(double f_zero, double f_pole, double rate) {
  const double kz = 1 / std::tan(kPi * f_zero / rate), kp = 1 / std::tan(kPi * f_pole / rate);
  return {(1 + kz) / (1 + kp), (1 - kz) / (1 + kp), (1 - kp) / (1 + kp)};
}

// The cascade's corners: poles p_k = f_lowest r^k, zeros at p_k sqrt(r), r = 10^(1/m), while the
// zero stays below flicker_top_factor * flicker_corner (and below a quarter of the rate, where
// the bilinear warping is still small). Alternating poles and zeros spaced evenly in log f give
// an average slope of -10 dB per decade in power (Radeka 1969, lumped-parameter 1/f networks).
struct Corners {
  std::vector<double> poles, zeros;
};
Corners corners(const IepeSensor& s, double rate) {
  Corners c;
  const double r = std::pow(10.0, 1.0 / s.sections_per_decade);
  const double top = s.flicker_top(rate);
  for (double p = s.flicker_lowest; p * std::sqrt(r) <= top; p *= r) {
    c.poles.push_back(p);
    c.zeros.push_back(p * std::sqrt(r));
  }
  return c;
}

// The analog cascade's |H(f)|^2 f averaged over one decade in the middle of its span (log-spaced
// samples over whole ripple periods): the constant C of |H|^2 ~ C / f. The white input density
// flicker_level / C then gives the model's flicker_level / f.
double input_density(const IepeSensor& s, const Corners& c) {
  const double centre = std::sqrt(c.poles.front() * c.zeros.back());
  const int samples = 600;
  double sum = 0;
  for (int i = 0; i < samples; ++i) {
    const double f = centre * std::pow(10.0, -0.5 + (i + 0.5) / samples);
    double g = f;
    for (std::size_t k = 0; k < c.poles.size(); ++k)
      g *= (1 + std::pow(f / c.zeros[k], 2)) / (1 + std::pow(f / c.poles[k], 2));
    sum += g;
  }
  return s.flicker_level() / (sum / samples);
}

}  // namespace

std::string to_string(SensorModel m) {
  return m == SensorModel::ideal ? "ideal" : "iepe";
}

double IepeSensor::sensor_highpass() const {
  return 1 / (2 * kPi * discharge_time_constant);
}

double IepeSensor::sensor_white() const {
  const double rms = broadband_noise * kStandardGravity;
  const double band = noise_band_high - noise_band_low +
                      flicker_corner * std::log(noise_band_high / noise_band_low);
  return rms * rms / band;
}

double IepeSensor::daq_white() const {
  const double a = daq_noise_density / sensitivity * kStandardGravity;  // m/s^2 per sqrt(Hz)
  return a * a;
}

double IepeSensor::flicker_top(double rate) const {
  return std::min(flicker_top_factor * flicker_corner, 0.25 * rate);
}

std::string IepeSensor::describe(double rate) const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "iepe sensitivity=%gV/g range=%gg highpass=%.6gHz,%gHz(first order: sensor "
                "RC %gs, acquisition coupling) noise=%.6g(1+%gHz/f)+%.6g(m/s^2)^2/Hz "
                "(sensor %gg rms %g-%gHz; acquisition %gV/rtHz) flicker=pole-zero cascade "
                "%g-%gHz %d/decade",
                sensitivity, range, sensor_highpass(), daq_coupling, discharge_time_constant,
                sensor_white(), flicker_corner, daq_white(), broadband_noise, noise_band_low,
                noise_band_high, daq_noise_density, flicker_lowest, flicker_top(rate),
                sections_per_decade);
  return buf;
}

FirstOrderHighPass::FirstOrderHighPass(double cutoff, double rate) {
  const double k = 1 / std::tan(kPi * cutoff / rate);
  b0_ = k / (1 + k);
  a1_ = (1 - k) / (1 + k);
}

double FirstOrderHighPass::step(double x) {
  const double y = b0_ * (x - x1_) - a1_ * y1_;
  x1_ = x, y1_ = y;
  return y;
}

void FirstOrderHighPass::settle(double x0) {
  x1_ = x0, y1_ = 0;
}

Eigen::VectorXd highpass_first_order(const Eigen::VectorXd& x, double cutoff, double rate) {
  FirstOrderHighPass h(cutoff, rate);
  if (x.size()) h.settle(x[0]);
  Eigen::VectorXd y(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) y[i] = h.step(x[i]);
  return y;
}

double flicker_cascade_psd(const IepeSensor& s, double f, double rate) {
  const Corners c = corners(s, rate);
  const std::complex<double> z1 = std::polar(1.0, -2 * kPi * f / rate);  // z^-1
  double g = input_density(s, c);
  for (std::size_t k = 0; k < c.poles.size(); ++k) {
    const PoleZeroSection q = make_section(c.zeros[k], c.poles[k], rate);
    g *= std::norm((q.b0 + q.b1 * z1) / (1.0 + q.a1 * z1));
  }
  return g;
}

FlickerNoise::FlickerNoise(const IepeSensor& s, double rate, Rng& rng)
    : rng_(rng), coupling_(s.daq_coupling, rate) {
  const Corners c = corners(s, rate);
  for (std::size_t k = 0; k < c.poles.size(); ++k)
    cascade_.push_back(make_section(c.zeros[k], c.poles[k], rate));
  // White input of one-sided density S_in: variance S_in rate / 2 per sample.
  sigma_ = std::sqrt(input_density(s, c) * rate / 2);
  const double tau = 1 / (2 * kPi * std::min(s.flicker_lowest, s.daq_coupling));
  const auto warm = static_cast<Eigen::Index>(std::ceil(5 * tau * rate));
  for (Eigen::Index i = 0; i < warm; ++i) next();
}

double FlickerNoise::next() {
  double v = sigma_ * rng_.normal();
  for (auto& q : cascade_) v = q.step(v);
  return coupling_.step(v);
}

Eigen::VectorXd flicker_noise(const IepeSensor& s, Eigen::Index n, double rate, Rng& rng) {
  FlickerNoise noise(s, rate, rng);
  Eigen::VectorXd out(n);
  for (Eigen::Index i = 0; i < n; ++i) out[i] = noise.next();
  return out;
}

IepeRecorder::IepeRecorder(const IepeSensor& s, double rate, Rng& rng_white, Rng& rng_flicker)
    : flicker_(s, rate, rng_flicker),
      sensor_(s.sensor_highpass(), rate),
      coupling_(s.daq_coupling, rate),
      rng_white_(rng_white),
      // The sensor's white noise is added after the coupling together with the acquisition's:
      // its share below 0.1 Hz is 1e-5 of the white power, not worth a second warm-up.
      sigma_(std::sqrt((s.sensor_white() + s.daq_white()) * rate / 2)),
      clip_(s.range_ms2()) {}

double IepeRecorder::step(double signal) {
  if (first_) sensor_.settle(signal), first_ = false;
  const double v =
      coupling_.step(sensor_.step(signal)) + flicker_.next() + sigma_ * rng_white_.normal();
  return std::clamp(v, -clip_, clip_);
}

Eigen::VectorXd iepe_record(const IepeSensor& s, const Eigen::VectorXd& signal, double rate,
                            Rng& rng_white, Rng& rng_flicker) {
  IepeRecorder rec(s, rate, rng_white, rng_flicker);
  Eigen::VectorXd y(signal.size());
  for (Eigen::Index i = 0; i < signal.size(); ++i) y[i] = rec.step(signal[i]);
  return y;
}

SensorLowpass::SensorLowpass(double cutoff, double rate) {
  const double k = std::tan(kPi * cutoff / rate), q = std::sqrt(0.5);
  const double norm = 1 / (1 + k / q + k * k);
  b0_ = k * k * norm, b1_ = 2 * b0_, b2_ = b0_;
  a1_ = 2 * (k * k - 1) * norm, a2_ = (1 - k / q + k * k) * norm;
}

double SensorLowpass::step(double x) {
  if (first_) x1_ = x2_ = y1_ = y2_ = x, first_ = false;  // start settled
  const double v = b0_ * x + b1_ * x1_ + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
  x2_ = x1_, x1_ = x, y2_ = y1_, y1_ = v;
  return v;
}

// Second-order Butterworth low-pass (bilinear transform, prewarped), run forwards only: a sensor
// is causal.
Eigen::VectorXd sensor_lowpass(const Eigen::VectorXd& x, double cutoff, double rate) {
  SensorLowpass lp(cutoff, rate);
  Eigen::VectorXd y(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) y[i] = lp.step(x[i]);
  return y;
}

}  // namespace rtw::synth
