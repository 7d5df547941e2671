// rtw-align: the trolley-measured reference profile onto the ABA time axis by cross-correlation.
#include "rtw/align/align.hpp"
#include "rtw/cli/cli.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-align --reference REF... [--channel ABA]... [--ref-channel NAME]... [options]\n"
    "                 < aba.rtw > aligned.rtw\n"
    "Estimates the vehicle's position error against the reference profile by cross-correlating\n"
    "the double-integrated ABA with the reference on the reference's distance grid: one shift,\n"
    "then (unless --rigid) a smooth drift curve through windowed local shifts. Adds the\n"
    "reference, sampled at every ABA frame's corrected position and band-passed like the ABA,\n"
    "as new channels, trimmed to the span where both exist. With several --reference segments\n"
    "(or --all-frames) every frame is written, the added channels NaN outside each segment\n"
    "passed; the recording streams through, holding only the frames of the segment passed.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-align", kUsage, argc, argv);
  rtw::align::AlignRun o;
  rtw::stage::Pipe pipe;
  o.register_on(tool.parser());
  tool.parser().input(&pipe.input);
  tool.parser().output(&pipe.output);
  return tool.run([&] {
    pipe.history = tool.command_line();
    rtw::align::run_align(o, pipe);
  });
}
