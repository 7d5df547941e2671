// rtw-synth: synthetic journeys over a track segment with a known truth (rtw-synth(1)).
// The world simulated here is deliberately richer than the quarter car of the paper (eq. 1-6):
// nonlinear Hertzian contact, a flexible track with sleeper-periodic support, wheel
// out-of-roundness, a sensor with noise, bias, low-pass and a drive-train tone, and
// georeferencing that must be aligned. Every default is documented in man/rtw-synth.1.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtw/dsp/sensor.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/synth/sensor.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::synth {

// Deterministic random numbers (SplitMix64 seeding a xoshiro256**), identical on every platform
// and standard library, seeded from (seed, stream, index): never from time or thread order.
class Rng {
 public:
  Rng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index = 0);
  std::uint64_t next();
  double uniform();                      // [0, 1)
  double uniform(double lo, double hi);  // [lo, hi)
  double normal();                       // N(0, 1), Box-Muller
  int poisson_like(double mean);         // round(mean) +- 1, at least 0 (small counts)

 private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

// ---- Track spectra -------------------------------------------------------------------------
enum class TrackClass { low, high };

// German vertical track spectrum, one-sided in W (rad/m):
// S(W) = A_v W_c^2 / ((W^2 + W_r^2)(W^2 + W_c^2)) [m^2 / (rad/m)].
struct GermanSpectrum {
  double a_v = 4.032e-7;  // m rad; 1.080e-6 for a high disturbance
  double w_c = 0.8246;    // rad/m
  double w_r = 0.0206;    // rad/m
  double operator()(double w) const;
  static GermanSpectrum of(TrackClass c);
};

// ISO 3095 rail roughness limit: third-octave band centre wavelengths (m) from 0.4 m down to
// 3.15 mm, and the levels in dB re 1 um.
const std::vector<double>& iso3095_wavelengths();
const std::vector<double>& iso3095_levels();

// ---- Profiles ------------------------------------------------------------------------------
// A profile sampled every dx metres from x0: value(i) at x0 + i dx.
struct Grid {
  double x0 = 0, dx = 5e-4;
  Eigen::Index n = 0;
  double x(Eigen::Index i) const { return x0 + dx * static_cast<double>(i); }
};

// Cubic (Catmull-Rom) interpolation of samples on a grid, constant beyond the ends. C1, so the
// integrator sees a smooth input.
double interpolate(const Grid& g, const Eigen::VectorXd& v, double x);

// Random-phase harmonic synthesis (inverse FFT) of the German spectrum on `grid` for the
// wavelengths [lambda_min, lambda_max]. Left gets random phases; right shares them with a
// wrapped-normal phase perturbation of variance -ln(gamma^2(W)), so the left-right coherence is
// gamma^2(W) = exp(-(W / w0)^2) with w0 = 2 pi / coherence_wavelength.
struct IrregularityPair {
  Eigen::VectorXd left, right;
};
IrregularityPair irregularity(const Grid& grid, const GermanSpectrum& s, double lambda_min,
                              double lambda_max, double coherence_wavelength, Rng& rng);

// Random-phase synthesis of one rail's roughness: each ISO 3095 third-octave band b gets the rms
// 1e-6 * 10^((L_b + offset_db) / 20) m, spread evenly over the FFT bins inside the band.
Eigen::VectorXd roughness(const Grid& grid, double offset_db, Rng& rng);

enum class DefectKind { weld, dipped_joint, squat, corrugation };
std::string to_string(DefectKind k);

struct Defect {
  int rail = 0;  // 0 left, 1 right
  DefectKind kind = DefectKind::weld;
  double position = 0;    // m, centre
  double length = 0;      // m
  double depth = 0;       // m, positive below the rail surface (a dip), negative a bump;
                          // the amplitude for a corrugation patch
  double wavelength = 0;  // m, corrugation only
  // The defect's contribution to the profile height at x (m, upward positive).
  double height(double x) const;
};

// Defects at random, non-overlapping positions inside [lo, hi] for one rail.
std::vector<Defect> random_defects(int rail, double lo, double hi, Rng& rng);
// Sum of the defects' heights on the grid.
Eigen::VectorXd defect_profile(const Grid& grid, const std::vector<Defect>& defects);

// ---- Vehicle-track model -------------------------------------------------------------------
// One wheel of the shunter on one rail: axle frame (sprung) m_s on the primary suspension over
// the wheel (unsprung) m_w, Hertzian contact to a rail mass m_r on a pad over a sleeper mass
// m_sl on ballast. Displacements are deviations from the static state, upward positive.
struct VehicleTrackParams {
  double m_s = 8000;             // kg, axle frame + body share per wheel
  double m_w = 2250;             // kg, unsprung mass per wheel
  double k_p = 2.0e6;            // N/m, primary suspension
  double c_p = 33e3;             // N s/m
  double c_h = 8.5e10;           // N/m^1.5, Hertz constant: F = c_h d^1.5
  double m_r = 120;              // kg, rail mass participating under the wheel (about 2 m of rail)
  double k_pad = 200e6;          // N/m
  double c_pad = 28e3;           // N s/m
  double m_sl = 140;             // kg, half sleeper
  double k_b = 40e6;             // N/m, ballast
  double c_b = 47e3;             // N s/m
  double sleeper_spacing = 0.6;  // m
  double support_variation = 0.15;  // relative pad stiffness variation over a sleeper bay
  double g = 9.81;
  bool hertzian = true;  // false: linear spring k_lin() about the static load, no loss of contact
  bool flexible_track = true;  // false: rigid rail (the quarter car of eq. 1-6)

