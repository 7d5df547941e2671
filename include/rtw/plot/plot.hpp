// Line plots of stream channels, drawn with OpenCV and written as PNG: stacked panels with a
// shared x axis, ticks and labels in physical units, a legend, and a min/max envelope per pixel
// column so that a defect one sample long is never lost.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::plot {

// A series spec FILE:CHANNEL[:label]. Throws UsageError when malformed.
struct SeriesSpec {
  std::string file, channel, label;
  // The x range this series is reduced on when it is not the figure's: a zoom panel's series.
  std::optional<std::pair<double, double>> range = {};
};
SeriesSpec parse_series(const std::string& spec);

// A stream series reduced as it was read, so that its memory does not depend on its length:
// the minimum and maximum of its samples over runs of consecutive samples ("bins", in order),
// each run's first and last sample index. NaN lo and hi where every sample of a run is NaN.
struct Bins {
  std::vector<double> lo, hi;
  std::vector<std::int64_t> first, last;
  std::int64_t samples = 0;  // samples in the whole series (those outside the bins too)
  double peak = 0;           // the largest |sample| of the whole series
  std::size_t size() const { return lo.size(); }
};

// Reduces a series sample by sample into Bins, in one of two ways:
// - on_columns: the bins are the pixel columns of [x0, x1) split into `columns`, each sample
//   (at start + i / rate) in the column envelope() would put it in: from these bins envelope()
//   gives exactly what it gives from the whole series, at any length. Used when the x range is
//   known before the samples are read (--range, or every series from a regular file).
// - on_grid: bins of 2^k consecutive samples (k = 0 at first: the samples themselves), at most
//   `capacity` of them: when a sample would start one more, neighbouring pairs merge and the
//   bins double in width. A series of at most `capacity` samples is held exactly; a longer one
//   as between capacity / 2 and capacity bins, each at most 2 n / capacity samples long.
class Reducer {
 public:
  static Reducer on_columns(double x0, double x1, int columns, double start, double rate);
  static Reducer on_grid(std::size_t capacity);
  void push(double v);
  const Bins& bins() const { return bins_; }
  Bins take() { return std::move(bins_); }

 private:
  Reducer() = default;
  void add(double v, std::int64_t i);   // into the last bin
  void open(double v, std::int64_t i);  // a new bin
  bool columns_ = false;
  // on_columns
  double x0_ = 0, x1_ = 1, per_column_ = 1, start_ = 0, rate_ = 1;
  int n_columns_ = 1, column_ = -1;
  std::int64_t skip_ = 0;
  // on_grid
  std::size_t capacity_ = 2;
  std::int64_t width_ = 1, fill_ = 0;
  Bins bins_;
};

// The spans where a series is not valid (its CHANNEL_valid is anything but exactly 1),
// recorded as the samples stream, memory bounded: runs of consecutive invalid samples (first
// and last index), a run joining the one before when fewer than `gap` valid samples lie between
// them (a valid gap narrower than a pixel column cannot be drawn anyway).
// - on_columns: the samples inside [x0, x1) only, `gap` the samples of one pixel column (at
//   least 1): at most about two runs per column, whatever the length.
// - on_grid: every sample, `gap` 1 at first (the runs exact); when the runs outgrow `capacity`,
//   `gap` doubles and they merge again until at most capacity / 2 remain.
class SpanRecorder {
 public:
  struct Run {
    std::int64_t first, last;
  };
  static SpanRecorder on_columns(double x0, double x1, int columns, double start, double rate);
  static SpanRecorder on_grid(std::size_t capacity);
  void push(bool valid);
  const std::vector<Run>& runs() const { return runs_; }
  std::int64_t gap() const { return gap_; }
  // The runs as x spans [start + first / rate, start + (last + 1) / rate): sample i covers
  // [x_i, x_i + 1 / rate), as Trace::x_end counts it.
  std::vector<std::pair<double, double>> spans(double start, double rate) const;

 private:
  SpanRecorder() = default;
  void join(std::int64_t i);
  bool columns_ = false;
  double x1_ = 0, start_ = 0, rate_ = 1;
  std::int64_t skip_ = 0, gap_ = 1, samples_ = 0;
  std::size_t capacity_ = 2;
  std::vector<Run> runs_;
};

