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
  p.option("panel-title", 1, "TEXT",
           "title of the panel being built (the first before any --panel, else the last begun)",
           [this](auto v) {
             panel_titles.emplace_back(panel_starts.empty() ? 0 : panel_starts.back(), v[0]);
           });
  p.option(
      "zoom", 1, "START:LENGTH",
      "add below the panels the first one over [START, START + LENGTH) (s or m)",
      [this](auto v) {
        const std::string& s = v[0];
        const auto colon = s.find(':', 1);  // a negative START has its own '-'
        if (colon == std::string::npos) throw UsageError("--zoom '" + s + "' is not START:LENGTH");
        zoom = {{cli::to_double("--zoom", s.substr(0, colon)),
                 cli::to_double("--zoom", s.substr(colon + 1))}};
      },
      cli::Default::words("no zoom panel"));
  p.flag("no-shade", &no_shade, "do not shade the spans where a series' CHANNEL_valid is not 1");
  p.flag("no-band", &no_band, "do not draw the +-2 SD band of a series with CHANNEL_sd");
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
  if (zoom && !(std::isfinite(zoom->first) && std::isfinite(zoom->second) && zoom->second > 0))
    throw UsageError("--zoom START:LENGTH needs a finite START and LENGTH > 0");
  if (zoom && xy) throw UsageError("--zoom is for stream series, not --xy");
  for (std::size_t a = 0; a < panel_titles.size(); ++a) {
    if (panel_titles[a].first >= series.size())
      throw UsageError("--panel-title '" + panel_titles[a].second +
                       "' is for a panel with no series");
    for (std::size_t b = 0; b < a; ++b)
      if (panel_titles[b].first == panel_titles[a].first)
        throw UsageError("two --panel-title for one panel ('" + panel_titles[b].second + "', '" +
                         panel_titles[a].second + "')");
  }
}

namespace {
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
}  // namespace

void plot(const PlotOptions& o) {
  o.validate();
  std::vector<SeriesSpec> specs;
  if (!o.xy)
    for (const auto& s : o.series) specs.push_back(parse_series(s));
  Figure figure{o.title, o.range, {{}}, o.width, o.panel_height, o.x_label, o.log_x, o.reverse_x};
  // The series each panel begins at: 0 and every --panel's after the first series (several
  // --panel in a row start one panel).
  std::vector<std::size_t> panel_first = {0};
  for (std::size_t i = 1; i < o.series.size(); ++i)
    if (std::find(o.panel_starts.begin(), o.panel_starts.end(), i) != o.panel_starts.end())
      panel_first.push_back(i);
  const std::size_t first_panel_end = panel_first.size() > 1 ? panel_first[1] : o.series.size();
  // The zoom panel's series: the first panel's, reduced on the zoom's range.
  std::optional<std::pair<double, double>> zoom;
  if (o.zoom) zoom = {{o.zoom->first, o.zoom->first + o.zoom->second}};
  if (zoom)
    for (std::size_t i = 0; i < first_panel_end; ++i) {
      specs.push_back(specs[i]);
      specs.back().range = zoom;
    }
  std::vector<Trace> traces;
  if (o.xy)
    for (const auto& s : o.series) {
      traces.push_back(load_xy_trace(s));
      traces.back().unit = o.y_label;
    }
  else
    traces = reduce_traces(specs, plot_columns(o.width), o.range, {!o.no_shade, !o.no_band});
  for (std::size_t i = 0; i < o.series.size(); ++i) {
    if (i > 0 && std::find(panel_first.begin(), panel_first.end(), i) != panel_first.end())
      figure.panels.emplace_back();
    figure.panels.back().push_back(std::move(traces[i]));
  }
  figure.panel_titles.resize(figure.panels.size());
  for (const auto& [first, title] : o.panel_titles)
    figure.panel_titles[static_cast<std::size_t>(
        std::find(panel_first.begin(), panel_first.end(), first) - panel_first.begin())] = title;
  if (zoom) {
    figure.panels.emplace_back(std::make_move_iterator(traces.begin() + o.series.size()),
                               std::make_move_iterator(traces.end()));
    const std::string unit = figure.panels[0][0].domain == Domain::time ? " s" : " m";
    const std::string& of = figure.panel_titles[0];
    figure.panel_titles.push_back((of.empty() ? std::string("zoom") : of + ", zoom") + ": " +
                                  number(zoom->first) + " to " + number(zoom->second) + unit);
    figure.zoom = zoom;
  }
  Output out(o.output);
  write_png(render(figure), out);
  out.commit();
}

}  // namespace rtw::plot