  double static_load() const { return (m_s + m_w) * g; }
  double static_deflection() const;  // (W / c_h)^(2/3)
  double k_lin() const;              // dF/dd at the static load: 1.5 c_h d0^0.5
};

// Integrator settings (CVODE BDF, dense analytic Jacobian).
struct IntegratorSettings {
  double rtol = 1e-5;
  double atol_displacement = 1e-9;  // m
  double atol_velocity = 1e-6;      // m/s
  double max_step_samples = 4;      // max step in output samples
};

// Simulates the axle-box (wheel) vertical acceleration at the output samples t_i = i / rate,
// for a wheel whose contact point is at position[i] (m along the track; linear in between) and
// whose effective input profile (rail height plus wheel out-of-roundness, m, upward) is
// input(x, t), x the contact position and t the time (s). Starts in the static equilibrium at
// position[0]. lost_contact_samples counts samples with a contact force <= 0 (in the linear
// contact: where the wheel would have lifted). Throws DataError if CVODE fails.
struct SimulationResult {
  Eigen::VectorXd aba;            // m/s^2
  Eigen::VectorXd contact_force;  // N
  long steps = 0;
  long lost_contact_samples = 0;
};
// A journey's contact positions by sample index for the integrator: the whole journey, or the
// window [first, first + size) of a long one that slides forward as it is generated.
struct PositionWindow {
  const double* data = nullptr;
  Eigen::Index first = 0, size = 0;
  Eigen::Index total = std::numeric_limits<Eigen::Index>::max();  // samples, once known
};
// Sample i of the window, and its value at time t (s) at `rate`: linear between samples,
// constant beyond the ends (samples 0 and total - 1). WheelSimulator's contact position, and
// the distance a wheel has rolled from a window kept beside it. A request outside the window is
// clamped to it and counted in `missed`.
double window_sample(const PositionWindow& w, Eigen::Index i, long& missed);
double window_at(const PositionWindow& w, double rate, double t, long& missed);

// simulate_wheel one sample at a time, with the integrator's state carried: the same samples
// whatever the blocks the caller takes them in. The window must hold sample 0 at construction
// and, at each next(), the samples from the previous one to a few past the current one
// (CVODE evaluates up to one step, at most max_step_samples, ahead).
class WheelSimulator {
 public:
  struct Sample {
    double aba, contact_force;
  };
  WheelSimulator(const VehicleTrackParams& p, const IntegratorSettings& s, double rate,
                 const PositionWindow& position, std::function<double(double x, double t)> input);
  ~WheelSimulator();
  WheelSimulator(const WheelSimulator&) = delete;
  WheelSimulator& operator=(const WheelSimulator&) = delete;
  Sample next();  // sample 0 (the static state), 1, 2, ...
  long steps() const;
  long missed() const;  // position requests outside the window (a caller's bug if not 0)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
SimulationResult simulate_wheel(const VehicleTrackParams& p, const IntegratorSettings& s,
                                double rate, const Eigen::VectorXd& position,
                                const std::function<double(double x, double t)>& input);

// ---- Journeys ------------------------------------------------------------------------------
struct SpeedPlan {
  double cruise = 6.94;            // m/s
  double accel = 0.8;              // m/s^2 start-up
  double decel = 1.0;              // m/s^2 braking
  double fluctuation = 0.03;       // relative amplitude of the slow speed fluctuation
  double fluctuation_period = 20;  // s
  double phase = 0;                // rad
  double standstill = 0.5;         // s at rest before and after
};
// The driver of plan_motion, one sample at a time: from rest, follows the plan's fluctuating
// target with limited acceleration and jerk, and brakes at plan.decel so as to stop at `total`.
class Driver {
 public:
  Driver(const SpeedPlan& plan, double total, double rate);
  bool step();  // advances one sample; false once it has braked to rest
  double distance() const { return dist_; }
  double speed() const { return speed_; }

