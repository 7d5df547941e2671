// CSV and raw samples to streams and back: rtw-convert's library (rtw/convert/convert.hpp).
#include "rtw/convert/convert.hpp"

#include <algorithm>
#include <cmath>

#include "rtw/cli/cli.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"

namespace rtw {
namespace {

// Snap a rate derived from printed axis values to the whole number it is meant to be.
double tidy_rate(double rate) {
  double whole = std::round(rate);
  return std::abs(rate - whole) <= 1e-9 * rate ? whole : rate;
}

struct CsvLayout {
  std::vector<std::string> names;  // written channels
  std::vector<int> columns;        // CSV column of each written channel
  std::vector<double> factors;     // scale of each written channel
  int axis = -1;
};

CsvLayout plan_columns(const std::vector<std::string>& csv_columns, const CsvImportOptions& o,
                       const std::string& source) {
  CsvLayout lay;
  auto find = [&](const std::string& name, const char* what) {
    for (std::size_t i = 0; i < csv_columns.size(); ++i)
      if (csv_columns[i] == name) return static_cast<int>(i);
    throw DataError(source, std::string(what) + ": no column '" + name + "'");
  };
  if (!o.axis.empty()) lay.axis = find(o.axis, "--axis");
  for (const auto& [old_name, new_name] : o.rename) find(old_name, "--rename");
  for (const auto& [name, factor] : o.scale) find(name, "--scale");
  for (std::size_t i = 0; i < csv_columns.size(); ++i) {
    if (static_cast<int>(i) == lay.axis) continue;
    std::string name = csv_columns[i];
    double factor = 1.0;
    for (const auto& [n, f] : o.scale)
      if (n == name) factor = f;
    for (const auto& [old_name, new_name] : o.rename)
      if (old_name == name) name = new_name;
    lay.names.push_back(name);
    lay.columns.push_back(static_cast<int>(i));
    lay.factors.push_back(factor);
  }
  if (lay.names.empty()) throw DataError(source, "no data columns");
  return lay;
}

Header csv_header(const CsvLayout& lay, const CsvImportOptions& o, double rate, double start,
                  const std::string& source) {
  try {
    Header h = Header::make(static_cast<int>(lay.names.size()), o.domain, rate, o.format);
    h.set_start(start);
    std::vector<std::string> units = o.units;
    if (units.empty()) units.assign(lay.names.size(), "-");
    if (units.size() != lay.names.size())
      throw DataError("--units gives " + std::to_string(units.size()) + " units for " +
                      std::to_string(lay.names.size()) + " channels");
    h.set_channels(lay.names, units);
    if (!o.history.empty()) h.add_history(o.history);
    return h;
  } catch (DataError& e) {
    e.set_source(source);
    throw;
  }
}

void fill_frame(Frames& block, Eigen::Index row, const std::vector<double>& values,
                const CsvLayout& lay) {
  for (std::size_t c = 0; c < lay.columns.size(); ++c)
    block(row, static_cast<Eigen::Index>(c)) = values[lay.columns[c]] * lay.factors[c];
}

// Start and rate from a uniformly spaced axis column; throws naming the first deviating line.
std::pair<double, double> axis_grid(const std::vector<double>& axis,
                                    const std::vector<std::size_t>& lines,
                                    const CsvImportOptions& o, const std::string& source) {
  if (axis.size() < 2) throw DataError(source, "--axis needs at least two rows");
  const double step = (axis.back() - axis.front()) / static_cast<double>(axis.size() - 1);
  if (!(step > 0) || !std::isfinite(step))
    throw DataError(source, "axis column '" + o.axis + "' does not increase");
  for (std::size_t i = 0; i < axis.size(); ++i) {
    double expected = axis.front() + static_cast<double>(i) * step;
    if (!(std::abs(axis[i] - expected) <= o.axis_tolerance * step))
      throw DataError(source, "line " + std::to_string(lines[i]) + ": axis " + o.axis + " = " +
                                  format_number(axis[i]) + " deviates from uniform spacing " +
                                  format_number(step) + " by more than " +
                                  format_number(o.axis_tolerance) + " spacings");
  }
  return {axis.front(), tidy_rate(1.0 / step)};
}

}  // namespace

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string word;
  for (char c : text + " ") {
    if (c == ' ' || c == ',' || c == '\t') {
      if (!word.empty()) out.push_back(word);
      word.clear();
    } else {
      word += c;
    }
  }
  return out;
}

