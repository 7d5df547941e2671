// Line plots of stream channels, drawn with OpenCV and written as PNG: stacked panels with a
// shared x axis, ticks and labels in physical units, a legend, and a min/max envelope per pixel
// column so that a defect one sample long is never lost.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::plot {

// A series spec FILE:CHANNEL[:label]. Throws UsageError when malformed.
struct SeriesSpec {
  std::string file, channel, label;
};
SeriesSpec parse_series(const std::string& spec);

// One channel in display units: profiles (m) are shown in mm.
struct Trace {
  Eigen::VectorXd y;
  Eigen::VectorXd
      x;  // an x-y trace (from CSV): points (x_i, y_i) joined by lines; empty: start + i / rate
  double start = 0, rate = 1;
  Domain domain = Domain::time;
  std::string label, unit;  // unit as displayed
  double x_end() const { return start + static_cast<double>(y.size()) / rate; }
  bool is_xy() const { return x.size() > 0; }
};
// An x-y series FILE.csv:XCOLUMN:YCOLUMN[:label] read with CsvReader ("nan" y values leave a
// gap, the line is drawn in row order). Throws UsageError when malformed, DataError when the
// file or a column is missing.
Trace load_xy_trace(const std::string& spec);
// Reads the channel of a spec (only that channel is kept in memory).
Trace load_trace(const SeriesSpec& spec);
// The traces of all specs, each file read once (so several series can come from "-", standard
// input), only the channels asked for kept in memory.
std::vector<Trace> load_traces(const std::vector<SeriesSpec>& specs);
// Display unit and factor for a stream unit: m -> mm (x1000); others unchanged.
std::pair<std::string, double> display_unit(const std::string& unit);

struct Figure {
  std::string title;
  std::optional<std::pair<double, double>> range;  // x range; default the union of the traces
  std::vector<std::vector<Trace>> panels;
  int width = 1400, panel_height = 340;
  // The x axis label; empty: "time (s)" or "distance (m)" by the traces' domain, "x" for x-y
  // traces.
  std::string x_label;
  // x-y figures (spectra): a logarithmic x axis, optionally decreasing (long wavelengths left).
  // Every trace must then be an x-y trace.
  bool log_x = false, reverse_x = false;
};

// Per pixel column over [x0, x1): the min and max of the samples falling in it (NaN where none).
struct Envelope {
  std::vector<double> lo, hi;
};
Envelope envelope(const Trace& t, double x0, double x1, int columns);

// About `target` round tick values (1, 2, 5 x 10^k steps) covering [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

// Draws the figure. Throws DataError if the panels mix time and space domains.
cv::Mat render(const Figure& figure);
// Encodes as PNG into out (committed by the caller).
void write_png(const cv::Mat& image, Output& out);

}  // namespace rtw::plot
