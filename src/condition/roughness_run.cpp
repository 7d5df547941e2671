// rtw-roughness(1) over its file: the options it is told, the stream read block by block, the
// CSV written (rtw/condition/roughness.hpp, run_roughness).
#include <cstdio>

#include "rtw/cli/cli.hpp"
#include "rtw/condition/roughness.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"

namespace rtw::condition {

void RoughnessRun::register_on(cli::Parser& p) {
  p.option("channel", &channel, "NAME",
           "the profile channel (without it profile_left, profile, or the first in m)");
  p.option("section", &rough.section, "M", "section length on the track, m");
  p.flag("from-aba", &from_aba,
         "estimate the roughness spectrally from an ABA channel (needs --response)");
  p.option("response", &response, "FILE",
           "--from-aba: the forward Wiener response profile -> ABA (rtw-wiener(5))");
  p.option("window", &aba.window, "M", "--from-aba: the windows' length on the track, m");
  p.option("noise-density", &aba.noise.density, "S",
           "--from-aba: the sensor's white noise density, (m/s^2)^2/Hz");
  p.option("lowpass", &aba.noise.lowpass, "HZ",
           "--from-aba: the pre-processing's low-pass (the noise through it); 0 none");
  track.register_on(p, false);  // (an ABA is integrated with the default drift high-pass)
  p.input(&input);
  p.output(&output);
}

void RoughnessRun::validate() const {
  rough.validate();
  track.validate();
  aba.validate();
  if (from_aba && response.empty()) throw UsageError("--from-aba needs --response FILE");
  if (!from_aba && !response.empty()) throw UsageError("--response needs --from-aba");
}

namespace {

// The ABA channel --from-aba reads when none is named: aba_left, aba, or the first in m/s^2.
std::string default_aba_channel(const Header& h) {
  for (const char* name : {"aba_left", "aba"})
    if (h.find_channel(name)) return name;
  for (std::size_t i = 0; i < h.units().size(); ++i)
    if (h.units()[i] == "m/s^2") return h.names()[i];
  throw DataError("no ABA channel (unit m/s^2) to read --from-aba");
}

RoughnessSpectrum spectrum_from_aba(const RoughnessRun& run, StreamReader& reader) {
  const AbaTransfer transfer = with_source(run.response, [&] {
    return transfer_from_response(wiener::read_response(run.response), run.aba.noise);
  });
  return with_source(reader.source(), [&] {
    const std::string channel =
        run.channel.empty() ? default_aba_channel(reader.header()) : run.channel;
    const Signal s{reader.header(), reader.read_all()};
    return roughness_from_aba(s, channel, transfer, run.track, run.rough, run.aba);
  });
}

}  // namespace

void run_roughness(const RoughnessRun& run) {
  run.validate();
  Input in(run.input);
  StreamReader reader(in);
  if (run.from_aba) {
    const auto spectrum = spectrum_from_aba(run, reader);
    if (spectrum.left_out > 0)
      std::fprintf(
          stderr, "rtw-roughness: %lld of %zu whole sections left out: no window of steady speed\n",
          spectrum.left_out,
          static_cast<std::size_t>(spectrum.left_out) + spectrum.sections.size());
    Output out(run.output);
    out.write(roughness_csv(spectrum));
    out.commit();
    return;
  }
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
