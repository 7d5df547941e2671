// Line plots of stream channels as PNG with OpenCV (rtw/plot/plot.hpp).
#include "rtw/plot/plot.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rtw/cli/cli.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"

namespace rtw::plot {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const int kLeft = 110, kRight = 30, kTop = 50, kBottom = 60, kGap = 30;
// The room a panel title takes above its panel (only in figures that have panel titles).
const int kTitle = 26;
const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kWhite(255, 255, 255);
// Invalid spans: a grey the grid lines (lighter) still cross; the zoom range's marks.
const cv::Scalar kShade(212, 212, 212), kMark(90, 90, 90);
// The +-2 SD band: its series' colour at this opacity over what lies below.
constexpr double kBandAlpha = 0.28;
// The opacity of the invalid spans' shade over the series drawn in them.
constexpr double kFade = 0.6;
// Series colours (BGR): blue, black, red, green, orange, purple: the first is the prediction.
const cv::Scalar kColours[] = {{180, 110, 30}, {40, 40, 40},   {40, 40, 210},
                               {60, 150, 60},  {20, 130, 240}, {150, 60, 140}};
const int kFont = cv::FONT_HERSHEY_SIMPLEX;

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5, int align = 0,
          int thickness = 1) {
  int base = 0;
  cv::Size size = cv::getTextSize(s, kFont, scale, thickness, &base);
  if (align == 1) at.x -= size.width / 2;  // centred
  if (align == 2) at.x -= size.width;      // right aligned
  cv::putText(img, s, at, kFont, scale, kBlack, thickness, cv::LINE_AA);
}

std::pair<double, double> x_span(const Figure& f) {
  if (f.range) return *f.range;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& panel : f.panels)
    for (const auto& t : panel)
      if (t.is_xy()) {
        for (double x : t.x)
          if (std::isfinite(x) && (!f.log_x || x > 0)) lo = std::min(lo, x), hi = std::max(hi, x);
      } else {
        lo = std::min(lo, t.start), hi = std::max(hi, t.x_end());
      }
  return {lo, hi};
}

// The x axis of a figure: linear or logarithmic, increasing or decreasing, to pixels.
struct XAxis {
  double a0, a1;  // axis values (log10 when logarithmic) at the left and right edges
  bool log;
  double value(double x) const { return log ? std::log10(x) : x; }
  double fraction(double x) const { return (value(x) - a0) / (a1 - a0); }
};

// Ticks of a logarithmic axis: 1, 2 and 5 times the powers of ten inside [lo, hi].
std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> t;
  for (int k = static_cast<int>(std::floor(std::log10(lo))); k <= std::ceil(std::log10(hi)); ++k)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, k);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) t.push_back(v);
    }
  return t;
}

std::string log_tick_label(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::pair<double, double> y_span(const std::vector<Envelope>& envs) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& e : envs)
    for (std::size_t i = 0; i < e.lo.size(); ++i)
      if (!std::isnan(e.lo[i])) lo = std::min(lo, e.lo[i]), hi = std::max(hi, e.hi[i]);
  if (!std::isfinite(lo)) return {-1, 1};
  // Halves, so that the span of data near the double range does not overflow.
  const double top = std::numeric_limits<double>::max();
  double pad = hi > lo ? 0.1 * (hi / 2 - lo / 2) : std::max(1e-12, std::abs(lo) * 0.1 + 1e-12);
  return {std::max(-top, lo - pad), std::min(top, hi + pad)};
}

cv::Scalar colour_of(std::size_t series) {
  return kColours[series % std::size(kColours)];
}

// The series' line width: the first of a panel wider, so that those drawn on it stay visible.
int width_of(std::size_t series) {
  return series == 0 ? 2 : 1;
}

// `colour` at opacity `alpha` over white: the band's colour as it shows on an empty panel.
cv::Scalar over_white(const cv::Scalar& colour, double alpha) {
  return colour * alpha + kWhite * (1 - alpha);
}

// Pixels of `img` in `area` that are drawn: neither the background nor the grid.
int drawn_pixels(const cv::Mat& img, cv::Rect area) {
  int n = 0;
  const cv::Vec3b white(255, 255, 255);
  const cv::Vec3b grid(static_cast<uchar>(kGrid[0]), static_cast<uchar>(kGrid[1]),
                       static_cast<uchar>(kGrid[2]));
  for (int y = area.y; y < area.y + area.height; ++y)
    for (int x = area.x; x < area.x + area.width; ++x) {
      const auto& p = img.at<cv::Vec3b>(y, x);
      n += p != white && p != grid;
    }
  return n;
}

