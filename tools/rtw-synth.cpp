// rtw-synth: a synthetic data set of journeys with a known truth (rtw-synth(1)).
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/synth/line.hpp"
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

struct Options {
  std::string out, seed = "1", track = "low", format, sensor = "iepe";
  rtw::synth::SynthOptions synth;
  void register_on(rtw::cli::Parser& p) {
    p.option("out", &out, "DIR", "the data set folder (required)");
    p.option("seed", &seed, "S", "random seed, a non-negative integer (default 1)");
    p.option("length", &synth.length, "M", "segment length in metres (default 100)");
    p.option("journeys", &synth.journeys, "N", "number of journeys (default 18)");
    p.option("track", &track, "CLASS", "track irregularity class: low (default) or high");
    p.rate("rate", &synth.rate, "HZ", "ABA sample rate (default 20625)");
    p.option("roughness", &synth.roughness_db, "DB",
             "roughness level re the ISO 3095 limit spectrum (default 0)");
    p.option("format", &format, "F",
             "journey sample format: f32 or f64 (default f32, with --line f64)");
    p.threads(&synth.threads);
    p.flag("ideal", &synth.ideal,
           "the paper's linear quarter car, rigid track, no noise: the same track truth");
    p.option("line", &synth.line, "KM",
             "one long journey along a line of KM km (0.2 to 1000; about 2.8 min per km) with "
             "stops and surveyed segments, instead of journeys over one segment");
    p.option("block", &synth.block, "N",
             "frames per block with --line (default 65536; does not change the output)");
    p.option("sensor", &sensor, "MODEL",
             "accelerometer: iepe (default; datasheet 1/f and white noise, analog high-passes) "
             "or ideal (white noise, no high-pass: data sets made before, bit for bit)");
  }
  void finish() {
    if (out.empty()) throw rtw::UsageError("--out DIR is required");
    if (track == "low")
      synth.track = rtw::synth::TrackClass::low;
    else if (track == "high")
      synth.track = rtw::synth::TrackClass::high;
    else
      throw rtw::UsageError("--track must be low or high, not '" + track + "'");
    if (sensor == "iepe")
      synth.sensor = rtw::synth::SensorModel::iepe;
    else if (sensor == "ideal")
      synth.sensor = rtw::synth::SensorModel::ideal;
    else
      throw rtw::UsageError("--sensor must be iepe or ideal, not '" + sensor + "'");
    if (!format.empty()) {
      synth.format = rtw::parse_format(format);
      if (!synth.format) throw rtw::UsageError("--format must be f32 or f64, not '" + format + "'");
    }
    if (seed.empty() || seed.size() > 19 ||
        seed.find_first_not_of("0123456789") != std::string::npos)
      throw rtw::UsageError("--seed must be a non-negative integer, not '" + seed + "'");
    synth.seed = std::stoull(seed);
    rtw::synth::validate(synth);
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-synth", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    o.finish();
    // The history records the canonical command (without --out): see rtw-synth(1).
    const std::string history = rtw::synth::canonical_command(o.synth);
    if (o.synth.line > 0)
      rtw::synth::write_line(o.synth, o.out, history);
    else
      rtw::synth::write_dataset(o.synth, o.out, history);
  });
}