// One channel in display units: profiles (m) are shown in mm.
struct Trace {
  Eigen::VectorXd y;
  Eigen::VectorXd
      x;  // an x-y trace (from CSV): points (x_i, y_i) joined by lines; empty: start + i / rate
  // A stream series reduced as it was read (reduce_traces): drawn from these, y is empty.
  std::optional<Bins> bins;
  double start = 0, rate = 1;
  Domain domain = Domain::time;
  std::string label, unit;  // unit as displayed
  std::string source;       // the file it was read from, for error messages
  // The x spans where the series is not valid (its stream's CHANNEL_valid, reduce_traces),
  // shaded in its panel; empty: valid throughout or no validity channel.
  std::vector<std::pair<double, double>> invalid;
  // The +-2 SD band (its stream's CHANNEL_sd, reduce_traces) reduced like `bins`, in display
  // units: lo the minimum of y - 2 sd, hi the maximum of y + 2 sd over each bin (NaN where
  // every sample's sd or y is NaN: no band there).
  std::optional<Bins> band;
  std::int64_t size() const { return bins ? bins->samples : static_cast<std::int64_t>(y.size()); }
  double x_end() const { return start + static_cast<double>(size()) / rate; }
  bool is_xy() const { return x.size() > 0; }
};
// An x-y series FILE.csv:XCOLUMN:YCOLUMN[:label] read with CsvReader ("nan" y values leave a
// gap, the line is drawn in row order). Throws UsageError when malformed, DataError when the
// file or a column is missing.
Trace load_xy_trace(const std::string& spec);
// Reads the channel of a spec (only that channel is kept in memory).
Trace load_trace(const SeriesSpec& spec);
// The traces of all specs, each file read once (so several series can come from "-", standard
// input), only the channels asked for kept in memory, but those whole (Trace::y): the reference
// that reduce_traces is tested against; rtw-plot uses reduce_traces.
std::vector<Trace> load_traces(const std::vector<SeriesSpec>& specs);
// The traces of all specs reduced as each file is read block by block (each file once, so
// several series can come from "-"), memory bounded whatever their length: on the pixel columns
// (Reducer::on_columns, the exact envelope) when `range` is given or every file is a regular
// file (the x span then follows from the headers and the file sizes), else on a grid of
// kGridPerColumn x `columns` bins. A spec with its own range (a zoom) is reduced on the columns
// of that range. `columns`: plot_columns(width). With `shade`, a series whose stream has
// CHANNEL_valid gets its invalid spans (Trace::invalid, a SpanRecorder reduced the same way);
// with `band`, one with CHANNEL_sd its +-2 SD band (Trace::band).
struct Companions {
  bool shade = true, band = true;
};
std::vector<Trace> reduce_traces(const std::vector<SeriesSpec>& specs, int columns,
                                 const std::optional<std::pair<double, double>>& range,
                                 Companions companions = {});
// Bins per pixel column of the grid reduction: each bin of a series that spans the x axis is at
// most 2 / kGridPerColumn of a column (1/16) after the last merge.
inline constexpr int kGridPerColumn = 32;
// The pixel columns of the panels of a figure `width` pixels wide.
int plot_columns(int width);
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
  // A title per panel, drawn above it at the left ("" or missing: none).
  std::vector<std::string> panel_titles;
  // The last panel is a zoom (rtw-plot --zoom): drawn over this x range, below the others, with
  // its own x axis; the first panel marks the range.
  std::optional<std::pair<double, double>> zoom;
};

// Per pixel column over [x0, x1): the min and max of the samples falling in it (NaN where none).
// From a reduced trace (Trace::bins), each bin counts in every column from that of its first
// sample to that of its last: a column's envelope holds that of its own samples and at most
// those of the samples within one bin of its edges (on the grid: 1/16 column); on the columns
// (Reducer::on_columns, the same x0, x1, columns) it is the exact one.
struct Envelope {
  std::vector<double> lo, hi;
};
Envelope envelope(const Trace& t, double x0, double x1, int columns);

// About `target` round tick values (1, 2, 5 x 10^k steps) covering [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int target = 6);
// The label of tick v on an axis whose ticks are `step` apart: fixed notation with the
// decimals the step needs, scientific beyond 1e6 and below 1e-6 ("1e+308", not 309 digits).
std::string tick_label(double v, double step);

// Draws the figure. Throws DataError if the panels mix time and space domains. In each panel:
// the invalid spans of its series shaded light grey (the y axis then fitted to the columns
// outside them, so that an end ringing to 1000 times the signal does not flatten the rest),
// the +-2 SD bands translucent in their series' colours, then the series in the order given,
// each on top of those before: the first 2 px wide, the others 1 px, so that a measured or true
// series listed after the prediction shows as a thin dark line on it.
cv::Mat render(const Figure& figure);
// Encodes as PNG into out (committed by the caller).
void write_png(const cv::Mat& image, Output& out);

// rtw-plot's options.
struct PlotOptions {
  std::string output, title;
  std::vector<std::string> series;
  std::vector<std::size_t> panel_starts;  // index into series where each new panel begins
  std::optional<std::pair<double, double>> range;
  int width = Figure{}.width, panel_height = Figure{}.panel_height;
  bool xy = false, log_x = false, reverse_x = false;
  std::string x_label, y_label;
  // (the index into series where the titled panel begins, its title), in the order given.
  std::vector<std::pair<std::size_t, std::string>> panel_titles;
  std::optional<std::pair<double, double>> zoom;  // --zoom START:LENGTH as (start, length)
  bool no_shade = false, no_band = false;
  void register_on(cli::Parser& p);
  void validate() const;  // UsageError
};
// rtw-plot: reads the series (reduced as they are read), draws them and writes the PNG.
void plot(const PlotOptions& o);

}  // namespace rtw::plot