// Legend in the corner of the panel that hides the fewest drawn pixels (the top left where
// several tie), on white so the data does not hide it: each series, its +-2 SD band where it
// has one, and the shading where the panel shows some.
void draw_legend(cv::Mat& img, const std::vector<Trace>& traces, cv::Rect box, bool shaded) {
  struct Row {
    std::string label;
    cv::Scalar colour;
    int line;  // line width; 0: a filled swatch
  };
  std::vector<Row> rows;
  for (std::size_t s = 0; s < traces.size(); ++s) {
    rows.push_back({traces[s].label, colour_of(s), width_of(s) + 1});
    if (traces[s].band)
      rows.push_back({traces[s].label + " +-2 SD", over_white(colour_of(s), kBandAlpha), 0});
  }
  if (shaded) rows.push_back({"not valid", kShade, 0});
  int widest = 0, base = 0;
  for (const auto& r : rows)
    widest = std::max(widest, cv::getTextSize(r.label, kFont, 0.5, 1, &base).width);
  const int w = widest + 50, h = 20 * static_cast<int>(rows.size()) + 8;
  cv::Rect area(box.x + 6, box.y + 6, w, h);
  int least = -1;
  for (const cv::Point corner :
       {cv::Point(box.x + 6, box.y + 6), cv::Point(box.x + box.width - 6 - w, box.y + 6),
        cv::Point(box.x + 6, box.y + box.height - 6 - h),
        cv::Point(box.x + box.width - 6 - w, box.y + box.height - 6 - h)}) {
    const cv::Rect candidate = cv::Rect(corner, cv::Size(w, h)) & box;
    if (candidate.area() < w * h) continue;  // a legend larger than the panel: the top left
    const int n = drawn_pixels(img, candidate);
    if (least < 0 || n < least) least = n, area = candidate;
  }
  cv::rectangle(img, area, kWhite, cv::FILLED);
  cv::rectangle(img, area, kGrid);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    cv::Point at(area.x + 8, area.y + 19 + 20 * static_cast<int>(k));
    if (rows[k].line > 0)
      cv::line(img, at + cv::Point(0, -5), at + cv::Point(24, -5), rows[k].colour, rows[k].line);
    else
      cv::rectangle(img, {at + cv::Point(0, -11), at + cv::Point(24, 1)}, rows[k].colour,
                    cv::FILLED);
    text(img, rows[k].label, at + cv::Point(32, 0), 0.5);
  }
}

// The y-axis label: the units of the panel's traces.
std::string units_label(const std::vector<Trace>& traces) {
  std::string out;
  for (const auto& t : traces)
    if (!t.unit.empty() && out.find(t.unit) == std::string::npos)
      out += (out.empty() ? "" : ", ") + t.unit;
  return out;
}

// The points of x-y traces as a one-column "envelope" each, for y_span.
Envelope points(const Trace& t) {
  Envelope e;
  for (Eigen::Index i = 0; i < t.y.size(); ++i)
    if (std::isfinite(t.y[i])) e.lo.push_back(t.y[i]), e.hi.push_back(t.y[i]);
  return e;
}

// The envelope of bins (Trace::bins or Trace::band) of a series at start + i / rate.
Envelope bins_envelope(const Bins& b, double start, double rate, double x0, double x1, int columns);

// The pixel columns an x span [a, b) overlaps, each column c covering [x0 + c w, x0 + (c + 1) w)
// as envelope() counts them.
std::pair<int, int> columns_of(std::pair<double, double> span, double x0, double x1, int columns) {
  const double w = (x1 - x0) / columns;
  const double a = std::floor((span.first - x0) / w), b = std::ceil((span.second - x0) / w) - 1;
  const int ca = static_cast<int>(std::clamp(a, 0.0, columns - 1.0));
  return {ca, std::max(ca, static_cast<int>(std::clamp(b, 0.0, columns - 1.0)))};
}

// The columns apart that two neighbouring samples of a series may lie: further apart, the
// line has a gap (NaN samples) there. 1 for a series with a sample in every column.
int join_columns(const Trace& t, double x0, double x1, int columns) {
  const double per_sample = columns / (x1 - x0) / t.rate;
  return std::max(1, static_cast<int>(std::min(1e6, std::ceil(per_sample - 1e-9))));
}

