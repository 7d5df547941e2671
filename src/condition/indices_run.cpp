// rtw-indices(1) over its file: the options it is told, the stream read whole and put on the
// track, the CSV written (rtw/condition/indices.hpp, run_indices).
#include "rtw/cli/cli.hpp"
#include "rtw/condition/indices.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"

namespace rtw::condition {

void IndicesRun::register_on(cli::Parser& p) {
  p.option("channel", &channel, "NAME",
           "the profile channel (without it profile_left, profile, or the first in m)");
  p.option("section", &indices.section, "M", "section length on the track, m");
  // The first --chord replaces the defaults; more add to it.
  p.option(
      "chord", 1, "M", "a chord length for the mid-chord versine, m (repeatable)",
      [this, first = true](auto v) mutable {
        if (first) indices.chords.clear(), first = false;
        indices.chords.push_back(cli::to_double("--chord", v[0]));
      },
      cli::Default::words("1, 3 and 10"));
  p.option("band-low", &indices.band_low, "HZ",
           "the processing band's low edge (0: none): the longest wavelength is speed / HZ");
  p.option("band-high", &indices.band_high, "HZ",
           "the processing band's high edge: the shortest wavelength is speed / HZ");
  track.register_on(p, false);
  p.input(&input);
  p.output(&output);
}

void IndicesRun::validate() const {
  indices.validate();
  track.validate();
}

void run_indices(const IndicesRun& run) {
  run.validate();
  const Signal s = read_signal(run.input);
  const std::string source = run.input == "-" ? "stdin" : run.input;
  const TrackIndices t = with_source(source, [&] {
    const std::string channel =
        run.channel.empty() ? default_profile_channel(s.header) : run.channel;
    return track_indices(track_profile(s, channel, run.track), run.indices);
  });
  // (only with a validity companion: otherwise nothing is said)
  report_left_out("rtw-indices", t.left_out, t.sections.size());
  Output out(run.output);
  out.write(indices_csv(t));
  out.commit();
}

}  // namespace rtw::condition
