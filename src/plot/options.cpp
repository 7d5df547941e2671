// rtw-plot's options, their checks and the program's one call (rtw/plot/plot.hpp).
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/plot/plot.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::plot {

void PlotOptions::register_on(cli::Parser& p) {
  p.option("o|output", &output, "FIG.png", "the PNG file to write (required)");
  p.option("title", &title, "T", "title above the figure");
  p.option(
      "range", 2, "A B", "x range shown (s or m)",
      [this](auto v) {
        range = {{cli::to_double("--range", v[0]), cli::to_double("--range", v[1])}};
      },
      cli::Default::words("the span of the series"));
  p.option("panel", 0, "", "start a new panel with the series that follow",
           [this](auto) { panel_starts.push_back(series.size()); });
  p.option("width", &width, "PX", "figure width in pixels");
  p.option("panel-height", &panel_height, "PX", "height of each panel");
  p.flag("xy", &xy, "series are x-y columns of CSV files: FILE.csv:XCOLUMN:YCOLUMN[:label]");
  p.flag("log-x", &log_x, "logarithmic x axis (with --xy)");
  p.flag("reverse-x", &reverse_x, "x decreasing to the right (with --xy)");
  p.option("x-label|xlabel", &x_label, "TEXT", "label of the x axis",
           cli::Default::words("time (s) or distance (m); with --xy 'x'"));
  p.option("y-label|ylabel", &y_label, "TEXT", "y axis label of x-y series");
  p.positional(&series, "SERIES", 1);
}

void PlotOptions::validate() const {
  if (output.empty()) throw UsageError("-o FIG.png is required");
  if (range && !(range->second > range->first)) throw UsageError("--range A B needs A < B");
  if (width < 300 || width > 20000 || panel_height < 100 || panel_height > 5000)
    throw UsageError("--width must be 300..20000 and --panel-height 100..5000");
  if ((log_x || reverse_x) && !xy) throw UsageError("--log-x and --reverse-x need --xy");
}

void plot(const PlotOptions& o) {
  o.validate();
  std::vector<SeriesSpec> specs;
  if (!o.xy)
    for (const auto& s : o.series) specs.push_back(parse_series(s));
  Figure figure{o.title, o.range, {{}}, o.width, o.panel_height, o.x_label, o.log_x, o.reverse_x};
  std::vector<Trace> traces;
  if (o.xy)
    for (const auto& s : o.series) {
      traces.push_back(load_xy_trace(s));
      traces.back().unit = o.y_label;
    }
  else
    traces = reduce_traces(specs, plot_columns(o.width), o.range);
  for (std::size_t i = 0; i < traces.size(); ++i) {
    if (std::find(o.panel_starts.begin(), o.panel_starts.end(), i) != o.panel_starts.end() &&
        !figure.panels.back().empty())
      figure.panels.emplace_back();
    figure.panels.back().push_back(std::move(traces[i]));
  }
  Output out(o.output);
  write_png(render(figure), out);
  out.commit();
}

}  // namespace rtw::plot
