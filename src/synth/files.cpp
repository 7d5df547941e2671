// The files of rtw-synth(1)'s data sets that the segment journeys (dataset.cpp) and the line
// (line.cpp) share: the headers, the tables of truth/ and the manifest, the folder renamed into
// place.
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>

#include "common.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/version.hpp"

namespace rtw::synth::detail {

std::string two_digits(int id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%02d", id);
  return buf;
}

// The accelerometer as the files' headers record it.
std::string sensor_text(const SynthOptions& o) {
  if (o.sensor == SensorModel::iepe) return o.iepe.describe(o.rate);
  return "ideal white=" + format_number(SensorParams{}.noise) +
         "m/s^2 rms per sample, no high-pass, bias per sensor";
}

Header base_header(const Header& h0, const SynthOptions& o, const std::string& command_line) {
  Header h = h0;
  h.set("synth_version", kVersion);
  h.set("synth_seed", std::to_string(o.seed));
  h.set("synth_options", options_text(o));
  h.set("synth_sensor", sensor_text(o));
  h.add_history(command_line);
  if (o.line) h.set("synth_line", format_number(*o.line) + " km");
  return h;
}

Header journey_header(const SynthOptions& o, const std::string& command_line, int id,
                      const std::string& direction, const std::string& speed_class,
                      const std::string& split) {
  Header h = Header::make(4, Domain::time, o.rate, o.journey_format());
  h.set_channels({"aba_left", "aba_right", "position", "speed"}, {"m/s^2", "m/s^2", "m", "m/s"});
  h = base_header(h, o, command_line);
  h.set("journey", std::to_string(id));
  h.set("direction", direction);
  h.set("speed_class", speed_class);
  h.set("split", split);
  return h;
}

void write_frames(const std::string& path, const Header& h,
                  const std::vector<const Eigen::VectorXd*>& columns) {
  Output out(path);
  StreamWriter w(out, h);
  const Eigen::Index n = columns.empty() ? 0 : columns[0]->size();
  Frames block;
  for (Eigen::Index i0 = 0; i0 < n; i0 += kBlockFrames) {
    const Eigen::Index m = std::min(kBlockFrames, n - i0);
    block.resize(m, static_cast<Eigen::Index>(columns.size()));
    for (std::size_t c = 0; c < columns.size(); ++c)
      block.col(static_cast<Eigen::Index>(c)) = columns[c]->segment(i0, m);
    w.write(block);
  }
  out.commit();
}

bool is_dataset(const fs::path& p) {
  return fs::is_regular_file(p / "manifest.csv") && fs::is_directory(p / "truth");
}

void check_target(const std::string& dir) {
  std::error_code ec;
  const fs::path p(dir);
  if (!fs::exists(p, ec)) return;
  if (!fs::is_directory(p, ec)) throw DataError(dir, "exists and is not a folder");
  if (!fs::is_empty(p, ec) && !is_dataset(p))
    throw DataError(dir, "exists and is not an rtw-synth data set; not replacing it");
}

std::string output_folder(const std::string& dir_in) {
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (dir.empty()) throw UsageError("--out needs a folder name");
  check_target(dir);
  return dir;
}

void make_truth_folder(const TempDir& tmp, const std::string& dir) {
  if (!fs::create_directory(tmp.path() + "/truth"))
    throw DataError(dir, "cannot create the truth folder");
}

void csv_row(Output& out, const std::vector<std::string>& fields) {
  out.write(csv_line(fields));
}

namespace {

using Row = std::function<void(const std::string& name, double value, const std::string& unit)>;

void vehicle_rows(const Row& row, const Vehicle& vehicle, const SynthOptions& o) {
  const auto& p = vehicle.track;
  const auto& s = vehicle.sensor;
  row("m_s", p.m_s, "kg");
  row("m_w", p.m_w, "kg");
  row("k_p", p.k_p, "N/m");
  row("c_p", p.c_p, "N s/m");
  row("c_h", p.c_h, "N/m^1.5");
  row("k_lin", p.k_lin(), "N/m");
  row("static_load", p.static_load(), "N");
  row("static_deflection", p.static_deflection(), "m");
  row("m_r", p.m_r, "kg");
  row("k_pad", p.k_pad, "N/m");
  row("c_pad", p.c_pad, "N s/m");
  row("m_sl", p.m_sl, "kg");
  row("k_b", p.k_b, "N/m");
  row("c_b", p.c_b, "N s/m");
  row("sleeper_spacing", p.sleeper_spacing, "m");
  row("support_variation", p.support_variation, "-");
  row("sensor_noise", s.noise, "m/s^2");
  row("sensor_lowpass", std::min(s.lowpass, 0.4 * o.rate), "Hz");
  row("sensor_bias_left", vehicle.bias[0], "m/s^2");
  row("sensor_bias_right", vehicle.bias[1], "m/s^2");
  row("tone_amplitude", s.tone_amplitude, "m/s^2 at 7 m/s");
  row("tone_gain_left", vehicle.tone_gain[0], "-");
  row("tone_gain_right", vehicle.tone_gain[1], "-");
  row("gear_teeth", s.gear_teeth, "-");
  row("wheel_radius", s.wheel_radius, "m");
  row("oor_amplitude", s.oor_amplitude, "m");
  row("oor_harmonics", s.oor_harmonics, "-");
}

void sensor_rows(Output& out, const SynthOptions& o) {
  auto row = [&](const std::string& k, double v, const std::string& u) {
    csv_row(out, {k, format_number(v), u});
  };
  csv_row(out, {"sensor_model", to_string(o.sensor), "-"});
  if (o.sensor == SensorModel::iepe) {
    const auto& q = o.iepe;
    row("sensor_sensitivity", q.sensitivity, "V/g");
    row("sensor_range", q.range, "g");
    row("sensor_broadband_noise", q.broadband_noise, "g rms");
    row("sensor_noise_band_low", q.noise_band_low, "Hz");
    row("sensor_noise_band_high", q.noise_band_high, "Hz");
    row("sensor_discharge_time_constant", q.discharge_time_constant, "s");
    row("sensor_highpass", q.sensor_highpass(), "Hz");
    row("sensor_white", q.sensor_white(), "(m/s^2)^2/Hz");
    row("sensor_flicker_corner", q.flicker_corner, "Hz");
    row("daq_noise_density", q.daq_noise_density, "V/sqrt(Hz)");
    row("daq_white", q.daq_white(), "(m/s^2)^2/Hz");
    row("daq_coupling", q.daq_coupling, "Hz");
    row("flicker_lowest", q.flicker_lowest, "Hz");
    row("flicker_top", q.flicker_top(o.rate), "Hz");
    row("flicker_sections_per_decade", q.sections_per_decade, "-");
  }
}

}  // namespace

void write_parameters(const std::string& path, const SynthOptions& o, const Vehicle& vehicle,
                      const std::vector<Param>& extent, double lambda_max,
                      const std::vector<Param>& grid, std::optional<double> trolley_offset) {
  Output out(path);
  csv_row(out, {"name", "value", "unit"});
  auto row = [&](const std::string& k, double v, const std::string& u) {
    csv_row(out, {k, format_number(v), u});
  };
  row("seed", static_cast<double>(o.seed), "-");
  for (const auto& e : extent) row(e.name, e.value, e.unit);
  row("rate", o.rate, "Hz");
  row("track_a_v", GermanSpectrum::of(o.track).a_v, "m rad");
  row("track_w_c", GermanSpectrum::of(o.track).w_c, "rad/m");
  row("track_w_r", GermanSpectrum::of(o.track).w_r, "rad/m");
  row("irregularity_lambda_min", kIrregularityMin, "m");
  row("irregularity_lambda_max", lambda_max, "m");
  row("coherence_wavelength", kCoherenceWavelength, "m");
  row("roughness_offset", o.roughness_db, "dB");
  row("truth_spacing", kTruthSpacing, "m");
  for (const auto& g : grid) row(g.name, g.value, g.unit);
  row("contact_filter_length", kContactLength, "m");
  vehicle_rows(row, vehicle, o);
  row("trolley_spacing", kTrolleySpacing, "m");
  row("trolley_noise", kTrolleyNoise, "m");
  if (trolley_offset) row("trolley_offset", *trolley_offset, "m");
  row("trolley_spikes_per_metre", kSpikesPerMetre, "1/m");
  row("gnss_offset_sigma", kGnssOffsetSigma, "m");
  // The accelerometer's parameters come last, so the rows above keep the layout of data sets
  // made before the IEPE sensor.
  sensor_rows(out, o);
  out.commit();
}

void write_sensor(const std::string& path, const SynthOptions& o) {
  Output out(path);
  out.write(dsp::format_sensor(simulated_sensor(o)));
  out.commit();
}

void write_manifest(const std::string& path, const std::vector<ManifestRow>& rows) {
  Output out(path);
  csv_row(out, {"journey", "file", "direction", "speed_class", "mean_speed", "split", "duration"});
  for (const auto& r : rows)
    csv_row(out, {two_digits(r.journey), r.file, r.direction, r.speed_class,
                  format_number(r.mean_speed), r.split, format_number(r.duration)});
  out.commit();
}

void write_defects(const std::string& path, const std::vector<Defect>& defects) {
  Output out(path);
  csv_row(out, {"rail", "kind", "position", "length", "depth", "wavelength"});
  for (const auto& d : defects)
    csv_row(out, {d.rail == 0 ? "left" : "right", to_string(d.kind), format_number(d.position),
                  format_number(d.length), format_number(d.depth), format_number(d.wavelength)});
  out.commit();
}

void write_journeys(const std::string& path, const std::string& speed_column,
                    const std::string& period_column, const std::vector<JourneyRow>& rows) {
  Output out(path);
  csv_row(out, {"journey", "start_position", "end_position", speed_column, "gnss_offset",
                "drift_amplitude", period_column, "drift_phase", "speed_scale_error",
                "cvode_steps_left", "cvode_steps_right", "lost_contact_left", "lost_contact_right",
                "max_abs_aba_left", "max_abs_aba_right"});
  for (const auto& r : rows) {
    const JourneyTotals& t = r.totals;
    csv_row(out,
            {std::to_string(r.id), format_number(r.start), format_number(t.end),
             format_number(r.speed), format_number(r.gnss.offset), format_number(r.gnss.amplitude),
             format_number(r.gnss.period), format_number(r.gnss.phase),
             format_number(r.gnss.scale_error), std::to_string(t.steps[0]),
             std::to_string(t.steps[1]), std::to_string(t.lost[0]), std::to_string(t.lost[1]),
             format_number(t.max_abs_aba[0]), format_number(t.max_abs_aba[1])});
  }
  out.commit();
}

void publish(TempDir& tmp, const std::string& dir) {
  // Present the data set only now, complete: mkdtemp made the folder 0700.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(tmp.path().c_str(), 0777 & ~mask);
  ::chmod((tmp.path() + "/truth").c_str(), 0777 & ~mask);
  check_target(dir);
  std::error_code ec;
  std::string old;
  if (fs::exists(dir, ec)) {
    old = dir + ".old.XXXXXX";
    if (!::mkdtemp(old.data()) || ::rename(dir.c_str(), old.c_str()) != 0)
      throw DataError(dir,
                      std::string("cannot move the old data set aside: ") + std::strerror(errno));
  }
  if (::rename(tmp.path().c_str(), dir.c_str()) != 0)
    throw DataError(dir, std::string("cannot rename into place: ") + std::strerror(errno));
  tmp.release();
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace rtw::synth::detail
