// rtw-roughness: third-octave rail roughness spectra per section of track beside ISO 3095.
#include "rtw/cli/cli.hpp"
#include "rtw/condition/roughness.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-roughness [--channel NAME] [--section M] [--spacing M] [-i IN] [-o OUT.csv]\n"
    "Third-octave band roughness levels in dB re 1 um (EN 15610 processing: the spectrum of the\n"
    "profile along the track, 40 cm to 3.15 mm) for every whole section of M metres\n"
    "on the track, beside the ISO 3095 limit. The input is a profile (unit m) in the space\n"
    "domain, or in the time domain with a position channel (as rtw-align corrected it).\n"
    "CSV, one row per band: wavelength, limit, one column per section (s<START>), all, exceed.\n"
    "\n"
    "       rtw-roughness --from-aba --transfer FILE [--channel ABA] [--window M]\n"
    "                     [--noise-density S] [--lowpass HZ] [--section M] [-i IN] [-o OUT.csv]\n"
    "The levels estimated spectrally from an ABA (time domain, with position and speed): the\n"
    "ABA's band power less the sensor noise over the vehicle-track transfer (rtw-transfer(5)),\n"
    "with a 90 % interval per band and section (columns s<START>_lo, s<START>_hi); where the\n"
    "noise dominates, an upper bound.\n"
    "\n"
    "       rtw-roughness --fit-transfer --train FILE... [--channel ABA] [--reference NAME]\n"
    "                     [--line M]... [--contact-length M] [-o OUT.transfer]\n"
    "The transfer fitted on training pairs (the ABA and a reference profile of the same rail).\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-roughness", kUsage, argc, argv);
  rtw::condition::RoughnessRun run;
  run.register_on(tool.parser());
  return tool.run([&] { rtw::condition::run_roughness(run); });
}
