// rtw-align: the trolley-measured reference profile onto the ABA time axis by cross-correlation.
#include <iostream>
#include <optional>

#include "rtw/align/align.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-align --reference REF [--channel ABA]... [--ref-channel NAME]... [options]\n"
    "                 < aba.rtw > aligned.rtw\n"
    "Estimates the vehicle's position error against the reference profile by cross-correlating\n"
    "the double-integrated ABA with the reference on the reference's distance grid: one shift,\n"
    "then (unless --rigid) a smooth drift curve through windowed local shifts. Adds the\n"
    "reference, sampled at every ABA frame's corrected position and band-passed like the ABA,\n"
    "as new channels, trimmed to the span where both exist.\n";

struct Options {
  std::string reference, report;
  rtw::align::AlignOptions align;
  void register_on(rtw::cli::Parser& p) {
    p.option("reference", &reference, "REF", "the reference profile (space domain), required");
    p.option("channel", &align.channels, "ABA",
             "ABA channel to align (repeatable; default aba_left and aba_right, or the first)");
    p.option("ref-channel", &align.ref_channels, "NAME",
             "reference channel for each --channel (default profile_SIDE, or the first)");
    p.option("out-name", &align.out_names, "NAME",
             "name of each added channel (default the reference channel's name)");
    p.option("position", &align.position, "NAME", "position channel in m (default position)");
    p.option("max-shift", &align.max_shift, "M", "largest shift searched, in m (default 5)");
    p.option("wavelengths", 2, "MIN MAX",
             "wavelength band (m) both are limited to for the correlation (default 0.1 3)",
             [this](auto v) {
               align.wavelength_min = rtw::cli::to_double("--wavelengths", v[0]);
               align.wavelength_max = rtw::cli::to_double("--wavelengths", v[1]);
             });
    p.option("bandpass", 2, "LO HI",
             "band-pass (Hz) of the aligned reference in the time domain (default 1 1000)",
             [this](auto v) {
               align.band_lo = rtw::cli::to_double("--bandpass", v[0]);
               align.band_hi = rtw::cli::to_double("--bandpass", v[1]);
             });
    p.flag("per-channel", &align.per_channel, "estimate one shift (and curve) per channel pair");
    p.flag("rigid", &align.rigid, "apply the single shift only (the paper's method), no drift");
    p.option("drift-window", &align.drift.window, "M", "drift: correlation window (default 6)");
    p.option("drift-hop", &align.drift.hop, "M", "drift: distance between windows (default 1)");
    p.option("drift-search", &align.drift.search, "M",
             "drift: local shift searched about the rigid shift (default 1)");
    p.option("drift-refine", &align.drift.refine, "M",
             "drift: local shift searched about the curve in later passes (default 0.1)");
    p.option("delay", &align.delay, "S",
             "the ABA's lag behind the rail under the axle, a vehicle calibration (default 0)");
    p.option("drift-knots", &align.drift.knots, "M",
             "drift: knot spacing of the curve (default 2)");
    p.option("drift-curvature", &align.drift.curvature, "PER_M",
             "drift: curvature scale of the smoothness penalty (default 0: by cross-validation)");
    p.option("max-jump", &align.max_jump, "M",
             "position step beyond the speed's reach that marks a glitch (default 1)");
    p.option("report", &report, "FILE", "write the shift, correlation and confidence as JSON");
  }
  void validate() const {
    if (reference.empty()) throw rtw::UsageError("--reference REF is required");
    if (!(align.max_shift > 0)) throw rtw::UsageError("--max-shift must be positive");
    if (!(align.band_hi > align.band_lo) || !(align.band_lo > 0))
      throw rtw::UsageError("--bandpass LO HI needs 0 < LO < HI");
    if (!align.rigid) rtw::align::validate(align.drift);  // before any input is read
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-align", kUsage, argc, argv);
  Options o;
  rtw::stage::Pipe pipe;
  o.register_on(tool.parser());
  tool.parser().input(&pipe.input);
  tool.parser().output(&pipe.output);
  return tool.run([&] {
    o.validate();
    rtw::align::AlignReport report;
    std::optional<rtw::Output> report_file;  // opened first: a bad path fails before the work
    if (!o.report.empty()) report_file.emplace(o.report);
    pipe.history = tool.command_line();
    rtw::stage::run(*rtw::align::align_stage(o.reference, o.align, report), pipe);
    const std::string source = pipe.input == "-" ? "stdin" : pipe.input;
    for (const auto& w : report.warnings)
      std::cerr << "rtw-align: warning: " << source << ": " << w << "\n";
    if (report.low_confidence)
      std::cerr << "rtw-align: warning: " << source << ": low confidence in the shift ("
                << report.pairs[0].shift.confidence << " < " << rtw::align::kLowConfidence << ")\n";
    if (report_file) {
      report_file->write(report.json());
      report_file->commit();
    }
  });
}