void csv_to_stream(Input& in, Output& out, const CsvImportOptions& o) {
  CsvReader csv(in);
  const CsvLayout lay = plan_columns(csv.columns(), o, in.name());
  const auto channels = static_cast<Eigen::Index>(lay.names.size());
  std::vector<double> values;
  if (lay.axis < 0) {
    if (!o.rate) throw UsageError("--from csv needs --rate or --axis");
    StreamWriter writer(out, csv_header(lay, o, *o.rate, o.start.value_or(0.0), in.name()),
                        {.allow_nonfinite = true});
    Frames block(kBlockFrames, channels);
    Eigen::Index n = 0;
    while (csv.next(values)) {
      fill_frame(block, n++, values, lay);
      if (n == kBlockFrames) writer.write(block), n = 0;
    }
    writer.write(block.topRows(n));
    return;
  }
  std::vector<double> axis, samples;
  std::vector<std::size_t> lines;
  while (csv.next(values)) {
    axis.push_back(values[lay.axis]);
    lines.push_back(csv.line());
    for (std::size_t c = 0; c < lay.columns.size(); ++c)
      samples.push_back(values[lay.columns[c]] * lay.factors[c]);
  }
  auto [start, rate] = axis_grid(axis, lines, o, in.name());
  StreamWriter writer(out, csv_header(lay, o, rate, o.start.value_or(start), in.name()),
                      {.allow_nonfinite = true});
  writer.write(
      Eigen::Map<const Frames>(samples.data(), static_cast<Eigen::Index>(axis.size()), channels));
}

void stream_to_csv(StreamReader& in, Output& out, const std::string& axis_column) {
  const Header& h = in.header();
  std::vector<std::string> names = h.names();
  if (std::find(names.begin(), names.end(), axis_column) != names.end())
    throw DataError("--axis " + axis_column + ": the stream has a channel '" + axis_column +
                    "' already (give the axis column another name)");
  if (!axis_column.empty()) names.insert(names.begin(), axis_column);
  out.write(csv_line(names));
  Frames block;
  std::vector<double> row;
  while (Eigen::Index n = in.read(block)) {
    const Eigen::Index first = in.frames_read() - n;
    for (Eigen::Index i = 0; i < n; ++i) {
      row.assign(block.row(i).data(), block.row(i).data() + block.cols());
      if (!axis_column.empty()) row.insert(row.begin(), h.axis(first + i));
      out.write(csv_line(row));
    }
  }
}

void raw_to_stream(Input& in, Output& out, Header layout) {
  StreamReader reader(in, layout, {.allow_nonfinite = true});
  StreamWriter writer(out, layout, {.allow_nonfinite = true});
  Frames block;
  while (reader.read(block)) writer.write(block);
}

void stream_to_raw(StreamReader& in, Output& out, std::optional<SampleFormat> format) {
  Header layout = in.header();
  if (format) layout.set_format(*format);
  StreamWriter writer = StreamWriter::raw(out, layout, {.allow_nonfinite = true});
  Frames block;
  while (in.read(block)) writer.write(block);
}

void ConvertOptions::register_on(cli::Parser& p) {
  p.option("from", &from, "csv|raw", "read CSV or raw samples, write a stream");
  p.option("to", &to, "csv|raw", "read a stream, write CSV or raw samples");
  p.rate("rate", &rate, "R", "samples per second (time) or per metre (space)");
  p.option("domain", &domain, "time|space", "domain of the samples");
  p.option("start", &start, "S", "time (s) or position (m) of the first sample",
           cli::Default::words("0, with --axis its first value"));
  p.option("format", &format, "f32|f64", "sample format written",
           cli::Default::words("f64, or with --to raw the stream's"));
  p.option("channels", &channels, "N", "channels per frame of raw input", cli::Default::none());
  p.option("units", &units, "'U1 U2 ...'", "units of the channels, one per channel");
  p.option("axis", &axis, "COLUMN",
           "from csv: take start and rate from this uniformly spaced column and drop it; "
           "to csv: write the time or position first, under this name");
  p.option("axis-tolerance", &axis_tolerance, "T",
           "allowed deviation of the axis from uniform spacing, in spacings");
  p.option("scale", &scale, "NAME=FACTOR", "multiply column NAME by FACTOR (repeatable)");
  p.option("rename", &rename, "OLD=NEW", "call column OLD channel NEW (repeatable)");
  p.input(&input);
  p.output(&output);
}

