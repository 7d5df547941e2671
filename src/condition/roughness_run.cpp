// rtw-roughness(1) over its file: the options it is told, the stream read block by block, the
// CSV written (rtw/condition/roughness.hpp, run_roughness).
#include <algorithm>
#include <iostream>

#include "rtw/cli/cli.hpp"
#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/stage/companions.hpp"

namespace rtw::condition {
namespace {

std::string default_channel(const Header& h) {
  const auto names = h.names(), units = h.units();
  for (const char* n : {"profile_left", "profile"})
    if (std::find(names.begin(), names.end(), n) != names.end()) return n;
  for (std::size_t c = 0; c < names.size(); ++c)
    if (units[c] == "m" && names[c] != "position" && !stage::is_companion(names[c]))
      return names[c];
  throw DataError("no profile channel (unit m): name one with --channel");
}

}  // namespace

void RoughnessRun::register_on(cli::Parser& p) {
  p.option("channel", &channel, "NAME",
           "the profile channel (without it profile_left, profile, or the first in m)");
  p.option("section", &rough.section, "M", "section length on the track, m");
  track.register_on(p, false);  // (an ABA is integrated with the default drift high-pass)
  p.input(&input);
  p.output(&output);
}

void RoughnessRun::validate() const {
  rough.validate();
  track.validate();
}

void run_roughness(const RoughnessRun& run) {
  run.validate();
  Input in(run.input);
  StreamReader reader(in);
  // The stream read block by block: memory follows a few sections, not the journey.
  const auto spectrum = with_source(reader.source(), [&] {
    const std::string channel =
        run.channel.empty() ? default_channel(reader.header()) : run.channel;
    return roughness_stream(reader, channel, run.track, run.rough);
  });
  if (spectrum.left_out > 0)  // (only with a validity companion: otherwise nothing is said)
    std::cerr << "rtw-roughness: " << spectrum.left_out << " of "
              << spectrum.left_out + static_cast<long long>(spectrum.sections.size())
              << " whole sections left out: they hold samples the channel's _valid companion "
                 "marks invalid\n";
  Output out(run.output);
  out.write(roughness_csv(spectrum));
  out.commit();
}

}  // namespace rtw::condition
