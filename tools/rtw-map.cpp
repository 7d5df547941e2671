// rtw-map: one track map from several passes' profile estimates, and its SD.
#include "rtw/cli/cli.hpp"
#include "rtw/map/map.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-map [--channel NAME] [options] PASS.rtw... [--report R.json] [-o MAP.rtw]\n"
    "Puts every pass's estimate (and its _sd and _valid companions) on one space grid at its\n"
    "track positions, registers each pass to the first by cross-correlation (a shift, then a\n"
    "drift curve; a pass that does not register is reported and left out), and fuses them per\n"
    "wavelength band, each pass weighted by its error in that band as the passes' mutual\n"
    "differences measure it. Writes a space-domain stream: NAME, NAME_sd, NAME_valid, passes.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-map", kUsage, argc, argv);
  rtw::map::MapOptions o;
  rtw::map::MapRun run;
  o.register_on(tool.parser());
  run.register_on(tool.parser());
  return tool.run([&] {
    run.history = tool.command_line();
    rtw::map::run_map(run, o);
  });
}
