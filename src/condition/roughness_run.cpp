// rtw-roughness(1) over its file: the options it is told, the stream read block by block, the
// CSV written (rtw/condition/roughness.hpp, run_roughness).
#include <cstdio>
#include <optional>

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
         "estimate the roughness spectrally from an ABA channel (needs --transfer)");
  p.option("transfer", &transfer, "FILE", "--from-aba: the transfer (rtw-transfer(5))");
  p.option("window", &aba.window, "M",
           "--from-aba, --fit-transfer: the windows' length, m (0: the section's)");
  p.option("noise-density", &aba.noise.density, "S",
           "--from-aba, --fit-transfer: the sensor's white noise density, (m/s^2)^2/Hz");
  p.option("lowpass", &aba.noise.lowpass, "HZ",
           "--from-aba, --fit-transfer: the pre-processing's low-pass (the noise through it); 0 "
           "none");
  p.option("max-speed-change", &aba.max_speed_change, "F",
           "--from-aba, --fit-transfer: a window whose speed varies by more than F of its mean is "
           "left out");
  p.flag("fit-transfer", &fit_transfer,
         "fit the transfer on --train streams (ABA --channel, --reference) and write it");
  p.files("train", &train, "FILE", "--fit-transfer: a training stream (repeatable)");
  p.option("reference", &reference, "NAME", "--fit-transfer: the reference profile channel");
  p.option("contact-length", &fit.contact_length, "M",
           "--fit-transfer: the wheel's contact patch length (running mean), m");
  p.option(
      "line", 1, "M", "--fit-transfer: a wavelength no rail causes (the gear mesh), m; repeatable",
      [this](auto v) { fit.lines.push_back(cli::to_double("--line", v[0])); },
      cli::Default::words("none"));
  p.option("shortest-reference", &fit.shortest_reference, "M",
           "--fit-transfer: the shortest wavelength the reference is trusted at, m");
  p.option("despike", &fit.despike_length, "M",
           "--fit-transfer: the running median of the reference's despiking, m (0: none)");
  track.register_on(p, false);  // (an ABA is integrated with the default drift high-pass)
  p.input(&input);
  p.output(&output);
}

void RoughnessRun::validate() const {
  rough.validate();
  track.validate();
  aba.validate();
  if (from_aba && fit_transfer)
    throw UsageError("--from-aba and --fit-transfer exclude each other");
  if (from_aba && transfer.empty()) throw UsageError("--from-aba needs --transfer FILE");
  if (!from_aba && !transfer.empty()) throw UsageError("--transfer needs --from-aba");
  if (fit_transfer && train.empty()) throw UsageError("--fit-transfer needs --train FILE");
  if (!fit_transfer && !train.empty()) throw UsageError("--train needs --fit-transfer");
  if (fit_transfer) {
    TransferFitOptions f = fit;
    f.noise = aba.noise;
    f.validate();
  }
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
  const AbaTransfer transfer = read_transfer(run.transfer);
  return with_source(reader.source(), [&] {
    const std::string channel =
        run.channel.empty() ? default_aba_channel(reader.header()) : run.channel;
    return roughness_from_aba(reader, channel, transfer, run.track, run.rough, run.aba);
  });
}

// --fit-transfer: every training stream read block by block into the fit, the transfer written.
void fit_and_write(const RoughnessRun& run) {
  TransferFitOptions f = run.fit;
  f.noise = run.aba.noise;
  f.window = run.aba.window > 0 ? run.aba.window : run.rough.section;
  f.max_speed_change = run.aba.max_speed_change;
  std::string channel = run.channel;
  std::optional<TransferFit> fit;
  for (const auto& path : run.train)
    with_source(path, [&] {
      Input in(path);
      StreamReader reader(in);
      if (channel.empty()) channel = default_aba_channel(reader.header());
      if (!fit) fit.emplace(channel, run.reference, run.track, f);
      fit->add(reader);
    });
  const AbaTransfer t = fit->result();
  Output out(run.output);
  out.write(format_transfer(t));
  out.commit();
}

}  // namespace

void run_roughness(const RoughnessRun& run) {
  run.validate();
  if (run.fit_transfer) {
    fit_and_write(run);
    return;
  }
  Input in(run.input);
  StreamReader reader(in);
  if (run.from_aba) {
    const auto spectrum = spectrum_from_aba(run, reader);
    report_left_out("rtw-roughness", spectrum.left_out, spectrum.sections.size(),
                    "no window of steady speed");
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
