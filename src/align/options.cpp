// rtw-align's options: their registration on the parser and their checks (rtw/align/align.hpp).
#include <cmath>
#include <iostream>
#include <optional>

#include "rtw/align/align.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"

namespace rtw::align {

double AlignOptions::bandpass_hi(double rate) const {
  // 1000 Hz wherever it lies below the Nyquist frequency (as always); below that, 3/4 of it,
  // 1000 Hz's share of the Nyquist frequency at the study's 2667 Hz.
  if (band_hi) return *band_hi;
  return kBandHi < rate / 2 ? kBandHi : 0.75 * rate / 2;
}

void validate(const AlignOptions& o) {
  if (!(o.max_shift > 0) || o.max_shift > 1e4)
    throw UsageError("--max-shift must lie in (0, 1e4] m");
  if (!(o.band_lo > 0) || (o.band_hi && !(*o.band_hi > o.band_lo)))
    throw UsageError("--bandpass LO HI needs 0 < LO < HI");
  if (!(o.wavelength_max > o.wavelength_min))
    throw UsageError("--wavelengths MIN MAX needs 2 * spacing < MIN < MAX");
  if (!o.rigid) validate(o.drift);
  if (!(o.max_jump > 0) || o.max_jump > 1e4) throw UsageError("--max-jump must lie in (0, 1e4] m");
  if (!(std::abs(o.delay) <= 1)) throw UsageError("--delay must lie in [-1, 1] s");
  if (o.delay != 0 && !o.phase_delay.empty())
    throw UsageError("give --delay or --phase-delay, not both");
  if (!(o.sleepers >= 0) || o.sleepers > 100)
    throw UsageError("--sleepers must lie in [0, 100] m (0: none)");
}

void validate(const AlignOptions& o, double rate, double spacing) {
  if (o.wavelength_min <= 2 * spacing)
    throw UsageError("--wavelengths MIN MAX needs 2 * spacing < MIN < MAX");
  const double hi = o.bandpass_hi(rate);
  if (!(hi < rate / 2))
    throw UsageError("--bandpass HI " + format_number(hi) +
                     " must lie below the Nyquist frequency " + format_number(rate / 2) +
                     " (rate " + format_number(rate) + ")");
  if (!(hi > o.band_lo))  // only the default can get here: the rate is too low for it
    throw UsageError("the default band-pass " + format_number(o.band_lo) + " to " +
                     format_number(hi) + " Hz does not fit the rate " + format_number(rate) +
                     " Hz; give --bandpass LO HI");
}

void AlignOptions::register_on(cli::Parser& p) {
  p.option("channel", &channels, "ABA", "ABA channel to align (repeatable)",
           cli::Default::words("aba_left and aba_right, or the first"));
  p.option("ref-channel", &ref_channels, "NAME", "reference channel for each --channel",
           cli::Default::words("profile_SIDE, or the first"));
  p.option("out-name", &out_names, "NAME", "name of each added channel",
           cli::Default::words("the reference channel's name"));
  p.option("position", &position, "NAME", "position channel in m");
  p.option("max-shift", &max_shift, "M", "largest shift searched, in m");
  // Two options of the same shape: a band as two numbers, stored by a handler (so their
  // defaults are given to the parser from the values here).
  auto band = [&p](const std::string& name, double* lo, auto* hi, const std::string& help,
                   const cli::Default& shown) {
    p.option(
        name, 2, "LO HI", help,
        [name, lo, hi](auto v) {
          *lo = cli::to_double("--" + name, v[0]);
          *hi = cli::to_double("--" + name, v[1]);
        },
        shown);
  };
  band("wavelengths", &wavelength_min, &wavelength_max,
       "wavelength band (m) both are limited to for the correlation",
       cli::Default::value(
           std::vector<std::string>{format_number(wavelength_min), format_number(wavelength_max)}));
  band("bandpass", &band_lo, &band_hi, "band-pass (Hz) of the aligned reference in the time domain",
       cli::Default::words(format_number(band_lo) + " " + format_number(kBandHi) +
                           ", or 3/4 of the Nyquist frequency where " + format_number(kBandHi) +
                           " is not below it"));
  p.flag("per-channel", &per_channel, "estimate one shift (and curve) per channel pair");
  p.flag("rigid", &rigid, "apply the single shift only (the paper's method), no drift");
  p.option("drift-window", &drift.window, "M", "drift: correlation window");
  p.option("drift-hop", &drift.hop, "M", "drift: distance between windows");
  p.option("drift-search", &drift.search, "M", "drift: local shift searched about the rigid shift");
  p.option("drift-refine", &drift.refine, "M",
           "drift: local shift searched about the curve in later passes");
  p.option("delay", &delay, "S",
           "the ABA's lag behind the rail under the axle, a vehicle calibration");
  p.option("phase-delay", 1, "F:S,...",
           "the ABA's phase delay behind the rail per frequency (Hz:s pairs), a vehicle "
           "calibration (instead of --delay)",
           [this](auto v) { phase_delay = parse_phase_delay(v[0]); });
  p.option("sleepers", &sleepers, "M",
           "sleeper spacing whose passing lines are notched out of the correlation",
           cli::Default::words("0, none"));
  p.option("drift-knots", &drift.knots, "M", "drift: knot spacing of the curve");
  p.option("drift-curvature", &drift.curvature, "PER_M",
           "drift: curvature scale of the smoothness penalty",
           cli::Default::words("0, by cross-validation"));
  p.option("max-jump", &max_jump, "M",
           "position step beyond the speed's reach that marks a glitch");
  p.flag("all-frames", &all_frames,
         "write every frame, the reference channels NaN outside the segments (the default with "
         "several references)");
}

void AlignRun::register_on(cli::Parser& p) {
  p.option("reference", &references, "REF",
           "a surveyed segment's reference profile (space domain); repeat for each segment, "
           "required");
  align.register_on(p);
  p.option("report", &report, "FILE", "write each segment's shift, drift and confidence as JSON");
}

void run_align(const AlignRun& run, const stage::Pipe& pipe) {
  SegmentsReport report;
  // Made first: it checks the options before any file is opened.
  const auto stage = align_stage(run.references, run.align, report);
  std::optional<Output> report_file;
  if (!run.report.empty()) report_file.emplace(run.report);
  stage::run(*stage, pipe);
  for (const auto& w : report.warnings(Input::name_of(pipe.input)))
    std::cerr << "rtw-align: warning: " << w << "\n";
  if (report_file) {
    report_file->write(report.json());
    report_file->commit();
  }
}

}  // namespace rtw::align
