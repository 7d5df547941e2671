// The parts of rtw-synth(1) that the data set of segments (dataset.cpp) and the long line
// (line.cpp) share: constants, random streams, the vehicle, headers, the trolley, the folder
// that is renamed into place. Internal to src/synth.
#pragma once

#include <Eigen/Core>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/tempdir.hpp"
#include "rtw/stream/stream.hpp"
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

void check_target(const std::string& dir);
void csv_row(Output& out, const std::vector<std::string>& fields);
// The rows of truth/parameters.csv that describe the vehicle (m_s .. oor_harmonics) and the
// accelerometer (sensor_model and the IEPE figures).
using Row = std::function<void(const std::string& name, double value, const std::string& unit)>;
void vehicle_rows(const Row& row, const Vehicle& vehicle, const SynthOptions& o);
void sensor_rows(Output& out, const SynthOptions& o);
// Renames the complete data set in tmp to dir (an earlier data set there is replaced).
void publish(TempDir& tmp, const std::string& dir);

}  // namespace rtw::synth::detail
