// rtw-defects: isolated rail defects along the track from one or more journeys, fused.
#include "rtw/cli/cli.hpp"
#include "rtw/condition/defects.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-defects [JOURNEY...] [--channel NAME[:left|right] ...] [--threshold S]\n"
    "                   [--min-depth M] [--tolerance M] [--marks OUT.rtw] [-o DEFECTS.csv]\n"
    "Finds welds, dipped joints, squats and corrugation along the track: the ABA as curvature\n"
    "a / v^2 integrated twice over distance (or a profile channel as it is), then a bank of\n"
    "matched filters in the space domain. Positions are on the track: the position channel as\n"
    "rtw-align corrected it. Several journeys are fused: a defect seen at the same place on\n"
    "several of them is one line with a higher confidence. Writes CSV: rail, kind, position,\n"
    "length, depth (m, + a dip), wavelength, confidence, journeys, passes, score. Reads standard\n"
    "input without JOURNEY.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-defects", kUsage, argc, argv);
  rtw::condition::DefectsOptions o;
  rtw::condition::DefectsRun run;
  o.register_on(tool.parser());
  run.register_on(tool.parser());
  return tool.run([&] {
    run.history = tool.command_line();
    rtw::condition::run_defects(run, o);
  });
}
