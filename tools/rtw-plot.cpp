// rtw-plot: line plots of stream channels as PNG.
#include "rtw/cli/cli.hpp"
#include "rtw/plot/plot.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-plot -o FIG.png [--title T] [--range A B] [--x-label TEXT]\n"
    "       [--zoom START:LENGTH] [--panel-title TEXT] SERIES...\n"
    "       [--panel [--panel-title TEXT] SERIES...]...\n"
    "Draws each SERIES, FILE:CHANNEL[:label] (FILE - is standard input, read once for all\n"
    "its series), as a line over time (s) or distance (m); profiles\n"
    "(unit m) are shown in mm. --panel starts a new panel below, sharing the x axis. Long\n"
    "signals are drawn as their min/max envelope per pixel column, so short defects show;\n"
    "they are reduced to it as they are read, so memory does not grow with their length.\n"
    "A series whose stream has CHANNEL_valid is shaded where that is not 1, one with\n"
    "CHANNEL_sd drawn over its +-2 SD band; series are drawn in order, later on top.\n"
    "With --xy each SERIES is FILE.csv:XCOLUMN:YCOLUMN[:label], points joined in row order\n"
    "(spectra: --xy --log-x --reverse-x for wavelengths, long ones on the left).\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-plot", kUsage, argc, argv);
  rtw::plot::PlotOptions o;
  o.register_on(tool.parser());
  return tool.run([&] { rtw::plot::plot(o); });
}
