// Alignment of a reference rail profile (space domain) to the vehicle's ABA stream (time
// domain) by cross-correlation (paper, section 3.2), as rtw-align runs it.
#pragma once

#include <memory>
#include <string>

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
  double band_lo = 1, band_hi = 1000;               // time-domain band-pass of the result (Hz)
  int order = 2;                                    // Butterworth order of both filters
  bool per_channel = false;                         // one shift per channel pair
};

struct PairReport {
  std::string channel, ref_channel, out_name;
  double shift_m = 0;
  Shift shift;
};

struct AlignReport {
  std::vector<PairReport> pairs;
  double shift_m = 0;  // the common shift (or the first pair's with per_channel)
  double overlap_start = 0, overlap_end = 0;  // positions (m) of the kept span
  double time_start = 0, time_end = 0;        // times (s) of the kept span
  bool low_confidence = false;
  std::string json() const;
};

// Aligns the reference (space domain) to the ABA stream (time domain) by the steps of the
// paper's section 3.2 (see rtw-align(1)) and returns the ABA stream, trimmed to where both
// exist, with the aligned, band-passed reference channels added. Throws DataError.
Signal align(const Signal& aba, const std::string& aba_source, const Signal& reference,
             const std::string& reference_source, const AlignOptions& options, AlignReport& report);

// rtw-align as a stage: the reference (a path) is read when the stage starts, the whole ABA
// stream is aligned at the end, and `report` is filled then.
std::unique_ptr<stage::Stage> align_stage(const std::string& reference, const AlignOptions& options,
                                          AlignReport& report);

}  // namespace rtw::align