void draw_panel(cv::Mat& img, const std::vector<Trace>& traces, cv::Rect box, double x0, double x1,
                bool x_labels, const std::string& x_name, const XAxis& axis,
                const std::string& title, const std::optional<std::pair<double, double>>& mark) {
  const int columns = box.width;
  std::vector<Envelope> envs, bands;
  for (const auto& t : traces) {
    envs.push_back(t.is_xy() ? points(t) : envelope(t, x0, x1, columns));
    bands.push_back(t.band && !t.is_xy() ? bins_envelope(*t.band, t.start, t.rate, x0, x1, columns)
                                         : Envelope{});
  }
  // The columns any series' invalid spans touch.
  std::vector<bool> shaded(static_cast<std::size_t>(columns), false);
  bool any_shaded = false;
  for (const auto& t : traces)
    for (const auto& span : t.invalid) {
      if (!(span.second > x0 && span.first < x1)) continue;
      const auto [ca, cb] = columns_of(span, x0, x1, columns);
      for (int c = ca; c <= cb; ++c) shaded[static_cast<std::size_t>(c)] = true;
      any_shaded = true;
    }
  // The y axis fits the series and bands outside the shaded columns (where there are any with
  // samples), so that an invalid end ringing to many times the signal does not flatten it.
  auto [y0, y1] = y_span(envs);
  {
    std::vector<Envelope> fit;
    for (const auto& group : {envs, bands})
      for (const auto& e : group) {
        if (e.lo.size() != static_cast<std::size_t>(columns)) {  // x-y points: as they are
          fit.push_back(e);
          continue;
        }
        Envelope kept = e;
        for (std::size_t c = 0; c < kept.lo.size(); ++c)
          if (shaded[c]) kept.lo[c] = kept.hi[c] = kNaN;
        fit.push_back(std::move(kept));
      }
    bool any = false;
    for (const auto& e : fit)
      for (double v : e.lo) any = any || !std::isnan(v);
    if (any) std::tie(y0, y1) = y_span(fit);
  }
  auto px = [&](double x) {
    return box.x + static_cast<int>(std::lround(axis.fraction(x) * box.width));
  };
  // Values outside the axis (an invalid end, a band) are drawn clipped at the panel's edge;
  // held within 20 panel heights so that the pixel stays an int.
  auto py = [&](double y) {
    const double f = std::clamp((y / 2 - y0 / 2) / (y1 / 2 - y0 / 2), -20.0, 20.0);
    return box.y + box.height - static_cast<int>(std::lround(f * box.height));
  };
  cv::Mat plot = img(box);
  for (int c = 0; c < columns; ++c)
    if (shaded[static_cast<std::size_t>(c)]) cv::line(plot, {c, 0}, {c, box.height - 1}, kShade);
  auto xt = axis.log ? log_ticks(x0, x1) : nice_ticks(x0, x1, 10), yt = nice_ticks(y0, y1, 5);
  for (double x : xt)
    if (x >= x0 && x <= x1) {
      cv::line(img, {px(x), box.y}, {px(x), box.y + box.height}, kGrid);
      if (x_labels)
        text(img, axis.log ? log_tick_label(x) : tick_label(x, xt.size() > 1 ? xt[1] - xt[0] : 1),
             {px(x), box.y + box.height + 20}, 0.45, 1);
    }
  for (double y : yt)
    if (y >= y0 && y <= y1) {
      cv::line(img, {box.x, py(y)}, {box.x + box.width, py(y)}, kGrid);
      text(img, tick_label(y, yt.size() > 1 ? yt[1] - yt[0] : 1), {box.x - 8, py(y) + 5}, 0.45, 2);
    }
  cv::rectangle(img, box, kBlack);
  if (x_labels) text(img, x_name, {box.x + box.width / 2, box.y + box.height + 45}, 0.55, 1);
  if (!title.empty()) text(img, title, {box.x, box.y - 9}, 0.6, 0, 1);
  std::string unit = units_label(traces);
  cv::Mat label_img(30, box.height, CV_8UC3, kWhite);
  text(label_img, unit, {box.height / 2, 20}, 0.55, 1);
  cv::rotate(label_img, label_img, cv::ROTATE_90_COUNTERCLOCKWISE);
  label_img.copyTo(img(cv::Rect(8, box.y, 30, box.height)));

  // The bands behind every series, each translucent over what lies below.
  for (std::size_t s = 0; s < bands.size(); ++s) {
    const auto& e = bands[s];
    if (e.lo.empty()) continue;
    cv::Mat overlay = plot.clone();
    const int join = join_columns(traces[s], x0, x1, columns);
    int prev = -1;
    for (int c = 0; c < columns; ++c) {
      if (std::isnan(e.lo[c])) continue;
      const int top = py(e.hi[c]) - box.y, bottom = py(e.lo[c]) - box.y;
      cv::line(overlay, {c, top}, {c, bottom}, colour_of(s), 1);
      if (prev >= 0 && c - prev <= join) {
        const cv::Point quad[] = {
            {prev, py(e.hi[prev]) - box.y}, {c, top}, {c, bottom}, {prev, py(e.lo[prev]) - box.y}};
        cv::fillConvexPoly(overlay, quad, 4, colour_of(s));
      }
      prev = c;
    }
    cv::addWeighted(overlay, kBandAlpha, plot, 1 - kBandAlpha, 0, plot);
  }
  for (std::size_t s = 0; s < envs.size(); ++s) {  // in order: each on top of those before
    const cv::Scalar colour = colour_of(s);
    if (traces[s].is_xy()) {  // points joined in row order, a gap at NaN
      const Trace& t = traces[s];
      cv::Point prev(-1, -1);
      for (Eigen::Index i = 0; i < t.y.size(); ++i) {
        if (!std::isfinite(t.y[i]) || !std::isfinite(t.x[i]) || (axis.log && !(t.x[i] > 0)) ||
            t.x[i] < std::min(x0, x1) || t.x[i] > std::max(x0, x1)) {
          prev = {-1, -1};
          continue;
        }
        cv::Point at(px(t.x[i]) - box.x, py(t.y[i]) - box.y);
        cv::circle(plot, at, 3, colour, cv::FILLED, cv::LINE_AA);
        if (prev.x >= 0) cv::line(plot, prev, at, colour, 2, cv::LINE_AA);
        prev = at;
      }
      continue;
    }
    const auto& e = envs[s];
    const int join = join_columns(traces[s], x0, x1, columns);
    cv::Point prev(-1, -1);
    for (int c = 0; c < columns; ++c) {
      if (std::isnan(e.lo[c])) continue;
      cv::Point lo(c, py(e.lo[c]) - box.y), hi(c, py(e.hi[c]) - box.y);
      cv::line(plot, lo, hi, colour, 1);  // the column's envelope
      const cv::Point mid(c, (lo.y + hi.y) / 2);
      if (prev.x >= 0 && c - prev.x <= join)
        cv::line(plot, prev, mid, colour, width_of(s), cv::LINE_AA);
      prev = mid;
    }
  }
  // The invalid spans once more, translucent over the series: what is drawn there is faded, so
  // that an end ringing across the whole panel still reads as "not valid".
  if (any_shaded) {
    cv::Mat overlay = plot.clone();
    for (int c = 0; c < columns; ++c)
      if (shaded[static_cast<std::size_t>(c)])
        cv::line(overlay, {c, 0}, {c, box.height - 1}, kShade);
    cv::addWeighted(overlay, kFade, plot, 1 - kFade, 0, plot);
  }
  if (mark)  // the zoom panel's range, dashed
    for (double x : {mark->first, mark->second})
      if (x >= x0 && x <= x1)
        for (int y = 0; y < box.height; y += 8)
          cv::line(plot, {px(x) - box.x, y}, {px(x) - box.x, std::min(box.height - 1, y + 4)},
                   kMark, 1);
  draw_legend(img, traces, box, any_shaded);
}

}  // namespace

