// rtw-defects: isolated rail defects along the track from one or more journeys, fused.
#include "rtw/cli/cli.hpp"
#include "rtw/condition/defects.hpp"
#include "rtw/error.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-defects [JOURNEY...] [--channel NAME[:left|right] ...] [--threshold S]\n"
    "                   [--min-depth M] [--tolerance M] [--marks OUT.rtw] [-o DEFECTS.csv]\n"
    "Finds welds, dipped joints, squats and corrugation along the track: the ABA as curvature\n"
    "a / v^2 integrated twice over distance (or a profile channel as it is), then a bank of\n"
    "matched filters in the space domain. Positions are on the track: the position channel less\n"
    "rtw-align's align_shift. Several journeys are fused: a defect seen at the same place on\n"
    "several of them is one line with a higher confidence. Writes CSV: rail, kind, position,\n"
    "length, depth (m, + a dip), wavelength, confidence, journeys, passes, score. Reads standard\n"
    "input without JOURNEY.\n";

struct Options {
  std::vector<std::string> journeys;
  std::string output = "-", marks;
  bool whole = false;
  rtw::condition::DefectsOptions d;
  void register_on(rtw::cli::Parser& p) {
    p.option("channel", &d.channels, "NAME[:RAIL]",
             "search this channel (ABA m/s^2 or profile m; repeatable; default aba_left and "
             "aba_right)");
    p.option("threshold", &d.detect.threshold, "S",
             "detection threshold in robust standard deviations (default 5)");
    p.option("min-depth", &d.detect.min_depth, "M", "smallest depth reported, m (default 0)");
    p.option("tolerance", &d.tolerance, "M",
             "fusion distance of repeated journeys, m (default 0.5)");
    p.option("spacing", &d.track.spacing, "M",
             "space grid of a time-domain journey, m (default 0.002)");
    p.option("min-speed", &d.track.min_speed, "V",
             "leave out frames slower than V m/s (default 1)");
    p.option("drift-wavelength", &d.track.drift_wavelength, "M",
             "high-pass of the ABA's double integration, m (default 5)");
    p.option("position", &d.track.position, "NAME", "position channel (default position)");
    p.option("speed", &d.track.speed, "NAME", "speed channel (default speed; else from position)");
    p.option("marks", &marks, "OUT.rtw",
             "also write the journey with defect_left/defect_right channels (one JOURNEY only)");
    p.flag("whole", &whole,
           "read each journey whole (the reference route: memory grows with the journey)");
    p.output(&output);
    p.positional(&journeys, "JOURNEY");
  }
  void validate() {
    if (journeys.empty()) journeys.push_back("-");
    if (std::count(journeys.begin(), journeys.end(), "-") > 1)
      throw rtw::UsageError("standard input can be read only once");
    if (!marks.empty() && journeys.size() != 1)
      throw rtw::UsageError("--marks needs exactly one JOURNEY");
    if (!(d.tolerance > 0)) throw rtw::UsageError("--tolerance must be positive");
    if (!(d.detect.threshold > 0) || !(d.detect.min_depth >= 0))
      throw rtw::UsageError("--threshold must be positive and --min-depth not negative");
    if (!(d.track.spacing > 0) || !(d.track.min_speed > 0) || !(d.track.drift_wavelength > 0))
      throw rtw::UsageError("--spacing, --min-speed and --drift-wavelength must be positive");
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-defects", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    o.validate();
    rtw::condition::run_defects({o.journeys, o.output, o.marks, tool.command_line(), o.whole}, o.d);
  });
}
