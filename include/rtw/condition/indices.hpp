// Track-geometry indices per section (rtw-indices(1)): what a track engineer acts on, from a
// profile along the track. The RMS and the peak of the profile in wavelength bands, mid-chord
// versines, the peak-to-valley in the rail-reprofiling bands and the isolated-defect peak,
// each only where the recording carries it: a wavelength longer than the slowest speed over the
// processing band's low edge, or shorter than the fastest speed over its high edge (or twice
// the distance between measured samples), is not in the profile.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtw/condition/track.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::condition {

struct WavelengthBand {
  double shortest, longest;  // m
  std::string name;          // for the CSV's columns, e.g. "1-3m", "10-30mm"
};
// The longitudinal level's bands: 0.3-1, 1-3 m, then EN 13848's D1 (3-25 m), D2 (25-70 m) and
// D3 (70-150 m).
std::vector<WavelengthBand> level_bands();
// The rail-reprofiling acceptance bands (EN 13231-3): 10-30, 30-100, 100-300, 300-1000 mm.
std::vector<WavelengthBand> reprofiling_bands();

// A band's part of a profile: a zero-phase 2nd-order Butterworth band-pass (4th order in
// effect) in the space domain between 1 / longest and 1 / shortest cycles per metre
// (dsp::filtfilt, odd padding).
Eigen::VectorXd band_part(const TrackProfile& p, const WavelengthBand& b);

// The mid-chord offset of a chord of length `chord` (m): z(x) - (z(x - L/2) + z(x + L/2)) / 2
// at each grid point whose chord ends lie on the grid (L/2 rounded to whole grid steps); NaN
// elsewhere. For a circle of radius R it is -L^2 / (8 R) (upward positive); for a sine of
// wavelength w and amplitude A it is A (1 - cos(pi L / w)) times the sine.
Eigen::VectorXd versine(const TrackProfile& p, double chord);

struct IndexOptions {
  double section = 200;                  // m; sections [k section, (k + 1) section) on the track
  std::vector<double> chords{1, 3, 10};  // m
  // The processing band the profile passed (Hz; rtw-filter's band-pass in the study): with the
  // speed on the grid they set the wavelengths the profile carries.
  double band_low = 1, band_high = 1000;
  // UsageError unless the section and every chord are positive and 0 <= band_low < band_high.
  void validate() const;
};

struct SectionIndices {
  double start = 0, end = 0;                // m on the track
  double speed_min = NAN, speed_max = NAN;  // m/s over the section (NaN: no speed known)
  double shortest = 0, longest = 0;         // m: the wavelengths the section carries
  // Per level band: RMS and peak |z| of its part (m); per chord: the largest |versine| (m); per
  // reprofiling band: max - min of its part (m). NaN where the section does not carry it (a band
  // not inside [shortest, longest]; a chord longer than `longest`).
  std::vector<double> rms, peak, versine, peak_to_valley;
  double isolated_peak = NAN;  // m: the largest |z| of the profile (its carried band)
};
struct TrackIndices {
  std::vector<WavelengthBand> level, reprofiling;
  std::vector<double> chords;
  std::vector<SectionIndices> sections;  // only the sections the profile covers entirely
  // Whole sections left out because they hold a grid point the profile's validity companion
  // marks invalid (TrackProfile::valid).
  long long left_out = 0;
};

// The indices of every whole section of a profile, p.speed (when not empty) setting what each
// carries, p.valid (when not empty) leaving out a section with any point not valid. Throws
// DataError when the profile covers no whole section, or every one is left out.
TrackIndices track_indices(const TrackProfile& p, const IndexOptions& o);

// CSV, one row per section: start_m, end_m, speed_min, speed_max, shortest_m, longest_m, then
// rms_BAND_mm and peak_BAND_mm per level band, versine_Lm_mm per chord, ptv_BAND_mm per
// reprofiling band and isolated_peak_mm, in mm; a cell the section does not carry is empty.
std::string indices_csv(const TrackIndices& t);

// Everything rtw-indices(1) is told: the stream `input` (- standard input), the profile channel
// (empty: profile_left, profile, or the first other channel in m), the grid and the sections;
// the CSV goes to `output`.
struct IndicesRun {
  std::string input = "-", output = "-", channel;
  TrackOptions track;
  IndexOptions indices;
  void register_on(cli::Parser& p);
  void validate() const;
};
// What rtw-indices(1) does: the stream read whole, the profile put on the track, the CSV
// written. Errors name their file.
void run_indices(const IndicesRun& run);

}  // namespace rtw::condition