SeriesSpec parse_series(const std::string& spec) {
  auto first = spec.find(':');
  if (first == std::string::npos || first == 0 || first + 1 == spec.size())
    throw UsageError("series '" + spec + "' is not FILE:CHANNEL[:label]");
  SeriesSpec s;
  s.file = spec.substr(0, first);
  auto second = spec.find(':', first + 1);
  s.channel =
      spec.substr(first + 1, second == std::string::npos ? std::string::npos : second - first - 1);
  if (s.channel.empty()) throw UsageError("series '" + spec + "' has no channel");
  s.label = second == std::string::npos ? s.channel : spec.substr(second + 1);
  return s;
}

std::pair<std::string, double> display_unit(const std::string& unit) {
  if (unit == "m") return {"mm", 1e3};
  if (unit == "-") return {"", 1.0};
  std::string shown = unit;  // the Hershey fonts have no caret: m/s^2 is shown as m/s2
  std::erase(shown, '^');
  return {shown, 1.0};
}

Trace load_trace(const SeriesSpec& spec) {
  return load_traces({spec}).front();
}

std::vector<Trace> load_traces(const std::vector<SeriesSpec>& specs) {
  std::vector<Trace> traces(specs.size());
  std::vector<bool> done(specs.size(), false);
  for (std::size_t first = 0; first < specs.size(); ++first) {
    if (done[first]) continue;
    // Every series of this file, from one pass over it; only their channels are kept.
    const std::string& file = specs[first].file;
    Input in(file);
    StreamReader reader(in);
    const Header& h = reader.header();
    std::vector<std::size_t> mine;
    std::vector<int> channel;
    std::vector<std::vector<double>> y;
    for (std::size_t k = first; k < specs.size(); ++k) {
      if (specs[k].file != file) continue;
      mine.push_back(k);
      channel.push_back(with_source(in.name(), [&] { return h.channel_index(specs[k].channel); }));
      y.emplace_back();
    }
    Frames block;
    while (Eigen::Index n = reader.read(block))
      for (std::size_t m = 0; m < mine.size(); ++m)
        for (Eigen::Index i = 0; i < n; ++i) y[m].push_back(block(i, channel[m]));
    if (y[0].empty()) throw DataError(in.name(), "no samples");
    for (std::size_t m = 0; m < mine.size(); ++m) {
      auto [unit, factor] = display_unit(h.units()[channel[m]]);
      // Shown in mm only where that stays finite (finite data are drawn finite).
      double peak = 0;
      for (double v : y[m]) peak = std::max(peak, std::abs(v));
      if (peak * factor > std::numeric_limits<double>::max()) {
        unit = h.units()[channel[m]];
        factor = 1;
      }
      Trace& t = traces[mine[m]];
      t.y =
          Eigen::Map<Eigen::VectorXd>(y[m].data(), static_cast<Eigen::Index>(y[m].size())) * factor;
      t.start = h.start();
      t.rate = h.rate();
      t.domain = h.domain();
      t.label = specs[mine[m]].label;
      t.unit = unit;
      t.source = in.name();
      done[mine[m]] = true;
    }
  }
  return traces;
}

namespace {
// As StreamReader refuses a non-finite sample, in the channels `columns` only.
void check_finite(const Frames& block, Eigen::Index n, std::int64_t first,
                  const std::vector<int>& columns, const Header& h, const std::string& source) {
  for (int c : columns) {
    if (block.col(c).head(n).allFinite()) continue;  // the usual case, vectorised
    for (Eigen::Index i = 0; i < n; ++i)
      if (!std::isfinite(block(i, c)))
        throw DataError(source, "channel " + h.names()[static_cast<std::size_t>(c)] + " sample " +
                                    std::to_string(first + i) + " is " +
                                    (std::isnan(block(i, c)) ? "NaN" : "infinite") +
                                    " (rtw-info counts non-finite values)");
  }
}
}  // namespace