namespace {

std::pair<std::string, std::string> split_pair(const std::string& option, const std::string& s) {
  auto eq = s.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == s.size())
    throw UsageError(option + ": expected NAME=VALUE, not '" + s + "'");
  return {s.substr(0, eq), s.substr(eq + 1)};
}

SampleFormat format_option(const std::string& s) {
  if (s.empty()) return SampleFormat::f64;
  if (auto f = parse_format(s)) return *f;
  throw UsageError("--format must be f32 or f64, not '" + s + "'");
}

Domain domain_option(const std::string& s) {
  if (auto d = parse_domain(s)) return *d;
  throw UsageError("--domain must be time or space, not '" + s + "'");
}

CsvImportOptions csv_options(const ConvertOptions& o, const std::string& history) {
  CsvImportOptions c;
  if (o.rate != 0) {
    if (!(o.rate > 0)) throw UsageError("--rate must be positive");
    c.rate = o.rate;
  }
  if (!o.axis.empty() && o.rate != 0) throw UsageError("give --rate or --axis, not both");
  if (!o.start.empty()) c.start = cli::to_double("--start", o.start);
  c.domain = domain_option(o.domain);
  c.format = format_option(o.format);
  c.units = split_list(o.units);
  c.axis = o.axis;
  c.axis_tolerance = o.axis_tolerance;
  for (const auto& s : o.scale) {
    auto [name, factor] = split_pair("--scale", s);
    c.scale.emplace_back(name, cli::to_double("--scale", factor));
  }
  for (const auto& s : o.rename) c.rename.push_back(split_pair("--rename", s));
  c.history = history;
  return c;
}

Header raw_layout(const ConvertOptions& o, const std::string& history) {
  if (o.format.empty()) throw UsageError("--from raw needs --format f32|f64");
  if (o.channels < 1 || o.channels > kMaxChannels)
    throw UsageError("--from raw needs --channels from 1 to 4096");
  if (!(o.rate > 0)) throw UsageError("--from raw needs a positive --rate");
  Header h = Header::make(o.channels, domain_option(o.domain), o.rate, format_option(o.format));
  if (!o.start.empty()) h.set_start(cli::to_double("--start", o.start));
  if (!o.units.empty()) {
    auto units = split_list(o.units);
    if (static_cast<int>(units.size()) != o.channels)
      throw UsageError("--units gives " + std::to_string(units.size()) + " units for " +
                       std::to_string(o.channels) + " channels");
    h.set_channels(h.names(), units);
  }
  h.add_history(history);
  return h;
}

}  // namespace

void convert(const ConvertOptions& o, const std::string& history) {
  if (o.from.empty() == o.to.empty()) throw UsageError("give one of --from or --to");
  if (!o.from.empty() && o.from != "csv" && o.from != "raw")
    throw UsageError("--from must be csv or raw, not '" + o.from + "'");
  if (!o.to.empty() && o.to != "csv" && o.to != "raw")
    throw UsageError("--to must be csv or raw, not '" + o.to + "'");
  CsvImportOptions csv;
  Header layout;
  if (o.from == "csv") csv = csv_options(o, history);
  if (o.from == "raw") layout = raw_layout(o, history);
  auto format = o.format.empty() ? std::nullopt : std::optional(format_option(o.format));
  Input in(o.input);
  Output out(o.output);
  with_source(in.name(), [&] {
    if (o.from == "csv") csv_to_stream(in, out, csv);
    if (o.from == "raw") raw_to_stream(in, out, layout);
    if (!o.to.empty()) {
      StreamReader reader(in, {.allow_nonfinite = true});
      if (o.to == "csv") stream_to_csv(reader, out, o.axis);
      if (o.to == "raw") stream_to_raw(reader, out, format);
    }
  });
  out.commit();
}

}  // namespace rtw
