// rtw-synth's options: their ranges, their text in the files' headers and history, and the
// command line (CommandOptions), registered here so that the tool only parses and calls run().
#include <cmath>
#include <string>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/synth/line.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::synth {

void validate(const SynthOptions& o) {
  if (!(o.length > 0) || !std::isfinite(o.length))
    throw UsageError("--length must be a positive number of metres, not " +
                     format_number(o.length));
  if (o.length < 5) throw UsageError("--length must be at least 5 m");
  if (o.length > 2000) throw UsageError("--length must be at most 2000 m");
  if (o.journeys < 1)
    throw UsageError("--journeys must be at least 1, not " + std::to_string(o.journeys));
  if (o.journeys > 999) throw UsageError("--journeys must be at most 999");
  if (!(o.rate >= 1000) || !(o.rate <= 100000))
    throw UsageError("--rate must be between 1000 and 100000 Hz, not " + format_number(o.rate));
  if (!std::isfinite(o.roughness_db) || std::abs(o.roughness_db) > 60)
    throw UsageError("--roughness must be a level offset between -60 and 60 dB");
  if (o.threads < 0) throw UsageError("--threads must not be negative");
  if (o.line) {
    if (!(*o.line >= 0.2) || !(*o.line <= 1000))
      throw UsageError("--line must be between 0.2 and 1000 km, not " + format_number(*o.line));
    if (o.length != SynthOptions{}.length || o.journeys != SynthOptions{}.journeys)
      throw UsageError("--length and --journeys do not apply to --line (one journey)");
  }
  if (o.block < 1024 || o.block > (1 << 22))
    throw UsageError("--block must be between 1024 and 4194304 frames");
}

std::string options_text(const SynthOptions& o) {
  if (o.line)
    return "line=" + format_number(*o.line) +
           " track=" + (o.track == TrackClass::high ? "high" : "low") +
           " rate=" + format_number(o.rate) + " roughness=" + format_number(o.roughness_db) +
           " format=" + to_string(o.journey_format()) + (o.ideal ? " ideal" : "") +
           " sensor=" + to_string(o.sensor);
  return "length=" + format_number(o.length) + " journeys=" + std::to_string(o.journeys) +
         " track=" + (o.track == TrackClass::high ? "high" : "low") +
         " rate=" + format_number(o.rate) + " roughness=" + format_number(o.roughness_db) +
         " format=" + to_string(o.journey_format()) + (o.ideal ? " ideal" : "") +
         " sensor=" + to_string(o.sensor);
}

std::string canonical_command(const SynthOptions& o) {
  if (o.line)
    return "rtw-synth --seed " + std::to_string(o.seed) + " --line " + format_number(*o.line) +
           " --track " + (o.track == TrackClass::high ? "high" : "low") + " --rate " +
           format_number(o.rate) + " --roughness " + format_number(o.roughness_db) + " --format " +
           to_string(o.journey_format()) + (o.ideal ? " --ideal" : "") + " --sensor " +
           to_string(o.sensor);
  return "rtw-synth --seed " + std::to_string(o.seed) + " --length " + format_number(o.length) +
         " --journeys " + std::to_string(o.journeys) + " --track " +
         (o.track == TrackClass::high ? "high" : "low") + " --rate " + format_number(o.rate) +
         " --roughness " + format_number(o.roughness_db) + " --format " +
         to_string(o.journey_format()) + (o.ideal ? " --ideal" : "") + " --sensor " +
         to_string(o.sensor);
}

void CommandOptions::register_on(cli::Parser& p) {
  p.option("out", &out, "DIR", "the data set folder (required)");
  p.option("seed", &seed, "S", "random seed, a non-negative integer");
  p.option("length", &synth.length, "M", "segment length in metres");
  p.option("journeys", &synth.journeys, "N", "number of journeys");
  p.option("track", &track, "CLASS", "track irregularity class: low or high");
  p.rate("rate", &synth.rate, "HZ", "ABA sample rate");
  p.option("roughness", &synth.roughness_db, "DB",
           "roughness level re the ISO 3095 limit spectrum");
  p.option("format", &format, "F",
           "journey sample format: f32 or f64 (f32 for segments, f64 with --line)");
  p.threads(&synth.threads);
  p.flag("ideal", &synth.ideal,
         "the paper's linear quarter car, rigid track, no noise: the same track truth");
  // A handler, not a target: an explicit --line 0 must be refused, not taken for "not given".
  p.option("line", 1, "KM",
           "one long journey along a line of KM km (0.2 to 1000; about 2.8 min per km) with "
           "stops and surveyed segments, instead of journeys over one segment",
           [this](auto v) { synth.line = cli::to_double("--line", v[0]); });
  p.option("block", &synth.block, "N",
           "frames per block of a journey (does not change the output)");
  p.option("sensor", &sensor, "MODEL",
           "accelerometer: iepe (datasheet 1/f and white noise, analog high-passes) "
           "or ideal (white noise, no high-pass: data sets made before, bit for bit)");
}

SynthOptions CommandOptions::resolve() const {
  if (out.empty()) throw UsageError("--out DIR is required");
  SynthOptions s = synth;
  if (track == "low")
    s.track = TrackClass::low;
  else if (track == "high")
    s.track = TrackClass::high;
  else
    throw UsageError("--track must be low or high, not '" + track + "'");
  if (sensor == "iepe")
    s.sensor = SensorModel::iepe;
  else if (sensor == "ideal")
    s.sensor = SensorModel::ideal;
  else
    throw UsageError("--sensor must be iepe or ideal, not '" + sensor + "'");
  if (!format.empty()) {
    s.format = parse_format(format);
    if (!s.format) throw UsageError("--format must be f32 or f64, not '" + format + "'");
  }
  if (seed.empty() || seed.size() > 19 || seed.find_first_not_of("0123456789") != std::string::npos)
    throw UsageError("--seed must be a non-negative integer, not '" + seed + "'");
  s.seed = std::stoull(seed);
  validate(s);
  return s;
}

void run(const CommandOptions& c) {
  const SynthOptions o = c.resolve();
  // The history records the canonical command (without --out): see rtw-synth(1).
  const std::string history = canonical_command(o);
  if (o.line)
    write_line(o, c.out, history);
  else
    write_dataset(o, c.out, history);
}

dsp::SensorResponse simulated_sensor(const SynthOptions& o) {
  dsp::SensorResponse s;
  if (o.sensor == SensorModel::iepe && !o.ideal)
    s.highpass = {o.iepe.sensor_highpass(), o.iepe.daq_coupling};
  return s;
}

}  // namespace rtw::synth