int plot_columns(int width) {
  return width - kLeft - kRight;
}

std::vector<Trace> reduce_traces(const std::vector<SeriesSpec>& specs, int columns,
                                 const std::optional<std::pair<double, double>>& range,
                                 Companions companions) {
  // Every file opened and its header read first: its series, and the span of its samples if
  // that is known before they are read (a regular file: its size less the header).
  struct Source {
    std::unique_ptr<Input> in;
    std::unique_ptr<StreamReader> reader;
    std::vector<std::size_t> series;
    std::vector<int> channel;
    std::vector<std::optional<int>> valid, sd;  // the companions drawn
    std::optional<std::int64_t> frames;         // from the file's size
  };
  std::vector<Source> sources;
  std::vector<std::size_t> source_of(specs.size());
  for (std::size_t k = 0; k < specs.size(); ++k) {
    std::size_t s = 0;
    while (s < sources.size() && specs[sources[s].series[0]].file != specs[k].file) ++s;
    if (s == sources.size()) {
      Source src;
      src.in = std::make_unique<Input>(specs[k].file);
      // NaN is refused in every channel but the companions, where it means "not valid" (in
      // NAME_valid) or "unknown" (in NAME_sd): checked below, block by block.
      src.reader = std::make_unique<StreamReader>(*src.in, StreamReader::Options{true});
      std::error_code ec;
      const std::filesystem::path path(specs[k].file);
      if (specs[k].file != "-" && std::filesystem::is_regular_file(path, ec)) {
        const auto bytes = std::filesystem::file_size(path, ec);
        const auto frame = src.reader->header().frame_bytes();
        if (!ec && bytes >= src.in->offset() && (bytes - src.in->offset()) % frame == 0)
          src.frames = static_cast<std::int64_t>((bytes - src.in->offset()) / frame);
      }
      sources.push_back(std::move(src));
    }
    Source& src = sources[s];
    src.series.push_back(k);
    src.channel.push_back(with_source(
        src.in->name(), [&] { return src.reader->header().channel_index(specs[k].channel); }));
    const Header& h = src.reader->header();
    src.valid.push_back(companions.shade ? stage::valid_column(h, src.channel.back())
                                         : std::nullopt);
    src.sd.push_back(companions.band ? stage::sd_column(h, src.channel.back()) : std::nullopt);
    source_of[k] = s;
  }
  // The x axis as x_span() will find it from the traces, if it is known now.
  std::optional<std::pair<double, double>> axis = range;
  if (!axis && std::all_of(sources.begin(), sources.end(), [](auto& s) { return s.frames; })) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& src : sources) {
      const Header& h = src.reader->header();
      if (*src.frames == 0) throw DataError(src.in->name(), "no samples");
      lo = std::min(lo, h.start());
      hi = std::max(hi, h.start() + static_cast<double>(*src.frames) / h.rate());
    }
    if (hi > lo) axis = {{lo, hi}};
  }
  const bool from_sizes = axis && !range;
  std::vector<Trace> traces(specs.size());
  for (auto& src : sources) {
    const Header& h = src.reader->header();
    const std::size_t grid = static_cast<std::size_t>(kGridPerColumn) * columns;
    // Each series' reduction: on its own range (a zoom), on the axis, or on the grid.
    std::vector<Reducer> reducers, band_lo, band_hi;
    std::vector<std::optional<SpanRecorder>> spans;
    for (std::size_t m = 0; m < src.series.size(); ++m) {
      const auto& on = specs[src.series[m]].range ? specs[src.series[m]].range : axis;
      auto reducer = [&] {
        return on ? Reducer::on_columns(on->first, on->second, columns, h.start(), h.rate())
                  : Reducer::on_grid(grid);
      };
      reducers.push_back(reducer());
      if (src.sd[m]) band_lo.push_back(reducer()), band_hi.push_back(reducer());
      spans.emplace_back();
      if (src.valid[m])
        spans.back() =
            on ? SpanRecorder::on_columns(on->first, on->second, columns, h.start(), h.rate())
               : SpanRecorder::on_grid(grid);
    }
    Frames block;
    std::vector<int> finite;  // the channels that must be finite: all but the companions
    const auto names = h.names();
    for (int c = 0; c < static_cast<int>(names.size()); ++c)
      if (!stage::is_companion(names[static_cast<std::size_t>(c)])) finite.push_back(c);
    while (Eigen::Index n = src.reader->read(block)) {
      check_finite(block, n, src.reader->frames_read() - n, finite, h, src.in->name());
      for (std::size_t m = 0, b = 0; m < src.series.size(); ++m) {
        Reducer& r = reducers[m];
        const int c = src.channel[m];
        for (Eigen::Index i = 0; i < n; ++i) r.push(block(i, c));
        if (spans[m])
          for (Eigen::Index i = 0; i < n; ++i)
            spans[m]->push(stage::is_valid(block(i, *src.valid[m])));
        if (src.sd[m]) {
          const int d = *src.sd[m];
          for (Eigen::Index i = 0; i < n; ++i) {
            band_lo[b].push(block(i, c) - 2 * block(i, d));
            band_hi[b].push(block(i, c) + 2 * block(i, d));
          }
          ++b;
        }
      }
    }
    if (src.reader->frames_read() == 0) throw DataError(src.in->name(), "no samples");
    if (from_sizes && src.reader->frames_read() != *src.frames)
      throw DataError(src.in->name(), "changed while it was read");
    for (std::size_t m = 0, band = 0; m < src.series.size(); ++m) {
      Bins b = reducers[m].take();
      auto [unit, factor] = display_unit(h.units()[src.channel[m]]);
      // Shown in mm only where that stays finite (finite data are drawn finite).
      if (b.peak * factor > std::numeric_limits<double>::max()) {
        unit = h.units()[src.channel[m]];
        factor = 1;
      }
      // x -> x * factor keeps the order of doubles: the bins of the scaled samples.
      for (std::size_t k = 0; k < b.size(); ++k) b.lo[k] *= factor, b.hi[k] *= factor;
      Trace& t = traces[src.series[m]];
      t.bins = std::move(b);
      t.start = h.start();
      t.rate = h.rate();
      t.domain = h.domain();
      t.label = specs[src.series[m]].label;
      t.unit = unit;
      t.source = src.in->name();
      if (spans[m]) t.invalid = spans[m]->spans(h.start(), h.rate());
      if (src.sd[m]) {  // lo from y - 2 sd, hi from y + 2 sd: the same bins, sample for sample
        Bins lo = band_lo[band].take(), hi = band_hi[band].take();
        ++band;
        lo.hi = std::move(hi.hi);
        for (std::size_t k = 0; k < lo.size(); ++k) lo.lo[k] *= factor, lo.hi[k] *= factor;
        t.band = std::move(lo);
      }
    }
  }
  return traces;
}

