// rtw-synth: a synthetic data set of journeys with a known truth (rtw-synth(1)).
#include "rtw/cli/cli.hpp"
#include "rtw/synth/synth.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-synth --out DIR [--seed S] [--length M] [--journeys N] [--track low|high]\n"
    "                 [--rate HZ] [--roughness DB] [--format f32|f64] [--threads N]\n"
    "                 [--ideal] [--sensor iepe|ideal]\n"
    "       rtw-synth --out DIR --line KM [--seed S] [--track ..] [--rate HZ] [--block N] ...\n"
    "Simulates journeys of a shunter locomotive over a track segment with a known rail profile\n"
    "and writes DIR/manifest.csv, DIR/journey_NN.rtw, DIR/reference.rtw and DIR/truth/.\n"
    "With --line: one journey along a line of KM km with stops, the trolley on a few surveyed\n"
    "segments (DIR/segments.csv, DIR/reference_NN.rtw), in memory independent of its length.\n"
    "The same seed and options give byte-identical files.\n";

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-synth", kUsage, argc, argv);
  rtw::synth::CommandOptions o;
  o.register_on(tool.parser());
  return tool.run([&] { rtw::synth::run(o); });
}
