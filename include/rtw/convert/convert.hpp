// Conversions between RTW streams and the formats of legacy workflows: CSV and raw samples.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw {

struct CsvImportOptions {
  std::optional<double> rate;  // samples per s or per m; required unless `axis` is given
  Domain domain = Domain::time;
  std::optional<double> start;  // default 0, or the first axis value
  SampleFormat format = SampleFormat::f64;
  std::vector<std::string> units;  // one per written channel, or none
  // A uniformly spaced column that gives start and rate and is then dropped.
  std::string axis;
  double axis_tolerance = 1e-3;  // allowed deviation from uniform spacing, in spacings
  std::vector<std::pair<std::string, double>> scale;        // column -> factor
  std::vector<std::pair<std::string, std::string>> rename;  // old -> new
  std::string history;                                      // command line for `history`
};

// CSV (first row names the columns) to a stream. Streams block by block, except with `axis`,
// which needs every row to check the spacing. Non-finite values pass through.
void csv_to_stream(Input& in, Output& out, const CsvImportOptions& options);

// A stream to CSV: a row of names, then one row per frame in shortest round-trip form, so
// f64 values read back bit-exact. A non-empty `axis_column` adds the time or position first.
void stream_to_csv(StreamReader& in, Output& out, const std::string& axis_column = "");

// Headerless samples laid out as `layout` says (channels, format, domain, rate...) to a stream.
void raw_to_stream(Input& in, Output& out, Header layout);
// A stream to headerless samples, converted to `format` where given.
void stream_to_raw(StreamReader& in, Output& out, std::optional<SampleFormat> format);

// "a b c" or "a,b,c" to words.
std::vector<std::string> split_list(const std::string& text);

// rtw-convert's options, as given (checked and turned into CsvImportOptions or a raw layout by
// convert()).
struct ConvertOptions {
  std::string from, to, input = "-", output = "-", domain = "time", format, units, axis;
  std::string start;
  double rate = 0, axis_tolerance = CsvImportOptions{}.axis_tolerance;
  int channels = 0;
  std::vector<std::string> scale, rename;
  void register_on(cli::Parser& p);
};
// rtw-convert: one conversion from o.input to o.output; `history` is the command line recorded
// in a stream it writes.
void convert(const ConvertOptions& o, const std::string& history);

}  // namespace rtw
