// Rail roughness spectra (rtw-roughness(1)): third-octave band levels in dB re 1 um per section
// of track, from the profile along the track, by the processing of EN 15610 (the spectrum of
// the profile in the space domain, summed over the band of each centre wavelength), beside the
// ISO 3095 limit spectrum (the one table in rtw-synth, synth::iso3095_levels()).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtw/condition/track.hpp"
#include "rtw/wiener/wiener.hpp"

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

// The vehicle-track transfer of the spectral route from the ABA, in power: the ABA's density
// per unit density of the profile at frequency f (Hz) in time, G(f) = (S_yy(f) - S_n LP(f)) /
// S_xx(f), from a forward Wiener response fitted on training pairs (rtw-wiener fit --input
// PROFILE --target ABA, rtw-wiener(5)): S_yy / S_xx is |H1|^2 / g2 with H1 the response before
// its shrinkage. It is the ratio of auto-spectra, so the alignment errors of the training pairs
// (which take the coherence down at short wavelengths) do not bias it; the wheel's contact
// filter is in it as the training speeds averaged it. 0 where the training ABA is not above the
// noise (that frequency carries nothing).
struct AbaTransfer {
  double df = 0;              // Hz between the bins
  Eigen::VectorXd gain2;      // (m/s^2)^2 / m^2 at k df
  double at(double f) const;  // linear between the bins, 0 beyond them
};
struct AbaNoise {
  double density = 6.25e-6;   // (m/s^2)^2/Hz, one-sided white: the sensor's, from its datasheet
  double lowpass = 0;         // Hz: the pre-processing's 2nd-order zero-phase low-pass; 0 none
  double at(double f) const;  // density x |LP(f)|^4
};
AbaTransfer transfer_from_response(const wiener::Response& r, const AbaNoise& noise);

// The chi-square quantile with nu degrees of freedom at probability p: the regularised
// incomplete gamma function P(nu / 2, q / 2) = p solved by bisection (to 1e-12 relative).
double chi2_quantile(double p, double nu);

struct FromAbaOptions {
  double window = 10;  // m along the track: Hann windows with 50 % overlap inside a section
  double max_speed_change = 0.05;  // a window whose speed varies more than this is skipped
  double confidence = 0.9;         // of the interval per band and section
  AbaNoise noise;
  void validate() const;  // UsageError unless the window is positive and confidence in (0, 1)
};

// Third-octave roughness levels per section estimated spectrally from the ABA (channel `aba`,
// m/s^2, a time-domain stream with the track position and the speed, TrackOptions' channels),
// without a profile estimate: in each window (of steady speed, at or above the minimum speed)
// the ABA's periodogram I(f), and per band the bins whose wavelength v / f lies in it:
//   r^2 = mean over windows of sum_f (I(f) - S_n(f)) / G(f) df,
// L = 10 log10(r^2 / 1 um^2). The interval: sum_f I / G is a chi-square of nu = 2 K / 1.94
// degrees of freedom (K bins over the windows, 1.94 the Hann window's neighbouring-bin
// correlation) times its mean; the interval of the mean less the noise's share. Where its lower
// end is not above the noise the band is an upper bound (Section::hi). A section with no window
// of steady speed is not written (RoughnessSpectrum::left_out counts it). DataError when no
// section is whole.
RoughnessSpectrum roughness_from_aba(const Signal& s, const std::string& aba,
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
  // --from-aba: the spectral route (roughness_from_aba), the transfer from `response`.
  bool from_aba = false;
  std::string response;
  FromAbaOptions aba;
  void register_on(cli::Parser& p);
  void validate() const;
};
// What rtw-roughness(1) does: the stream read block by block (roughness_stream), the CSV
// written. Errors name their file.
void run_roughness(const RoughnessRun& run);

}  // namespace rtw::condition
