// Rail roughness spectra (rtw-roughness(1)): third-octave band levels in dB re 1 um per section
// of track, from the profile along the track, by the processing of EN 15610 (the spectrum of
// the profile in the space domain, summed over the band of each centre wavelength), beside the
// ISO 3095 limit spectrum (the one table in rtw-synth, synth::iso3095_levels()).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtw/condition/track.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::condition {

// The third-octave bands of the ISO 3095 limit: centre wavelengths 10^(-(4 + b)/10) m (the
// nominal 40 cm .. 3.15 mm), edges at 10^(+-1/20) of the centre (IEC 61260, base 10).
struct Band {
  double centre, longest, shortest;  // m
  double limit_db;                   // ISO 3095 limit, dB re 1 um
};
std::vector<Band> roughness_bands();

// Band levels of one stretch of profile z (m) sampled every `spacing` metres: the stretch less
// its mean and linear trend, a Hann window (the periodogram scaled by the window's mean square,
// so a sine's power is kept), the one-sided power summed over the bins inside each band,
// L = 10 log10(r^2 / (1 um)^2). NaN for a band the stretch cannot resolve: shorter than
// twice `sample_distance` (never measured) or longer than a quarter of the stretch.
Eigen::VectorXd band_levels(const Eigen::Ref<const Eigen::VectorXd>& z, double spacing,
                            double sample_distance);

struct RoughnessOptions {
  double section = 20;  // m; sections [k section, (k + 1) section) on the track
  // UsageError unless the section is positive.
  void validate() const;
};

struct Section {
  double start = 0, end = 0;  // m on the track
  Eigen::VectorXd level;      // per band, dB re 1 um (NaN: not resolved)
  // From the ABA (roughness_from_aba) only, else empty: per band the confidence interval of the
  // level (dB); where the noise dominates, level and lo are NaN and hi is the upper bound.
  Eigen::VectorXd lo, hi;
};
struct RoughnessSpectrum {
  std::vector<Band> bands;
  std::vector<Section> sections;  // only the sections the profile covers entirely
  Eigen::VectorXd all;            // the energy mean of the sections' band powers, dB
  // Whole sections left out because they hold a sample the profile's validity companion
  // (NAME_valid) marks invalid: in neither `sections` nor `all`.
  long long left_out = 0;
};

// The sections of a profile held whole: the one route of roughness_stream (the same sections
// and levels) over a profile already in memory. Throws DataError when the profile covers no
// whole section.
RoughnessSpectrum roughness_spectrum(const TrackProfile& profile, const RoughnessOptions& o);

// roughness_spectrum(track_profile(stream, channel, track), o) of the stream `reader` reads, in
// bounded memory: the stream is read block by block and only about three sections of track
// (kRoughnessChunk) are held, each section computed once from a stretch that holds it with
// kRoughnessMargin metres to spare on each side. The same sections and levels, bit for bit, for
// a profile channel (unit m) in the space domain or the time domain (where the position
// advances overall in one direction and never goes back by more than the margin); an ABA
// channel (m/s^2), whose double integration high-passes the whole journey, is read whole.
// Throws DataError (without source) as track_profile and roughness_spectrum do. A profile
// channel with a validity companion (NAME_valid, rtw/stage/companions.hpp): a section holding
// any grid point not valid (in the time domain the companion is carried onto the grid as
// dsp::Carry::validity) is left out and counted (RoughnessSpectrum::left_out); DataError when
// every section is. (An ABA channel, read whole and integrated, does not look at a companion.)
inline constexpr double kRoughnessMargin = 5;  // m
RoughnessSpectrum roughness_stream(StreamReader& reader, const std::string& channel,
                                   const TrackOptions& track, const RoughnessOptions& o);

// The sensor's noise in the ABA the spectral route subtracts.
struct AbaNoise {
  double density = 6.25e-6;   // (m/s^2)^2/Hz, one-sided white: the sensor's, from its datasheet
  double lowpass = 0;         // Hz: the pre-processing's 2nd-order zero-phase low-pass; 0 none
  double at(double f) const;  // density x |LP(f)|^4
};

