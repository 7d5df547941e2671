// The axle-box accelerometer of rtw-synth(1): an IEPE (ICP) sensor with its analog high-passes,
// its 1/f (flicker) and white noise and the white noise of the data acquisition, or today's
// ideal sensor (white noise only, no high-pass) that reproduces earlier data sets bit for bit.
// Every figure and its datasheet is in man/rtw-synth.1, section THE SENSORS.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace rtw::synth {

class Rng;

// Which accelerometer rtw-synth simulates (--sensor).
enum class SensorModel { iepe, ideal };
std::string to_string(SensorModel m);

constexpr double kStandardGravity = 9.80665;  // m/s^2 per g

// A high-range IEPE accelerometer on a data acquisition input with AC coupling. The defaults are
// datasheet values (rtw-synth(1)): the sensor is of the class of the Dytran 3089A (10 mV/g,
// +-500 g, 1-10 000 Hz +-10 %, resonance > 50 kHz, 0.0014 g rms electrical noise floor,
// discharge time constant 0.3-0.6 s); the time constant 0.5 s is the Dytran 3049E's (-3 dB at
// 0.16 / RC = 0.32 Hz); the acquisition is a Beckhoff ELM3602 IEPE input (noise density
// < 2.55 uV/sqrt(Hz) at 1 kHz in its 0..20 V IEPE range, AC coupling selectable 0.1 Hz).
struct IepeSensor {
  double sensitivity = 10e-3;            // V/g
  double range = 500;                    // g peak: the output clips there
  double broadband_noise = 0.0014;       // g rms of the sensor's own noise over the band below
  double noise_band_low = 1;             // Hz
  double noise_band_high = 10000;        // Hz
  double discharge_time_constant = 0.5;  // s: the sensor's first-order high-pass, 1 / (2 pi RC)
  double flicker_corner = 5.5;           // Hz, where the sensor's 1/f noise equals its white noise
  double daq_noise_density = 2.55e-6;    // V/sqrt(Hz), white
  double daq_coupling = 0.1;             // Hz, the acquisition's first-order AC coupling
  // The 1/f synthesis: a cascade of first-order pole-zero sections, poles from flicker_lowest
  // upwards, sections_per_decade of them per decade, up to flicker_top_factor * flicker_corner.
  double flicker_lowest = 0.01;  // Hz, far below both high-passes, so its flattening is unseen
  double flicker_top_factor = 100;
  int sections_per_decade = 3;

  double sensor_highpass() const;  // Hz, -3 dB of the sensor: 1 / (2 pi discharge_time_constant)
  double range_ms2() const { return range * kStandardGravity; }
  // One-sided densities in (m/s^2)^2/Hz. The sensor's noise is S_s (1 + f_c / f), S_s chosen so
  // that its integral over [noise_band_low, noise_band_high] is broadband_noise^2.
  double sensor_white() const;
  double daq_white() const;  // (daq_noise_density / sensitivity)^2 in (m/s^2)^2/Hz
  double flicker_level() const { return sensor_white() * flicker_corner; }  // S_f(f) = this / f
  // Hz, where the 1/f cascade ends: flicker_top_factor * flicker_corner, at most a quarter of
  // the rate (above it the 1/f part stays at its level there, below 1 % of the white).
  double flicker_top(double rate) const;
  std::string describe(double rate) const;  // one line for the synth_sensor header key
};

// A first-order analog high-pass H(s) = s / (s + 2 pi fc) run causally (bilinear transform
// prewarped at fc), as the sensor's RC and the acquisition's coupling capacitor act on the
// signal. Started settled: a constant input gives zero output from the first sample.
class FirstOrderHighPass {
 public:
  FirstOrderHighPass(double cutoff, double rate);
  double step(double x);
  void settle(double x0);  // the state of an input that has been x0 forever

 private:
  double b0_ = 1, a1_ = 0, x1_ = 0, y1_ = 0;
};
Eigen::VectorXd highpass_first_order(const Eigen::VectorXd& x, double cutoff, double rate);

// One first-order pole-zero section (1 + s / wz) / (1 + s / wp), bilinear, prewarped at both
// corners: unit gain at DC, wp / wz at high frequencies.
struct PoleZeroSection {
  double b0, b1, a1;
  double x1 = 0, y1 = 0;
  double step(double x) {
    const double y = b0 * x + b1 * x1 - a1 * y1;
    x1 = x, y1 = y;
    return y;
  }
};

// flicker_noise one sample at a time (the warm-up is run by the constructor); draws from rng,
// which must outlive it.
class FlickerNoise {
 public:
  FlickerNoise(const IepeSensor& s, double rate, Rng& rng);
  double next();

 private:
  Rng& rng_;
  std::vector<PoleZeroSection> cascade_;
  FirstOrderHighPass coupling_;
  double sigma_ = 0;
};

// The sensor's 1/f noise as recorded: white N(0, 1) draws of `rng` shaped by the pole-zero
// cascade of IepeSensor (density flicker_level() / f from a few times flicker_lowest to below
// flicker_top_factor * flicker_corner), then through the acquisition's AC coupling; run through
// a warm-up of five times the longest time constant first, so that the n samples returned are
// stationary, as from a sensor that was switched on long before the journey.
Eigen::VectorXd flicker_noise(const IepeSensor& s, Eigen::Index n, double rate, Rng& rng);

// The exact squared gain of the 1/f cascade (before the AC coupling) at frequency f, times the
// density of its white input: the discrete model the generator realises (for tests).
double flicker_cascade_psd(const IepeSensor& s, double f, double rate);

// The recorded ABA of the IEPE chain for a signal already through the sensor's low-pass:
// HP_acquisition(HP_sensor(signal) + sensor 1/f noise) + white noise, clipped at +-range.
// The white noise takes exactly n draws rng_white.normal() in order (the same draws as the ideal
// sensor's, so the rest of a journey's random stream is unchanged); the 1/f noise comes from its
// own stream rng_flicker.
Eigen::VectorXd iepe_record(const IepeSensor& s, const Eigen::VectorXd& signal, double rate,
                            Rng& rng_white, Rng& rng_flicker);

// iepe_record one sample at a time, its filters' states carried (settled at the first sample):
// the same samples whatever the blocks. Both generators must outlive it.
class IepeRecorder {
 public:
  IepeRecorder(const IepeSensor& s, double rate, Rng& rng_white, Rng& rng_flicker);
  double step(double signal);

 private:
  FlickerNoise flicker_;
  FirstOrderHighPass sensor_, coupling_;
  Rng& rng_white_;
  double sigma_, clip_;
  bool first_ = true;
};

// The sensor's second-order Butterworth low-pass (bilinear, prewarped) one sample at a time,
// started settled at the first sample.
class SensorLowpass {
 public:
  SensorLowpass(double cutoff, double rate);
  double step(double x);

 private:
  double b0_, b1_, b2_, a1_, a2_, x1_ = 0, x2_ = 0, y1_ = 0, y2_ = 0;
  bool first_ = true;
};

}  // namespace rtw::synth