Trace load_xy_trace(const std::string& spec) {
  std::vector<std::string> part;
  for (std::size_t a = 0;;) {
    const auto b = spec.find(':', a);
    part.push_back(spec.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  if (part.size() < 3 || part.size() > 4 || part[0].empty() || part[1].empty() || part[2].empty())
    throw UsageError("x-y series '" + spec + "' is not FILE.csv:XCOLUMN:YCOLUMN[:label]");
  Input in(part[0]);
  CsvReader csv(in);
  auto column = [&](const std::string& name) {
    const auto& cols = csv.columns();
    const auto it = std::find(cols.begin(), cols.end(), name);
    if (it == cols.end()) throw DataError(part[0], "no column '" + name + "'");
    return static_cast<std::size_t>(it - cols.begin());
  };
  const std::size_t cx = column(part[1]), cy = column(part[2]);
  std::vector<double> xs, ys, row;
  while (csv.next(row)) xs.push_back(row[cx]), ys.push_back(row[cy]);
  if (xs.empty()) throw DataError(part[0], "no rows");
  Trace t;
  t.x = Eigen::Map<Eigen::VectorXd>(xs.data(), static_cast<Eigen::Index>(xs.size()));
  t.y = Eigen::Map<Eigen::VectorXd>(ys.data(), static_cast<Eigen::Index>(ys.size()));
  t.label = part.size() == 4 ? part[3] : part[2];
  t.source = in.name();
  return t;
}

namespace {

// v into the envelope [lo, hi]: NaN (empty) takes v, otherwise a NaN v changes nothing.
void widen(double& lo, double& hi, double v_lo, double v_hi) {
  if (std::isnan(lo))
    lo = v_lo, hi = v_hi;
  else
    lo = std::min(lo, v_lo), hi = std::max(hi, v_hi);
}

// The first sample index at or after x0 (within 1e-9 of a sample), as envelope() visits them.
std::int64_t first_index(double x0, double start, double rate) {
  return static_cast<std::int64_t>(std::max(0.0, std::ceil((x0 - start) * rate - 1e-9)));
}

}  // namespace

namespace {
Envelope bins_envelope(const Bins& b, double start, double rate, double x0, double x1,
                       int columns) {
  Envelope e{std::vector<double>(columns, kNaN), std::vector<double>(columns, kNaN)};
  const double per_column = (x1 - x0) / columns;
  const std::int64_t first = first_index(x0, start, rate);
  auto x_of = [&](std::int64_t i) { return start + static_cast<double>(i) / rate; };
  for (std::size_t k = 0; k < b.size(); ++k) {
    if (b.last[k] < first) continue;
    const double xa = x_of(std::max(first, b.first[k])), xb = x_of(b.last[k]);
    if (xa >= x1) break;
    const int cb = xb >= x1 ? columns - 1 : static_cast<int>((xb - x0) / per_column);
    if (cb < 0) continue;
    const int ca = std::max(0, std::min(columns - 1, static_cast<int>((xa - x0) / per_column)));
    for (int c = ca; c <= std::min(columns - 1, cb); ++c) widen(e.lo[c], e.hi[c], b.lo[k], b.hi[k]);
  }
  return e;
}
}  // namespace

Envelope envelope(const Trace& t, double x0, double x1, int columns) {
  if (t.bins) return bins_envelope(*t.bins, t.start, t.rate, x0, x1, columns);
  Envelope e{std::vector<double>(columns, kNaN), std::vector<double>(columns, kNaN)};
  const double per_column = (x1 - x0) / columns;
  // Only the samples inside [x0, x1) are visited.
  const std::int64_t first = first_index(x0, t.start, t.rate);
  auto x_of = [&](std::int64_t i) { return t.start + static_cast<double>(i) / t.rate; };
  for (Eigen::Index i = first; i < t.y.size(); ++i) {
    const double x = x_of(i);
    if (x >= x1) break;
    const int c = std::min(columns - 1, static_cast<int>((x - x0) / per_column));
    if (c < 0) continue;
    widen(e.lo[c], e.hi[c], t.y[i], t.y[i]);
  }
  return e;
}

Reducer Reducer::on_columns(double x0, double x1, int columns, double start, double rate) {
  Reducer r;
  r.columns_ = true;
  r.x0_ = x0, r.x1_ = x1, r.n_columns_ = columns, r.per_column_ = (x1 - x0) / columns;
  r.start_ = start, r.rate_ = rate;
  r.skip_ = first_index(x0, start, rate);
  return r;
}

Reducer Reducer::on_grid(std::size_t capacity) {
  Reducer r;
  r.capacity_ = std::max<std::size_t>(2, capacity + capacity % 2);
  return r;
}

void Reducer::open(double v, std::int64_t i) {
  bins_.lo.push_back(v), bins_.hi.push_back(v);
  bins_.first.push_back(i), bins_.last.push_back(i);
}

void Reducer::add(double v, std::int64_t i) {
  widen(bins_.lo.back(), bins_.hi.back(), v, v);
  bins_.last.back() = i;
}

void Reducer::push(double v) {
  const std::int64_t i = bins_.samples++;
  bins_.peak = std::max(bins_.peak, std::abs(v));
  if (columns_) {  // envelope()'s own steps, sample by sample
    if (i < skip_) return;
    const double x = start_ + static_cast<double>(i) / rate_;
    if (x >= x1_) return;
    const int c = std::min(n_columns_ - 1, static_cast<int>((x - x0_) / per_column_));
    if (c < 0) return;
    if (c == column_)
      add(v, i);
    else
      open(v, i), column_ = c;
    return;
  }
  if (fill_ > 0 && fill_ < width_) {
    add(v, i), ++fill_;
    return;
  }
  if (bins_.size() == capacity_) {  // full: pairs merge, the bins double in width
    const std::size_t half = capacity_ / 2;
    for (std::size_t k = 0; k < half; ++k) {
      double lo = bins_.lo[2 * k], hi = bins_.hi[2 * k];
      widen(lo, hi, bins_.lo[2 * k + 1], bins_.hi[2 * k + 1]);
      bins_.lo[k] = lo, bins_.hi[k] = hi;
      bins_.first[k] = bins_.first[2 * k], bins_.last[k] = bins_.last[2 * k + 1];
    }
    bins_.lo.resize(half), bins_.hi.resize(half), bins_.first.resize(half), bins_.last.resize(half);
    width_ *= 2;
  }
  open(v, i), fill_ = 1;
}

SpanRecorder SpanRecorder::on_columns(double x0, double x1, int columns, double start,
                                      double rate) {
  SpanRecorder r;
  r.columns_ = true;
  r.x1_ = x1, r.start_ = start, r.rate_ = rate;
  r.skip_ = first_index(x0, start, rate);
  const double per_column = (x1 - x0) / columns * rate;  // samples
  r.gap_ = static_cast<std::int64_t>(std::clamp(std::floor(per_column), 1.0, 1e15));
  return r;
}

SpanRecorder SpanRecorder::on_grid(std::size_t capacity) {
  SpanRecorder r;
  r.capacity_ = std::max<std::size_t>(2, capacity);
  return r;
}

void SpanRecorder::push(bool valid) {
  const std::int64_t i = samples_++;
  if (valid) return;
  if (columns_ && (i < skip_ || start_ + static_cast<double>(i) / rate_ >= x1_)) return;
  join(i);
}

void SpanRecorder::join(std::int64_t i) {
  if (!runs_.empty() && i - runs_.back().last <= gap_) {
    runs_.back().last = i;
    return;
  }
  runs_.push_back({i, i});
  if (columns_ || runs_.size() <= capacity_) return;
  // Too many: the gap doubles, and runs now closer than it merge, until half the room is free.
  while (runs_.size() > capacity_ / 2) {
    gap_ *= 2;
    std::size_t k = 0;
    for (std::size_t j = 1; j < runs_.size(); ++j)
      if (runs_[j].first - runs_[k].last <= gap_)
        runs_[k].last = runs_[j].last;
      else
        runs_[++k] = runs_[j];
    runs_.resize(k + 1);
  }
}

std::vector<std::pair<double, double>> SpanRecorder::spans(double start, double rate) const {
  std::vector<std::pair<double, double>> out;
  for (const auto& r : runs_)
    out.emplace_back(start + static_cast<double>(r.first) / rate,
                     start + static_cast<double>(r.last + 1) / rate);
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo)) return {lo};
  const double raw = (hi / 2 - lo / 2) / std::max(1, target) * 2;  // halves: no overflow
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  std::vector<double> ticks;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; k += 1)
    ticks.push_back(k * step);
  return ticks;
}