 private:
  SpeedPlan plan_;
  double total_, dt_, dist_ = 0, speed_ = 0, acc_ = 0, t_ = 0;
  bool braking_ = false;
};
// Distance-time history sampled at `rate`: distance travelled (m, monotonic) and speed (m/s).
struct Motion {
  Eigen::VectorXd distance, speed;
};
Motion plan_motion(const SpeedPlan& plan, double total_distance, double rate);
// The run-in distance a plan needs before reaching cruise speed (with margin).
double run_in_distance(const SpeedPlan& plan);
double run_out_distance(const SpeedPlan& plan);

// The parts of the sensor shared by both models; noise and bias are the ideal sensor's (the IEPE
// sensor's noise is in IepeSensor, and its AC coupling removes any bias).
struct SensorParams {
  double noise = 0.2;            // m/s^2 rms, white (ideal sensor)
  double bias_sigma = 0.05;      // m/s^2, per sensor
  double lowpass = 5000;         // Hz, 2nd-order Butterworth (capped at 0.4 rate)
  double tone_amplitude = 0.4;   // m/s^2, drive-train gear mesh tone
  double gear_teeth = 70;        // tone frequency = teeth * wheel revolutions per second
  double wheel_radius = 0.5;     // m
  double oor_amplitude = 20e-6;  // m, first harmonic; harmonic n has oor_amplitude / n
  int oor_harmonics = 12;
  bool enabled = true;  // false: the clean model acceleration
};

// The sensor's second-order Butterworth low-pass (bilinear transform, prewarped), causal, started
// settled at the first sample.
Eigen::VectorXd sensor_lowpass(const Eigen::VectorXd& x, double cutoff, double rate);

// ---- The data set --------------------------------------------------------------------------
struct SynthOptions {
  std::uint64_t seed = 1;
  double length = 100;  // m
  int journeys = 18;
  TrackClass track = TrackClass::low;
  double rate = 20625;  // Hz
  double roughness_db = 0;
  // The journey's sample format (--format); unset: journey_format().
  std::optional<SampleFormat> format;
  int threads = 0;  // 0: hardware concurrency
  // The paper's linear quarter car (eq. 1-6) on a rigid track with no contact filter, no wheel
  // out-of-roundness, no sensor effects, exact georeferencing and an exact trolley: the world in
  // which the quarter-car inversion must recover the profile. Same track truth as without it.
  bool ideal = false;
  // The accelerometer (--sensor): the IEPE sensor of the datasheets, or the ideal sensor of the
  // data sets made before it (white noise, no high-pass), reproduced bit for bit.
  SensorModel sensor = SensorModel::iepe;
  IepeSensor iepe;
  // --line KM: one long journey along a line of KM km instead of journeys over one segment
  // (line.hpp); unset: the segment data set. block: frames per block there (no effect on the
  // bytes).
  std::optional<double> line;
  int block = 65536;
  // The format the journey streams are written in: --format, or by default f32 for the segment
  // data set (finer than any ABA sensor; its positions, within a few hundred metres, to 30 um)
  // and f64 for --line, whose positions run to many kilometres: f32's step there (0.49 mm from
  // 4.1 km, 1.95 mm from 16.4 km) is larger than a frame's travel (0.54 mm at 40 km/h and
  // 20 625 Hz), so the positions would be a staircase.
  SampleFormat journey_format() const {
    return format.value_or(line ? SampleFormat::f64 : SampleFormat::f32);
  }
};

// The accelerometer chain's linear response that a data set simulates, as rtw-sensor(5) (the
// `sensor.txt` beside the manifest): the IEPE sensor's discharge high-pass and the acquisition's
// AC coupling, gain 1; none for the ideal sensor or --ideal (the clean model acceleration).
dsp::SensorResponse simulated_sensor(const SynthOptions& o);
// Throws UsageError for options out of range.
void validate(const SynthOptions& o);

// rtw-synth's command line: the options whose text the library parses, and SynthOptions.
struct CommandOptions {
  std::string out, seed = "1", track = "low", format, sensor = "iepe";
  SynthOptions synth;
  void register_on(cli::Parser& p);
  // The options checked and converted; throws UsageError.
  SynthOptions resolve() const;
};
// Writes the data set the options ask for (write_line with --line, else write_dataset), with the
// canonical command as its history.
void run(const CommandOptions& o);
std::string options_text(const SynthOptions& o);
// The command that reproduces a data set, without --out and --threads: the `history` line of
// its files, so the same seed and options give the same bytes wherever the set is written.
std::string canonical_command(const SynthOptions& o);

struct ManifestRow {
  int journey = 0;
  std::string file, direction, split;
  std::string speed_class;  // km/h, or "mixed" (the line's legs)
  double mean_speed = 0;    // m/s over the segment
  double duration = 0;      // s
};
// The split of the paper: about 10/18 test, 2/18 validation, the rest training; every speed
// class and direction in the test set once there are at least 6 test journeys.
std::vector<std::string> split_journeys(int journeys, std::uint64_t seed);

// Writes the whole data set into dir (see rtw-synth(1)): built in dir.tmp.XXXXXX, renamed into
// place only when complete. Throws DataError(dir, ...) if it cannot be written.
void write_dataset(const SynthOptions& o, const std::string& dir, const std::string& command_line);

}  // namespace rtw::synth
