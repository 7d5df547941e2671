// rtw-plot: line plots of stream channels as PNG.
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/plot/plot.hpp"

namespace {

const char* kUsage =
    "Usage: rtw-plot -o FIG.png [--title T] [--range A B] [--x-label TEXT] SERIES...\n"
    "       [--panel SERIES...]...\n"
    "Draws each SERIES, FILE:CHANNEL[:label] (FILE - is standard input, read once for all\n"
    "its series), as a line over time (s) or distance (m); profiles\n"
    "(unit m) are shown in mm. --panel starts a new panel below, sharing the x axis. Long\n"
    "signals are drawn as their min/max envelope per pixel column, so short defects show;\n"
    "they are reduced to it as they are read, so memory does not grow with their length.\n"
    "With --xy each SERIES is FILE.csv:XCOLUMN:YCOLUMN[:label], points joined in row order\n"
    "(spectra: --xy --log-x --reverse-x for wavelengths, long ones on the left).\n";

struct Options {
  std::string output, title;
  std::vector<std::string> series;
  std::vector<std::size_t> panel_starts;  // index into series where each new panel begins
  std::optional<std::pair<double, double>> range;
  int width = 1400, panel_height = 340;
  bool xy = false, log_x = false, reverse_x = false;
  std::string x_label, y_label;

  void register_on(rtw::cli::Parser& p) {
    p.option("o|output", &output, "FIG.png", "the PNG file to write (required)");
    p.option("title", &title, "T", "title above the figure");
    p.option(
        "range", 2, "A B", "x range shown (s or m); default the span of the series",
        [this](auto v) {
          range = {{rtw::cli::to_double("--range", v[0]), rtw::cli::to_double("--range", v[1])}};
        });
    p.option("panel", 0, "", "start a new panel with the series that follow",
             [this](auto) { panel_starts.push_back(series.size()); });
    p.option("width", &width, "PX", "figure width in pixels (default 1400)");
    p.option("panel-height", &panel_height, "PX", "height of each panel (default 340)");
    p.flag("xy", &xy, "series are x-y columns of CSV files: FILE.csv:XCOLUMN:YCOLUMN[:label]");
    p.flag("log-x", &log_x, "logarithmic x axis (with --xy)");
    p.flag("reverse-x", &reverse_x, "x decreasing to the right (with --xy)");
    p.option("x-label|xlabel", &x_label, "TEXT",
             "label of the x axis (default time (s) or distance (m); with --xy 'x')");
    p.option("y-label|ylabel", &y_label, "TEXT", "y axis label of x-y series (default none)");
    p.positional(&series, "SERIES", 1);
  }

  void validate() const {
    if (output.empty()) throw rtw::UsageError("-o FIG.png is required");
    if (range && !(range->second > range->first)) throw rtw::UsageError("--range A B needs A < B");
    if (width < 300 || width > 20000 || panel_height < 100 || panel_height > 5000)
      throw rtw::UsageError("--width must be 300..20000 and --panel-height 100..5000");
    if ((log_x || reverse_x) && !xy) throw rtw::UsageError("--log-x and --reverse-x need --xy");
  }
};

}  // namespace

int main(int argc, char** argv) {
  rtw::cli::Tool tool("rtw-plot", kUsage, argc, argv);
  Options o;
  o.register_on(tool.parser());
  return tool.run([&] {
    o.validate();
    std::vector<rtw::plot::SeriesSpec> specs;
    if (!o.xy)
      for (const auto& s : o.series) specs.push_back(rtw::plot::parse_series(s));
    rtw::plot::Figure figure{o.title,        o.range,   {{}},    o.width,
                             o.panel_height, o.x_label, o.log_x, o.reverse_x};
    std::vector<rtw::plot::Trace> traces;
    if (o.xy)
      for (const auto& s : o.series) {
        traces.push_back(rtw::plot::load_xy_trace(s));
        traces.back().unit = o.y_label;
      }
    else
      traces = rtw::plot::reduce_traces(specs, rtw::plot::plot_columns(o.width), o.range);
    for (std::size_t i = 0; i < traces.size(); ++i) {
      if (std::find(o.panel_starts.begin(), o.panel_starts.end(), i) != o.panel_starts.end() &&
          !figure.panels.back().empty())
        figure.panels.emplace_back();
      figure.panels.back().push_back(std::move(traces[i]));
    }
    rtw::Output out(o.output);
    rtw::plot::write_png(rtw::plot::render(figure), out);
    out.commit();
  });
}
