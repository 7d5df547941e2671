// Alignment of a reference rail profile (space domain) to the vehicle's ABA stream (time
// domain) by cross-correlation (paper, section 3.2), as rtw-align runs it.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "rtw/align/drift.hpp"
#include "rtw/align/xcorr.hpp"
#include "rtw/stage/stage.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::align {

struct AlignOptions {
  std::vector<std::string> channels;      // ABA channels; default aba_left/aba_right or the first
  std::vector<std::string> ref_channels;  // reference channel of each; default by matching side
  std::vector<std::string> out_names;     // names of the added channels; default ref_channels
  std::string position = "position";
  double max_shift = 5;                             // m
  double wavelength_min = 0.1, wavelength_max = 3;  // correlation band (m)
  double band_lo = 1;                               // time-domain band-pass of the result (Hz)
  std::optional<double> band_hi;                    // its upper edge (Hz); unset: bandpass_hi()
  int order = 2;                                    // Butterworth order of both filters
  bool per_channel = false;                         // one shift per channel pair
  bool rigid = false;                               // the paper's single shift only, no drift curve
  DriftOptions drift;                               // the drift mode's windows and curve
  double delay = 0;             // s: the ABA lags the rail under the axle by this (calibrated)
  PhaseDelay phase_delay;       // or by this phase delay per frequency (calibrated)
  double sleepers = 0;          // m: sleeper spacing whose lines are notched out (0: none)
  double max_jump = 1;          // m: a position step the speed channel cannot explain is a glitch
  std::string speed = "speed";  // speed channel (m/s) bounding each step, if the stream has it
  bool all_frames = false;      // write every frame (NaN outside the segments), even for one
  // Registers every option above on rtw-align's parser (each default written once, here).
  void register_on(cli::Parser& p);
  // The band-pass's upper edge at the ABA's `rate`: band_hi as given, else kBandHi or, where the
  // rate is too low for it, 3/4 of the Nyquist frequency (the ratio of the study's 1000 Hz at
  // 2667 Hz), so that the default fits every rate the data may have.
  double bandpass_hi(double rate) const;
};

// The band-pass's upper edge without --bandpass (Hz).
inline constexpr double kBandHi = 1000;

// UsageError naming the option when a value lies outside its documented range. The only checks
// of the options: the first needs the options alone (align() and align_stage() run it before any
// input is read); the second the ABA's rate (Hz) and the reference's spacing (m) too.
void validate(const AlignOptions& o);
void validate(const AlignOptions& o, double rate, double spacing);

// A position sample that jumps away from its neighbours, bridged by linear interpolation.
struct Glitch {
  Eigen::Index sample = 0;
  double time = 0, position = 0;  // s, m (the reported value)
};

struct PairReport {
  std::string channel, ref_channel, out_name;
  double shift_m = 0;  // the rigid shift (drift mode: its starting point)
  Shift shift;
  DriftResult drift;  // drift mode: windows and curve (drift.resolved: the curve was applied)
  // The correction applied at reported position x: the curve, or the rigid shift.
  double correction(double x) const { return drift.resolved ? drift.curve(x) : shift_m; }
};

struct AlignReport {
  std::vector<PairReport> pairs;
  double shift_m = 0;  // the common shift (or the first pair's with per_channel)
  double overlap_start = 0, overlap_end = 0;  // positions (m) of the kept span
  double time_start = 0, time_end = 0;        // times (s) of the kept span
  bool low_confidence = false;
  std::string mode = "drift";         // "drift" or "rigid" (what was applied)
  double correction_rms = 0;          // m: RMS of the correction about its mean, kept frames
  double correction_p2p = 0;          // m: peak-to-peak of the correction, kept frames
  std::vector<std::string> warnings;  // also printed by rtw-align
  std::vector<Glitch> glitches;       // position glitches bridged (first 100)
  Eigen::Index glitch_count = 0;
  Eigen::Index frames_outside = 0;   // frames far beyond the reference, not correlated
  double delay = 0;                  // s: as given
  PhaseDelay phase_delay;            // as given
  double sleepers = 0;               // m: as given
  Eigen::Index frames_reversed = 0;  // frames moving backwards, dropped from the mapping
  Eigen::Index first_frame = 0;      // the first kept frame, counted in the aligned signal
  // "reversed" or "unrelated" when the reference correlates better reversed in position, or no
  // better than reversed (then also low_confidence and a warning), empty when it matches.
  std::string reference_match;
  double reversed_peak = 0;  // the peak of the reversed reference (with reference_match)
  std::string json() const;
};

// Aligns the reference (space domain) to the ABA stream (time domain) by the steps of the
// paper's section 3.2 (see rtw-align(1)) and returns the ABA stream, trimmed to where both
// exist, with the aligned, band-passed reference channels added. Throws DataError.
Signal align(const Signal& aba, const std::string& aba_source, const Signal& reference,
             const std::string& reference_source, const AlignOptions& options, AlignReport& report);

// One pass of a recording over one surveyed segment (a reference): the frames held for it (the
// frames within 2 max_shift of the reference, kContext seconds more on each side) and, when
// aligned, the report of align() on them.
struct SegmentPass {
  std::string reference;                          // the reference's path
  std::string status = "not passed";              // "aligned", "failed" or "not passed"
  std::string error;                              // why a pass failed (several references only)
  Eigen::Index frame_first = 0, frame_last = -1;  // the frames held, counted in the recording
  double time_first = 0, time_last = 0;           // s: their times
  bool written = true;                            // its frames are in the output
  AlignReport align;                              // status "aligned"
};

struct SegmentsReport {
  std::vector<SegmentPass> passes;  // in the order of the recording; a reference not passed once
  std::size_t references = 0;
  // One reference: align()'s report of its first pass, with "segments" added; several: the
  // passes (rtw-align(1) documents both).
  std::string json() const;
  // The warnings rtw-align prints, one line each, each starting with `source` (the recording's
  // name): one reference: its pass's warnings; several: each named by its segment and time.
  std::vector<std::string> warnings(const std::string& source) const;
};

// Seconds of recording held before and after the frames near a segment: the double
// integration's drift high-pass (1 Hz, dsp::default_drift_cutoff) settles within them, so the
// held frames integrate as the whole recording would; also how long the position must stay away
// from a segment before its pass ends (a glitch does not end it).
inline constexpr double kContext = 10;

// rtw-align as a stage over a recording that passes the surveyed segments `references` (paths,
// read when the stage starts): the recording streams through, only the frames of the segment
// being passed are held, and each pass is aligned by align() as it ends. One reference (without
// all_frames): the output is its first pass's kept span, exactly align()'s output; several:
// every frame, the reference channels NaN outside each pass's kept span. `report` is complete
// when the stage finishes.
std::unique_ptr<stage::Stage> align_stage(const std::vector<std::string>& references,
                                          const AlignOptions& options, SegmentsReport& report);

// rtw-align as a program: the surveyed segments' references, the report file and the options.
struct AlignRun {
  std::vector<std::string> references;
  std::string report;
  AlignOptions align;
  void register_on(cli::Parser& p);
};
// Aligns the pipe's stream (align_stage), then writes the report (opened before the work, so a
// bad path fails first) and each warning on standard error.
void run_align(const AlignRun& run, const stage::Pipe& pipe);

}  // namespace rtw::align
