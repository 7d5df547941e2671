// rtw-indices: track-geometry indices per section of track from a profile.
#include "rtw/cli/cli.hpp"
#include "rtw/condition/indices.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-indices [--channel NAME] [--section M] [--chord M]... [--band-low HZ]\n"
    "                   [--band-high HZ] [--spacing M] [-i IN] [-o OUT.csv]\n"
    "Track-geometry indices of a profile for every whole section of M metres on the track: the\n"
    "RMS and peak of the profile in wavelength bands, mid-chord versines, the peak-to-valley in\n"
    "the rail-reprofiling bands and the isolated-defect peak, in mm, each only where the\n"
    "recording's speed and processing band carry it. The input is a profile (unit m) in the\n"
    "space domain, or in the time domain with a position channel. CSV, one row per section.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-indices", kUsage, argc, argv);
  rtw::condition::IndicesRun run;
  run.register_on(tool.parser());
  return tool.run([&] { rtw::condition::run_indices(run); });
}
