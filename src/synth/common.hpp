// The parts of rtw-synth(1) that the data set of segments (dataset.cpp) and the long line
// (line.cpp) share: constants, random streams, the vehicle, the journey (route.cpp), headers
// and tables (files.cpp), the trolley, the folder that is renamed into place. Internal to
// src/synth.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/tempdir.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/synth/line.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::synth::detail {

namespace fs = std::filesystem;

constexpr double kPi = std::numbers::pi;
constexpr double kTruthSpacing = 5e-4;        // m, truth profile grid
constexpr double kContactLength = 0.012;      // m, contact patch filter (running mean)
constexpr double kCoherenceWavelength = 3.0;  // m, left-right coherence exp(-(W/w0)^2)
constexpr double kIrregularityMin = 0.5;      // m, shortest irregularity wavelength
constexpr double kTrolleySpacing = 0.002;     // m
constexpr double kTrolleyNoise = 5e-6;        // m rms
constexpr double kTrolleyOffsetSigma = 0.03;  // m
constexpr double kSpikesPerMetre = 0.5;
constexpr double kGnssOffsetSigma = 1.5;           // m
constexpr double kSpeedClasses[3] = {25, 17, 12};  // km/h
constexpr int kOorTable = 4096;

enum Stream : std::uint64_t {
  kIrregularity = 1,
  kRoughness = 2,
  kDefects = 4,
  kVehicle = 6,
  kTrolley = 7,
  kGroups = 8,
  kGroupOrder = 9,
  kSensorFlicker = 20,  // + rail, per journey: the IEPE sensor's 1/f noise
  kJourney = 100
};

std::string two_digits(int id);

// The shared vehicle: the same wheels and sensors in every journey.
struct Vehicle {
  VehicleTrackParams track;
  SensorParams sensor;
  Eigen::VectorXd oor[2];  // wheel radius deviation over one revolution, kOorTable samples
  double bias[2] = {0, 0}, tone_gain[2] = {1, 1};
};

Vehicle make_vehicle(const SynthOptions& o);
// The out-of-roundness table at a wheel angle (rad), linear between entries.
double oor_at(const Eigen::VectorXd& table, double angle);
// The accelerometer as the files' headers record it.
std::string sensor_text(const SynthOptions& o);
// h0 with the synth_* keys and the history line of every file of a data set.
Header base_header(const Header& h0, const SynthOptions& o, const std::string& command_line);
// The header of a journey stream (aba_left, aba_right, position, speed) of a data set.
Header journey_header(const SynthOptions& o, const std::string& command_line, int id,
                      const std::string& direction, const std::string& speed_class,
                      const std::string& split);
// Writes whole columns as one stream, committed (renamed into place) at the end.
void write_frames(const std::string& path, const Header& h,
                  const std::vector<const Eigen::VectorXd*>& columns);

// The trolley's reading of both rails every 2 mm over [start, start + length] (in the truth's
// frame, shifted by its offset): a 2 mm average, noise and dirt spikes; exact with `ideal`.
struct Trolley {
  double offset = 0;
  Eigen::VectorXd profile[2];
};
Trolley trolley(const Grid& grid, const Eigen::VectorXd (&profile)[2], double start, double length,
                bool ideal, Rng& rng);

// ---- One journey: the segment data set's and the line's (route.cpp) ----------------------

// The georeferencing: an offset, a slow sinusoidal drift of the given period (s, in time) or
// wavelength (m, in distance), a speed scale error; all 0 but the period with --ideal.
struct Georeference {
  double offset = 0, amplitude = 0, period = 0, phase = 0, scale_error = 0;
  bool in_distance = false;
};
// Draws one in this order: offset, amplitude, period in [period_lo, period_hi), phase, scale.
Georeference draw_georeference(Rng& rng, double period_lo, double period_hi, bool in_distance,
                               bool ideal);

// What a journey is, besides the vehicle and the options: its plan (a segment journey is a plan
// of one leg), where it starts and which way it runs, what its wheels roll on, its random start
// and the random streams of its sensor; and what it hands to the caller.
struct Route {
  const LinePlan* plan = nullptr;
  double x_start = 0, dir = 1;  // true position = x_start + dir * distance travelled
  double angle0[2] = {0, 0}, tone_phase0 = 0;
  Rng *white[2] = {nullptr, nullptr}, *flicker[2] = {nullptr, nullptr};
  Georeference gnss;
  // The effective profile of rail r at x. Called within the positions last given to prepare.
  std::function<double(int r, double x)> track;
  // Before each block: the true positions [lo, hi] (m) its wheels may reach.
  std::function<void(double lo, double hi)> prepare = [](double, double) {};
  // Each block's true positions and speeds, frames [c0, c0 + n).
  std::function<void(Eigen::Index c0, Eigen::Index n, const double* x, const double* v)> truth;
  bool rail_threads = false;  // the right wheel on a second thread
};
// Draws the wheel angles and the tone's phase of a route, in this order.
void draw_start(Route& r, Rng& rng);
struct JourneyTotals {
  long steps[2] = {0, 0}, lost[2] = {0, 0};
  double max_abs_aba[2] = {0, 0};
  Eigen::Index frames = 0;
  double end = 0;  // m, the last true position
};
// Runs the journey block by block (o.block frames, states carried: the bytes do not depend on
// the block size) and writes it to `out`: the wheels on the track, then per sample the sensor
// and the georeferencing.
JourneyTotals run_route(const SynthOptions& o, const Vehicle& vehicle, const Route& route,
                        StreamWriter& out);

// ---- Files ---------------------------------------------------------------------------------
void check_target(const std::string& dir);
// The --out folder without trailing slashes, checked (check_target) before anything is made.
std::string output_folder(const std::string& dir);
// The truth/ folder of a data set being made in tmp (for `dir`, named in the error).
void make_truth_folder(const TempDir& tmp, const std::string& dir);
void csv_row(Output& out, const std::vector<std::string>& fields);
// A row of truth/parameters.csv.
struct Param {
  std::string name;
  double value;
  std::string unit;
};
// truth/parameters.csv: the rows of both data sets, with their own `extent` after the seed, their
// longest irregularity wavelength, their `grid` rows after truth_spacing and, for the segment
// data set, the trolley's offset.
void write_parameters(const std::string& path, const SynthOptions& o, const Vehicle& vehicle,
                      const std::vector<Param>& extent, double lambda_max,
                      const std::vector<Param>& grid, std::optional<double> trolley_offset);
void write_manifest(const std::string& path, const std::vector<ManifestRow>& rows);
// sensor.txt: simulated_sensor(o) as rtw-sensor(5).
void write_sensor(const std::string& path, const SynthOptions& o);
void write_defects(const std::string& path, const std::vector<Defect>& defects);
// A row of truth/journeys.csv.
struct JourneyRow {
  int id = 0;
  double start = 0, speed = 0;  // m; the cruise speed or the mean speed (m/s)
  Georeference gnss;
  JourneyTotals totals;
};
// truth/journeys.csv, its speed and drift period columns named by the data set.
void write_journeys(const std::string& path, const std::string& speed_column,
                    const std::string& period_column, const std::vector<JourneyRow>& rows);
// Renames the complete data set in tmp to dir (an earlier data set there is replaced).
void publish(TempDir& tmp, const std::string& dir);

}  // namespace rtw::synth::detail
