// rtw-map(1) as a program: its options, the passes read, registered and fused, the map and the
// report written (rtw/map/map.hpp).
#include <iostream>
#include <optional>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/json.hpp"
#include "rtw/map/map.hpp"

namespace rtw::map {

void MapOptions::register_on(cli::Parser& p) {
  p.option("channel", &channel, "NAME", "the estimate channel of every pass (unit m)");
  track.register_on(p, false);
  p.option("max-shift", &max_shift, "M", "largest shift between passes searched, in m");
  p.option(
      "wavelengths", 2, "LO HI", "wavelength band (m) of the registration's correlation",
      [this](auto v) {
        wavelength_min = cli::to_double("--wavelengths", v[0]);
        wavelength_max = cli::to_double("--wavelengths", v[1]);
      },
      cli::Default::value(
          std::vector<std::string>{format_number(wavelength_min), format_number(wavelength_max)}));
  p.flag("no-register", &no_register, "take every pass's positions as they are");
  p.option("weights", &weights, "hat|equal",
           "each band's weights: from the passes' mutual differences, or equal");
  std::vector<std::string> shown;
  for (double b : bands) shown.push_back(format_number(b));
  p.option(
      "bands", cli::Parser::kMany, "M...", "fusion band edges, wavelengths in m, decreasing",
      [this](auto v) {
        bands.clear();
        for (const auto& s : v) bands.push_back(cli::to_double("--bands", s));
      },
      cli::Default::value(shown));
}

void MapOptions::validate() const {
  track.validate();
  if (channel.empty()) throw UsageError("--channel must name a channel");
  if (weights != "hat" && weights != "equal")
    throw UsageError("--weights must be hat or equal, not '" + weights + "'");
  if (!(max_shift > 0 && max_shift <= 100)) throw UsageError("--max-shift must lie in (0, 100] m");
  if (!(wavelength_min > 2 * track.spacing && wavelength_max > wavelength_min))
    throw UsageError("--wavelengths LO HI: LO above twice --spacing, HI above LO");
  for (std::size_t i = 0; i < bands.size(); ++i)
    if (!(bands[i] > 2 * track.spacing) || (i > 0 && !(bands[i] < bands[i - 1])))
      throw UsageError("--bands: wavelengths decreasing, each above twice --spacing");
  align::validate(drift);
}

std::string MapReport::json() const {
  json::Array edges;
  for (double b : bands) edges.add(b);
  json::Array list;
  for (const auto& p : passes) {
    json::Array sd, weight;
    for (double v : p.band_sd) sd.add(v);
    for (double v : p.weight) weight.add(v);
    json::Object o;
    o.add("source", p.source).add("status", p.status);
    if (!p.reason.empty()) o.add("reason", p.reason);
    o.add("mode", p.mode)
        .add("shift_m", p.shift_m)
        .add("peak", p.peak)
        .add("confidence", p.confidence)
        .add("correction_rms_m", p.correction_rms)
        .add("samples", p.samples)
        .add("band_sd_m", sd)
        .add("weight", weight);
    list.add(o);
  }
  json::Object root;
  root.add("bands_m", edges).add("sd_model", sd_model).add("passes", list);
  return root.str() + "\n";
}

void MapRun::register_on(cli::Parser& p) {
  p.option("report", &report, "FILE", "write a JSON report of every pass here");
  p.flag("compare", &compare, "compare two maps, BEFORE and AFTER: write the changes (CSV)");
  p.option("difference", &difference, "FILE", "with --compare: write the difference map here");
  std::vector<std::string> shown;
  for (double l : changes.lengths) shown.push_back(format_number(l));
  p.option(
      "lengths", cli::Parser::kMany, "M...", "with --compare: the changes' lengths looked for, m",
      [this](auto v) {
        changes.lengths.clear();
        for (const auto& s : v) changes.lengths.push_back(cli::to_double("--lengths", s));
      },
      cli::Default::value(shown));
  p.option("threshold", &changes.threshold, "S",
           "with --compare: the least score (robust SDs) of a change listed");
  p.option("min-depth", &changes.min_depth, "M",
           "with --compare: the least depth change listed, m");
  p.output(&output);
  p.positional(&passes, "PASS", 1);
}

namespace {

void validate(const MapRun& run, const MapOptions& o) {
  o.validate();
  if (!run.compare) {
    if (!run.difference.empty()) throw UsageError("--difference needs --compare");
    return;
  }
  if (run.passes.size() != 2)
    throw UsageError("--compare takes two maps, BEFORE and AFTER, not " +
                     std::to_string(run.passes.size()));
  for (double l : run.changes.lengths)
    if (!(l >= o.track.spacing && l <= 100))
      throw UsageError("--lengths: each from --spacing to 100 m");
  if (!(run.changes.threshold > 0)) throw UsageError("--threshold must be positive");
  if (!(run.changes.min_depth >= 0)) throw UsageError("--min-depth must be >= 0");
}

std::string compare_json(const PassReport& r, const Comparison& c, const CompareOptions& o) {
  json::Array lengths, noise;
  for (double l : o.lengths) lengths.add(l);
  for (double v : c.noise) noise.add(v);
  json::Object root;
  root.add("status", r.status);
  if (!r.reason.empty()) root.add("reason", r.reason);
  root.add("mode", r.mode)
      .add("shift_m", r.shift_m)
      .add("peak", r.peak)
      .add("confidence", r.confidence)
      .add("correction_rms_m", r.correction_rms)
      .add("lengths_m", lengths)
      .add("noise_m", noise)
      .add("threshold", o.threshold)
      .add("changes", c.changes.size());
  return root.str() + "\n";
}

// Every file on the grid (to_grid), errors named by file; `first` gets the first one's header.
std::vector<GridPass> read_grids(const std::vector<std::string>& paths, const MapOptions& o,
                                 Header& first) {
  std::vector<GridPass> grids;
  for (const auto& path : paths) {
    Input in(path);
    StreamReader reader(in);
    with_source(reader.source(), [&] {
      const Signal s{reader.header(), reader.read_all()};
      if (grids.empty()) first = s.header;
      grids.push_back(to_grid(s, reader.source(), o));
    });
  }
  return grids;
}

// rtw-map --compare: AFTER registered onto BEFORE, the changes and the difference written.
void run_compare(const MapRun& run, const MapOptions& o, std::optional<Output>& report_file) {
  Header first;
  std::vector<GridPass> maps = read_grids(run.passes, o, first);
  PassReport r{.source = run.passes[1], .status = "registered"};
  if (!o.no_register) register_pass(maps[0], maps[1], o.track.spacing, o, r);
  if (r.status == "left out")
    throw DataError(run.passes[1] + ": " + r.reason + " (compare them with --no-register)");
  const Comparison c = compare(maps[0], maps[1], o.track.spacing, run.changes);
  std::optional<Output> difference;
  if (!run.difference.empty()) difference.emplace(run.difference);
  Output out(run.output);
  out.write(changes_csv(c.changes));
  if (difference) {
    Header h = first;
    h.set_start(static_cast<double>(c.first) * o.track.spacing);
    h.set_channels({"difference", "difference_sd", "difference_valid"}, {"m", "m", "-"});
    h.add_history(run.history);
    Frames f(c.difference.size(), 3);
    f.col(0) = c.difference, f.col(1) = c.sd, f.col(2) = c.valid;
    StreamWriter writer(*difference, h);
    writer.write(f);
    difference->commit();
  }
  out.commit();
  if (report_file) {
    report_file->write(compare_json(r, c, run.changes));
    report_file->commit();
  }
}

}  // namespace

void run_map(const MapRun& run, const MapOptions& o) {
  validate(run, o);
  std::optional<Output> report_file;
  if (!run.report.empty()) report_file.emplace(run.report);
  if (run.compare) return run_compare(run, o, report_file);
  Header first;
  std::vector<GridPass> passes = read_grids(run.passes, o, first);
  MapReport report;
  for (const auto& p : passes) report.passes.push_back({.source = p.source});
  for (std::size_t i = 1; i < passes.size(); ++i) {
    PassReport& r = report.passes[i];
    r.status = "registered";
    if (!o.no_register) register_pass(passes[0], passes[i], o.track.spacing, o, r);
    if (r.status == "left out")
      std::cerr << "rtw-map: warning: " << r.source << ": left out: " << r.reason << "\n";
  }
  const Map map = fuse(passes, o, report);
  Header h = first;
  h.set_domain(Domain::space);
  h.set_rate(1.0 / o.track.spacing);
  h.set_start(static_cast<double>(map.first) * o.track.spacing);
  h.set_channels({o.channel, o.channel + "_sd", o.channel + "_valid", "passes"},
                 {"m", "m", "-", "-"});
  h.set("map_passes", std::to_string(passes.size()));
  h.set("map_sd", report.sd_model);
  h.add_history(run.history);
  Frames f(map.profile.size(), 4);
  f.col(0) = map.profile, f.col(1) = map.sd, f.col(3) = map.passes;
  f.col(2) = (map.passes.array() > 0).cast<double>();
  Output out(run.output);
  StreamWriter writer(out, h);
  writer.write(f);
  out.commit();
  if (report_file) {
    report_file->write(report.json());
    report_file->commit();
  }
}

}  // namespace rtw::map