std::string tick_label(double v, double step) {
  if (std::abs(v) < step * 1e-9) v = 0;
  const int step_exp = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  char buf[64];
  // Fixed notation up to 1e6 and down to 1e-6; beyond, as many significant digits in
  // scientific notation as the step needs (a label of 1e308 in fixed notation is 309 digits).
  if (step >= 1e6 || step < 1e-6) {
    const int v_exp = v == 0 ? step_exp : static_cast<int>(std::floor(std::log10(std::abs(v))));
    std::snprintf(buf, sizeof buf, "%.*g", std::clamp(v_exp - step_exp + 1, 1, 17), v);
  } else {
    std::snprintf(buf, sizeof buf, "%.*f", std::max(0, -step_exp), v);
  }
  return buf;
}

cv::Mat render(const Figure& f) {
  if (f.panels.empty()) throw DataError("nothing to plot");
  const Trace& first = f.panels[0].at(0);
  const Domain domain = first.domain;
  const bool xy = first.is_xy();
  for (const auto& panel : f.panels)
    for (const auto& t : panel) {
      if (t.is_xy() != xy)
        throw DataError(t.source, "series '" + t.label + "': x-y and stream series mixed");
      if (!xy && t.domain != domain)
        throw DataError(t.source, "series '" + t.label + "' is in another domain (" +
                                      to_string(t.domain) + ") than the first, from " +
                                      first.source + " (" + to_string(first.domain) + ")");
    }
  if ((f.log_x || f.reverse_x) && !xy)
    throw DataError("a logarithmic or reversed x axis needs x-y series");
  auto [x0, x1] = x_span(f);
  if (!(x1 > x0)) throw DataError("empty x range");
  if (f.log_x && !(x0 > 0)) throw DataError("a logarithmic x axis needs positive x values");
  if (xy && !f.range) {  // points on the edge stay whole: 2 % of the span either side
    if (f.log_x) {
      const double m = std::pow(x1 / x0, 0.02);
      x0 /= m, x1 *= m;
    } else {
      const double m = 0.02 * (x1 - x0);
      x0 -= m, x1 += m;
    }
  }
  XAxis axis{f.log_x ? std::log10(x0) : x0, f.log_x ? std::log10(x1) : x1, f.log_x};
  if (f.reverse_x) std::swap(axis.a0, axis.a1);
  const int n = static_cast<int>(f.panels.size());
  if (f.zoom && (n < 2 || xy || !(f.zoom->second > f.zoom->first)))
    throw DataError("a zoom panel needs stream series, a panel before it and a range A < B");
  // Room for the panel titles above each panel where any has one; the zoom panel, below the
  // last of the others, has its own x axis: an axis' room more before it.
  bool titled = false;
  for (const auto& t : f.panel_titles) titled = titled || !t.empty();
  const int top = kTop + (titled ? kTitle : 0), gap = kGap + (titled ? kTitle : 0);
  const int zoom_gap = f.zoom ? kBottom - kGap + 10 : 0;
  const int height = top + n * f.panel_height + (n - 1) * gap + zoom_gap + kBottom;
  cv::Mat img(height, f.width, CV_8UC3, kWhite);
  if (!f.title.empty()) text(img, f.title, {f.width / 2, 30}, 0.7, 1);
  const std::string x_name = !f.x_label.empty()       ? f.x_label
                             : xy                     ? std::string("x")
                             : domain == Domain::time ? "time (s)"
                                                      : "distance (m)";
  for (int p = 0; p < n; ++p) {
    const bool zoom = f.zoom && p == n - 1;
    cv::Rect box(kLeft, top + p * (f.panel_height + gap) + (zoom ? zoom_gap : 0),
                 f.width - kLeft - kRight, f.panel_height);
    const std::string& title =
        p < static_cast<int>(f.panel_titles.size()) ? f.panel_titles[p] : std::string();
    if (zoom)
      draw_panel(img, f.panels[p], box, f.zoom->first, f.zoom->second, true, x_name,
                 XAxis{f.zoom->first, f.zoom->second, false}, title, std::nullopt);
    else
      draw_panel(img, f.panels[p], box, x0, x1, p == n - 1 - (f.zoom ? 1 : 0), x_name, axis, title,
                 p == 0 ? f.zoom : std::nullopt);
  }
  return img;
}

void write_png(const cv::Mat& image, Output& out) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw DataError(out.name(), "PNG encoding failed");
  out.write(bytes.data(), bytes.size());
}

}  // namespace rtw::plot
