// rtw-roughness(1) over its file: the options it is told, the stream read block by block, the
// CSV written (rtw/condition/roughness.hpp, run_roughness).
#include "rtw/cli/cli.hpp"
#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"

namespace rtw::condition {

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
        run.channel.empty() ? default_profile_channel(reader.header()) : run.channel;
    return roughness_stream(reader, channel, run.track, run.rough);
  });
  // (only with a validity companion: otherwise nothing is said)
  report_left_out("rtw-roughness", spectrum.left_out, spectrum.sections.size());
  Output out(run.output);
  out.write(roughness_csv(spectrum));
  out.commit();
}

}  // namespace rtw::condition