// The vehicle-track transfer of the spectral route, in power: the ABA's density per unit
// density of the profile, G(f, v) = |H(f)|^2 C(v / f)^2, with |H|^2 the vehicle and track's
// (in time: one function of frequency at every speed) and C the wheel's contact filter (in
// space), a running mean over the contact length: C = sin(pi L / wavelength) / (pi L /
// wavelength). The ABA near the wavelengths of ordered lines no rail causes (the drive train's
// gear mesh: wheel circumference / teeth, and its harmonics) is left out at both ends.
struct AbaTransfer {
  std::vector<double> frequency, gain2;  // Hz, (m/s^2)^2 / m^2: |H|^2 at band centres
  // Per centre: the spread of ln(ratio) over the fit's windows (1.4826 MAD: how much the ABA's
  // power per unit roughness power varies from one window of track to the next) and the number
  // of windows its median is of.
  std::vector<double> spread;
  std::vector<int> windows;
  double contact_length = 0.012;  // m
  std::vector<double> lines;      // m, wavelengths left out
  double line_width = 0.04;       // relative half-width of a line's gap
  // G(f, v): |H|^2 interpolated in log-log between the centres (0 outside them or next to a
  // centre without a value) times C^2.
  double at(double f, double speed) const;
  bool on_line(double f, double speed) const;
  // The variance of ln G(f) as a section of `section_windows` windows sees it: the window-to-
  // window spread over those windows, and the median's own (pi / 2) spread^2 / windows. 0
  // outside the centres.
  double log_variance(double f, double section_windows) const;
};

// Fitting the transfer on training pairs (rtw-roughness --fit-transfer): the same windows as
// the estimate, the reference despiked, and per 1/6-octave band of frequency the median over
// the windows of sum (I_aba - S_n) / sum (I_reference C^2), the bins on a line left out.
struct TransferFitOptions {
  double window = 20;  // m, the windows of roughness_from_aba (its default: the section's)
  double max_speed_change = 0.05;
  double contact_length = 0.012;  // m: a wheel's contact patch is 10-15 mm long
  std::vector<double> lines;      // m
  double line_width = 0.04;
  // The reference is trusted at wavelengths of this and longer only (a band of a window is used
  // where speed / its upper frequency is at least this): a trolley's noise and its dirt
  // spikes dominate the rail's roughness below a few centimetres.
  double shortest_reference = 0.03;  // m
  // Dirt spikes: reference samples more than `despike_threshold` robust SDs (1.4826 MAD of the
  // deviations) above the running median over `despike_length` take the median. 0: none.
  double despike_length = 0.03;  // m
  double despike_threshold = 4;
  int min_windows = 3;  // a band with fewer windows has no value
  AbaNoise noise;
  void validate() const;
};
// The fit over training streams as they are read (block by block: memory of a window of track,
// not of the journey): add each, then result(). One training stream: its ABA channel and the
// reference profile channel (m) of the same rail at the same frames (rtw-align's output), with
// the track position and speed; all of one rate.
class TransferFit {
 public:
  TransferFit(std::string aba, std::string reference, const TrackOptions& track,
              const TransferFitOptions& o);
  void add(StreamReader& reader);
  void add(const Signal& s);
  // DataError when fewer than two bands have min_windows windows.
  AbaTransfer result() const;

 private:
  template <class Feed>
  void add(const Header& h, Feed&& feed);
  std::string aba_, reference_;
  TrackOptions track_;
  TransferFitOptions o_;
  double rate_ = 0;
  std::vector<double> edges_;
  std::vector<std::vector<double>> ratios_;  // per band of the fit: a ratio per window
};
// The same over streams held whole.
AbaTransfer fit_aba_transfer(const std::vector<Signal>& pairs, const std::string& aba,
                             const std::string& reference, const TrackOptions& track,
                             const TransferFitOptions& o);
// The transfer file (rtw-transfer(5)): `key: value` lines, '#' comments: contact_length,
// line_width, lines (wavelengths, m), then one `band: FREQUENCY GAIN2` line per centre.
std::string format_transfer(const AbaTransfer& t);
AbaTransfer parse_transfer(const std::string& text, const std::string& source);
AbaTransfer read_transfer(const std::string& path);

