// rtw-roughness: third-octave rail roughness spectra per section of track beside ISO 3095.
#include "rtw/cli/cli.hpp"
#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-roughness [--channel NAME] [--section M] [--spacing M] [-i IN] [-o OUT.csv]\n"
    "Third-octave band roughness levels in dB re 1 um (EN 15610 processing: the spectrum of the\n"
    "profile along the track, 40 cm to 3.15 mm) for every whole section of M metres (default 20)\n"
    "on the track, beside the ISO 3095 limit. The input is a profile (unit m) in the space\n"
    "domain, or in the time domain with a position channel (less rtw-align's align_shift).\n"
    "CSV, one row per band: wavelength, limit, one column per section (s<START>), all, exceed.\n";

struct Options {
  std::string input = "-", output = "-", channel;
  rtw::condition::TrackOptions track{.spacing = 0.001};
  rtw::condition::RoughnessOptions rough;
  void register_on(rtw::cli::Parser& p) {
    p.option("channel", &channel, "NAME",
             "the profile channel (default profile_left, profile, or the first in m)");
    p.option("section", &rough.section, "M", "section length on the track, m (default 20)");
    p.option("spacing", &track.spacing, "M",
             "space grid for a time-domain stream, m (default 0.001, EN 15610's 1 mm)");
    p.option("min-speed", &track.min_speed, "V", "leave out frames slower than V m/s (default 1)");
    p.option("position", &track.position, "NAME", "position channel (default position)");
    p.option("speed", &track.speed, "NAME", "speed channel (default speed; else from position)");
    p.input(&input);
    p.output(&output);
  }
  void validate() const {
    if (!(rough.section > 0)) throw rtw::UsageError("--section must be positive");
    if (!(track.spacing > 0) || !(track.min_speed > 0))
      throw rtw::UsageError("--spacing and --min-speed must be positive");
  }
};

std::string default_channel(const rtw::Header& h) {
  const auto names = h.names(), units = h.units();
  for (const char* n : {"profile_left", "profile"})
    if (std::find(names.begin(), names.end(), n) != names.end()) return n;
  for (std::size_t c = 0; c < names.size(); ++c)
    if (units[c] == "m" && names[c] != "position") return names[c];
  throw rtw::DataError("no profile channel (unit m): name one with --channel");
}

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-roughness", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    o.validate();
    rtw::Input in(o.input);
    rtw::StreamReader reader(in);
    // The stream read block by block: memory follows a few sections, not the journey.
    const auto spectrum = rtw::with_source(reader.source(), [&] {
      const std::string channel = o.channel.empty() ? default_channel(reader.header()) : o.channel;
      return rtw::condition::roughness_stream(reader, channel, o.track, o.rough);
    });
    rtw::Output out(o.output);
    out.write(rtw::condition::roughness_csv(spectrum));
    out.commit();
  });
}
