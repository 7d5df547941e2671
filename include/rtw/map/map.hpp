// One track map from many passes (rtw-map(1)): each pass's profile estimate on one space grid,
// registered to the first pass by cross-correlation (rtw-align's shift and drift machinery, with
// no trolley), and fused per wavelength band with weights from each pass's error in that band.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtw/align/drift.hpp"
#include "rtw/condition/track.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::map {

struct MapOptions {
  std::string channel = "profile";  // the estimate; its NAME_sd and NAME_valid where present
  condition::TrackOptions track;    // --spacing (2 mm), --min-speed, --position, --speed
  double max_shift = 10;            // m: registration's search (twice rtw-align's: two GNSS errors)
  double wavelength_min = 0.1, wavelength_max = 3;  // registration band (m), rtw-align's
  align::DriftOptions drift;                        // the drift curve between passes
  bool no_register = false;                         // the positions as they are
  // How the passes are weighted in each band: "equal" (the plain mean) or "hat" (inverse
  // variances from the passes' mutual differences, for passes whose errors are independent).
  std::string weights = "equal";
  // Fusion band edges, wavelengths (m), decreasing: bands longer than the first, between each
  // two, and shorter than the last.
  std::vector<double> bands = {3, 1, 0.3, 0.1, 0.03};
  // Registers every option above on rtw-map's parser (each default written once, here).
  void register_on(cli::Parser& p);
  // UsageError naming the option whose value lies outside its range.
  void validate() const;
};

// A pass on the map's grid: sample i lies at (first + i) * spacing.
struct GridPass {
  std::string source;
  Eigen::Index first = 0;
  Eigen::VectorXd z;      // m
  Eigen::VectorXd valid;  // 1 valid, 0 not (all 1 without a validity companion)
  Eigen::VectorXd sd;     // m: the estimate's own SD (NAME_sd); empty without one
  Eigen::Index last() const { return first + z.size() - 1; }
};

// A stream's estimate channel on the grid every `spacing` metres (condition::track_profile: a
// time-domain stream at its track positions, frames below the minimum speed left out). Throws
// DataError (no source) when the channel is missing or too short.
GridPass to_grid(const Signal& s, const std::string& source, const MapOptions& o);

struct PassReport {
  std::string source;
  std::string status = "reference";  // "reference", "registered", "left out"
  std::string reason;                // why left out
  double shift_m = 0;                // the rigid shift: this pass's position minus the map's
  double peak = 0, confidence = 0;   // of the rigid shift's correlation
  std::string mode = "none";         // "drift", "rigid" or "none" (--no-register, reference)
  double correction_rms = 0;         // m: RMS of the applied correction about its mean
  std::vector<double> band_sd;       // m: the pass's independent error per band
  std::vector<double> weight;        // its share of the fused band where every pass covers it
  Eigen::Index samples = 0;          // grid samples it covers validly
};

struct MapReport {
  std::vector<double> bands;  // the band edges (m)
  std::vector<PassReport> passes;
  std::string sd_model;  // how profile_sd was made (rtw-map(1))
  std::string json() const;
};

// Registers `pass` onto the frame of `reference` (both on one grid): a rigid shift by
// cross-correlation within max_shift, then a drift curve (rtw-align's), in the registration
// band; the pass resampled at its own positions of the reference's. Sets report.status to
// "left out" (with the reason) when the passes do not correlate clearly; never throws for data.
void register_pass(const GridPass& reference, GridPass& pass, double spacing, const MapOptions& o,
                   PassReport& report);

// The fused map on the grid from the first pass's first sample to the last pass's last.
struct Map {
  Eigen::Index first = 0;  // grid index of sample 0
  Eigen::VectorXd profile, sd, passes;
};

// Fuses registered passes (those not left out): each split into the bands (zero-phase
// Butterworth low-passes, complementary: the bands sum to the pass); each band's independent
// error variance per pass from the passes' mutual differences (var(a - b) = s_a^2 + s_b^2 over
// the samples both cover, solved by least squares: the three-cornered hat; two passes share it
// equally); each band the inverse-variance weighted mean of the passes valid at a sample; the SD
// the root of the bands' fused variances plus, where every covering pass has an SD channel,
// the part of their error no average removes (rtw-map(1)). Fills report.passes' band_sd and
// weight.
Map fuse(const std::vector<GridPass>& passes, const MapOptions& o, MapReport& report);

// What changed between two maps of one track (rtw-map --compare).
struct CompareOptions {
  // m: the lengths of the changes looked for (running means of the difference: the matched
  // filter of a change of that length); a squat's, a weld's, a joint's.
  std::vector<double> lengths = {0.03, 0.1, 0.3, 1};
  double threshold = 5.5;   // a change is listed where its score (robust SDs) is above this
  double highpass = 3;      // m: the difference is high-passed at this wavelength
  double min_depth = 3e-5;  // m: a change of less depth is not listed, whatever its score
};

struct Change {
  double position = 0, length = 0;  // m: the centre, and the length it was found at
  double depth_change = 0;  // m: before minus after at its extreme (+: the rail dips deeper)
  double score = 0;         // |change| over the noise of its length (robust SDs)
  double sd = 0;            // m: the maps' SDs at the change, over the length
};

struct Comparison {
  Eigen::Index first = 0;                 // grid index of sample 0
  Eigen::VectorXd difference, sd, valid;  // after - before (high-passed), its SD, both valid
  std::vector<double> noise;    // m: the robust SD of each length's running mean, shortest first
  std::vector<Change> changes;  // by position
};

// The difference of two maps on one grid (`after` registered onto `before`, register_pass) and
// the changes where it stands out of its own noise: at each length the running mean of the
// high-passed difference over that length, scored against its robust SD over the whole
// comparison (1.4826 x the median absolute deviation: most of a track does not change); a run of
// points whose best score exceeds the threshold is one change, at its highest score.
Comparison compare(const GridPass& before, const GridPass& after, double spacing,
                   const CompareOptions& o);

// The change list as CSV: position, length, depth_change, score, sd (m), one row per change.
std::string changes_csv(const std::vector<Change>& changes);

// rtw-map as a program: the passes, the output and the report; with --compare two maps, the
// change list (CSV) and the difference map.
struct MapRun {
  std::vector<std::string> passes;
  std::string output = "-", report, history, difference;
  bool compare = false;
  CompareOptions changes;
  void register_on(cli::Parser& p);
};
void run_map(const MapRun& run, const MapOptions& o);

}  // namespace rtw::map