// The chi-square quantile with nu degrees of freedom at probability p: the regularised
// incomplete gamma function P(nu / 2, q / 2) = p solved by bisection (to 1e-12 relative).
double chi2_quantile(double p, double nu);

struct FromAbaOptions {
  // m along the track: Hann windows with 50 % overlap inside a section; 0: one window of the
  // section's length, which weights the section's track as the profile route's single Hann
  // window does (a defect near a section's end counts as little in both).
  double window = 0;
  double max_speed_change = 0.05;  // a window whose speed varies more than this is skipped
  double confidence = 0.9;         // of the interval per band and section
  AbaNoise noise;
  void validate() const;  // UsageError unless the window is >= 0 and confidence in (0, 1)
};

// Third-octave roughness levels per section estimated spectrally from the ABA (channel `aba`,
// m/s^2, a time-domain stream with the track position and the speed, TrackOptions' channels),
// without a profile estimate: in each window (of steady speed, at or above the minimum speed)
// the ABA's periodogram I(f), and per band the bins whose wavelength v / f lies in it:
//   r^2 = mean over windows of sum_f (I(f) - S_n(f)) / G(f) df,
// L = 10 log10(r^2 / 1 um^2), the bins on a line left out and the sum scaled by the band's bins
// over the bins kept. The interval: sum_f I / G is a chi-square of nu = 2 K / 1.94
// degrees of freedom (K bins over the windows, 1.94 the Hann window's neighbouring-bin
// correlation) times its mean; the interval of the mean less the noise's share, widened in dB by
// the transfer's own uncertainty (AbaTransfer::log_variance at the band's centre, added in
// quadrature to each half-width). Where the chi-square interval's lower end is not above the
// noise the band is an upper bound (Section::hi). A section with no window
// of steady speed is not written (RoughnessSpectrum::left_out counts it). DataError when no
// section is whole.
RoughnessSpectrum roughness_from_aba(const Signal& s, const std::string& aba,
                                     const AbaTransfer& transfer, const TrackOptions& track,
                                     const RoughnessOptions& o, const FromAbaOptions& f);
// The same, the stream read block by block: only the frames of the windows the train is in are
// held (about a window of track; a window with a stop in it holds none once its speed is
// unsteady), the same sections and levels bit for bit.
RoughnessSpectrum roughness_from_aba(StreamReader& reader, const std::string& aba,
                                     const AbaTransfer& transfer, const TrackOptions& track,
                                     const RoughnessOptions& o, const FromAbaOptions& f);

// CSV, one row per band: wavelength (m), limit (dB), then one column per section named
// s<START> (its start in m on the track), `all`, and `exceed` (dB by which the worst section
// exceeds the limit, negative: below it). "nan" where a band is not resolved. START is the
// shortest form of the section's start at 15 significant digits (k section rounds: 9 x 0.016 m
// is 0.14400000000000002, written s0.144).
// Sections from the ABA add s<START>_lo and s<START>_hi after s<START>.
std::string roughness_csv(const RoughnessSpectrum& s);

// Everything rtw-roughness(1) is told: the stream `input` (- standard input), the profile
// channel (empty: profile_left, profile, or the first other channel in m), the grid and the
// sections; the CSV goes to `output`.
struct RoughnessRun {
  std::string input = "-", output = "-", channel;
  TrackOptions track{.spacing = 0.001};  // EN 15610's 1 mm
  RoughnessOptions rough;
  // --from-aba: the spectral route (roughness_from_aba) with the transfer file `transfer`;
  // --fit-transfer: the transfer fitted on the `train` streams (channel: the ABA).
  bool from_aba = false, fit_transfer = false;
  std::string transfer, reference = "profile_right";
  std::vector<std::string> train;
  FromAbaOptions aba;
  TransferFitOptions fit;
  void register_on(cli::Parser& p);
  void validate() const;
};
// What rtw-roughness(1) does: the stream read block by block (roughness_stream), the CSV
// written. Errors name their file.
void run_roughness(const RoughnessRun& run);

}  // namespace rtw::condition
