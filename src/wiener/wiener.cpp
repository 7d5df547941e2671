// The Wiener filter: Welch cross-spectra, the regularised response, its file, and overlap-save
// (rtw/wiener/wiener.hpp).
#include "rtw/wiener/wiener.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "rtw/dsp/fft.hpp"
#include "rtw/dsp/fir.hpp"
#include "rtw/error.hpp"
#include "rtw/io/keyvalues.hpp"

namespace rtw::wiener {
namespace {

constexpr const char* kMagic = "RTWH1";
constexpr const char* kColumns = "frequency re im coherence syy";

// scipy.signal.get_window("hann", n): the periodic Hann window (fftbins=True).
Eigen::VectorXd hann(int n) {
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w[i] = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * i / n);
  return w;
}

// The one-sided spectrum (bins 0..n/2) of a real vector, by OpenCV's DFT (dsp/fft.hpp says why).
Eigen::VectorXcd rfft(const Eigen::VectorXd& v) {
  const int n = static_cast<int>(v.size());
  return dsp::cv_fft(v, n).head(n / 2 + 1);
}

}  // namespace

CrossSpectra::CrossSpectra(WelchOptions o, double rate) : o_(o), rate_(rate) {
  if (o_.segment < 8 || o_.segment % 2) throw UsageError("a segment must be an even number >= 8");
  if (o_.overlap < 0 || o_.overlap >= o_.segment)
    throw UsageError("the overlap must be 0 <= overlap < segment");
  if (!(rate > 0)) throw UsageError("the rate must be positive");
  window_ = hann(o_.segment);
  sxx_ = syy_ = Eigen::VectorXd::Zero(bins());
  sxy_ = Eigen::VectorXcd::Zero(bins());
}

void CrossSpectra::add(const Eigen::Ref<const Eigen::VectorXd>& x,
                       const Eigen::Ref<const Eigen::VectorXd>& y) {
  push(x, y);
  end_signal();
}

void CrossSpectra::add_segment(const double* x, const double* y) {
  // detrend="constant": each segment loses its mean before the window. (The copies are fresh,
  // aligned vectors, so the sums are the same whichever block a segment came from.)
  const Eigen::Index n = o_.segment;
  Eigen::VectorXd a = Eigen::Map<const Eigen::VectorXd>(x, n),
                  b = Eigen::Map<const Eigen::VectorXd>(y, n);
  a = (a.array() - a.mean()) * window_.array();
  b = (b.array() - b.mean()) * window_.array();
  accumulate(a, b);
}

void CrossSpectra::accumulate(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXcd fa = rfft(a), fb = rfft(b);
  sxx_ += fa.cwiseAbs2();
  syy_ += fb.cwiseAbs2();
  sxy_ += (fa.conjugate().array() * fb.array()).matrix();
  ++segments_;
}

void CrossSpectra::add_short(const Eigen::Ref<const Eigen::VectorXd>& x,
                             const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (x.size() != y.size()) throw DataError("input and target differ in length");
  const Eigen::Index m = x.size(), n = o_.segment;
  if (m >= n || m < kMinShortFraction * n)
    throw DataError("a short pair (" + std::to_string(m) + " samples) must be shorter than the " +
                    "segment (" + std::to_string(n) + ") and hold at least half of it");
  // Its own window: the data fill the window's support, so no part of the window multiplies
  // zeros and the padding only interpolates the spectrum on the segment's bins.
  const Eigen::VectorXd wm = hann(static_cast<int>(m));
  Eigen::VectorXd a = Eigen::VectorXd::Zero(n), b = Eigen::VectorXd::Zero(n);
  a.head(m) = (x.array() - x.mean()) * wm.array();
  b.head(m) = (y.array() - y.mean()) * wm.array();
  accumulate(a, b);
  ++short_segments_;
  short_power_ += wm.squaredNorm();
}

void CrossSpectra::push(const Eigen::Ref<const Eigen::VectorXd>& x,
                        const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (x.size() != y.size()) throw DataError("input and target differ in length");
  const auto n = static_cast<std::size_t>(o_.segment);
  const auto step = static_cast<std::size_t>(o_.segment - o_.overlap);
  pending_x_.insert(pending_x_.end(), x.data(), x.data() + x.size());
  pending_y_.insert(pending_y_.end(), y.data(), y.data() + y.size());
  length_ += x.size();
  std::size_t at = 0;  // segments start every `step` samples from the pair's first
  for (; at + n <= pending_x_.size(); at += step) add_segment(&pending_x_[at], &pending_y_[at]);
  at = std::min(at, pending_x_.size());
  pending_x_.erase(pending_x_.begin(), pending_x_.begin() + static_cast<std::ptrdiff_t>(at));
  pending_y_.erase(pending_y_.begin(), pending_y_.begin() + static_cast<std::ptrdiff_t>(at));
}

void CrossSpectra::end_signal() {
  const Eigen::Index length = length_;
  pending_x_.clear();
  pending_y_.clear();
  length_ = 0;
  if (length < o_.segment)
    throw DataError("the signal (" + std::to_string(length) +
                    " samples) is shorter than one segment (" + std::to_string(o_.segment) + ")");
}

std::optional<CrossSpectra::Pair> CrossSpectra::end_signal_keep_short() {
  if (length_ >= o_.segment) {
    end_signal();
    return std::nullopt;
  }
  // Shorter than a segment: no segment was taken, so every sample is still pending.
  Pair p{Eigen::Map<const Eigen::VectorXd>(pending_x_.data(), length_),
         Eigen::Map<const Eigen::VectorXd>(pending_y_.data(), length_)};
  pending_x_.clear();
  pending_y_.clear();
  length_ = 0;
  return p;
}

// scaling="density", one-sided: 1 / (fs sum w^2), doubled except at DC and Nyquist; the sum of
// w^2 over every segment averaged (the short pairs' own windows' included).
Eigen::VectorXd CrossSpectra::density_scale() const {
  if (segments_ == 0) throw DataError("no segment was added to the spectra");
  const long full = segments_ - short_segments_;
  // Without short pairs, SciPy's operations in SciPy's order.
  const double power = short_segments_ == 0 ? rate_ * window_.squaredNorm() * segments_
                                            : rate_ * (window_.squaredNorm() * full + short_power_);
  Eigen::VectorXd s = Eigen::VectorXd::Constant(bins(), 1.0 / power);
  s.segment(1, bins() - 2) *= 2.0;
  return s;
}

Eigen::VectorXd CrossSpectra::sxx() const {
  return sxx_.cwiseProduct(density_scale());
}
Eigen::VectorXd CrossSpectra::syy() const {
  return syy_.cwiseProduct(density_scale());
}
Eigen::VectorXcd CrossSpectra::sxy() const {
  return (sxy_.array() * density_scale().array()).matrix();
}

Response fit(const CrossSpectra& s, const Regularisation& r) {
  Response out;
  out.rate = s.rate();
  out.welch = s.options();
  out.segments = s.segments();
  out.regularisation = r;
  const Eigen::VectorXd sxx = s.sxx(), syy = s.syy();
  const Eigen::VectorXcd sxy = s.sxy();
  const int bins = s.bins();
  out.h = Eigen::VectorXcd::Zero(bins);
  out.coherence = Eigen::VectorXd::Zero(bins);
  out.syy = syy;
  const double n = static_cast<double>(s.segments());
  for (int k = 0; k < bins; ++k) {
    if (!(sxx[k] > 0) || !(syy[k] > 0)) continue;  // nothing to map (the detrended DC bin)
    const double g2 = std::min(1.0, std::norm(sxy[k]) / (sxx[k] * syy[k]));
    out.coherence[k] = g2;
    if (g2 < r.min_coherence || g2 <= 0) continue;
    const double w = r.shrink ? 1.0 / (1.0 + (1.0 - g2) / (2.0 * n * g2)) : 1.0;
    out.h[k] = sxy[k] / sxx[k] * w;
  }
  return out;
}

double Response::coherence_bound() const {
  const double df = rate / welch.segment;
  return std::sqrt(std::max(0.0, (syy.array() * (1.0 - coherence.array())).sum() * df));
}

double Response::target_rms() const {
  return std::sqrt(syy.sum() * rate / welch.segment);
}

std::string serialize(const Response& r) {
  io::KeyValues kv;
  kv.add("kind", "wiener");
  kv.add("domain", to_string(r.domain));
  kv.add("rate", format_number(r.rate));
  kv.add("input", r.input);
  kv.add("input_unit", r.input_unit);
  kv.add("target", r.target);
  kv.add("target_unit", r.target_unit);
  kv.add("window", "hann");
  kv.add("detrend", "constant");
  kv.add("segment", std::to_string(r.welch.segment));
  kv.add("overlap", std::to_string(r.welch.overlap));
  kv.add("segments", std::to_string(r.segments));
  kv.add("shrink", r.regularisation.shrink ? "bendat-piersol" : "none");
  kv.add("min_coherence", format_number(r.regularisation.min_coherence));
  kv.add("coherence_bound", format_number(r.coherence_bound()));
  kv.add("target_rms", format_number(r.target_rms()));
  kv.add("bins", std::to_string(r.h.size()));
  kv.add("columns", kColumns);
  for (const auto& h : r.history) kv.add("history", h);
  std::ostringstream o;
  o << kMagic << '\n' << kv.print() << '\n';
  for (Eigen::Index k = 0; k < r.h.size(); ++k)
    o << format_number(r.frequency(k)) << ' ' << format_number(r.h[k].real()) << ' '
      << format_number(r.h[k].imag()) << ' ' << format_number(r.coherence[k]) << ' '
      << format_number(r.syy[k]) << '\n';
  return o.str();
}

namespace {

// The header's values, each error naming the file and the line.
struct Keys {
  std::string source;
  io::KeyValues kv;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    const io::KeyValue* e = kv.find(key);
    throw DataError(source, (e ? "line " + std::to_string(e->line) + ": " : "") + what);
  }
  std::string get(const std::string& key) const {
    if (auto v = kv.get(key)) return *v;
    throw DataError(source, "the response has no '" + key + "' line");
  }
  double number(const std::string& key) const {
    const auto v = parse_number(get(key));
    if (!v || !std::isfinite(*v)) fail(key, "'" + key + "' is not a number");
    return *v;
  }
  long integer(const std::string& key) const {
    const double v = number(key);
    if (v != std::floor(v) || std::abs(v) > 1e15) fail(key, "'" + key + "' is not an integer");
    return static_cast<long>(v);
  }
};

// The largest segment a response may have: its bins and taps stay a few hundred MiB.
constexpr long kMaxSegment = 1L << 26;

// The largest filter gain (sum of |taps|, at most the sum of |H| over the two-sided spectrum): the
// response and the input share the double range, so that an input below it cannot make the
// output overflow and an output that does is the input's doing.
const double kMaxGain = std::sqrt(std::numeric_limits<double>::max());

}  // namespace

Response parse_response(const std::string& text, const std::string& source) {
  // The magic, the header lines up to the first empty line (or the end), then the bins.
  const std::string_view all(text);
  const std::size_t eol = all.find('\n');
  if (all.substr(0, eol) != kMagic)
    throw DataError(source, "not a Wiener response (rtw-wiener(5)): the first line is not RTWH1");
  std::string_view rest = eol == std::string_view::npos ? "" : all.substr(eol + 1);
  std::size_t end = 0;
  while (end < rest.size() && rest[end] != '\n') {
    const std::size_t nl = rest.find('\n', end);
    end = nl == std::string_view::npos ? rest.size() : nl + 1;
  }
  const std::string_view head = rest.substr(0, end);
  rest.remove_prefix(std::min(end + 1, rest.size()));
  io::KeyValueRules rules;
  rules.first_line = 2;  // line 1 is the magic
  rules.may_repeat = [](std::string_view k) { return k == "history"; };
  const Keys keys{source, with_source(source, [&] { return io::KeyValues::parse(head, rules); })};
  Response r;
  if (keys.get("kind") != "wiener") keys.fail("kind", "'kind' is not 'wiener'");
  const auto d = parse_domain(keys.get("domain"));
  if (!d) keys.fail("domain", "'domain' is not time or space");
  r.domain = *d;
  r.rate = keys.number("rate");
  if (!(r.rate > 0)) keys.fail("rate", "'rate' must be positive");
  r.input = keys.get("input");
  r.input_unit = keys.get("input_unit");
  r.target = keys.get("target");
  r.target_unit = keys.get("target_unit");
  if (keys.get("window") != "hann" || keys.get("detrend") != "constant")
    throw DataError(source, "only window 'hann' and detrend 'constant' are known");
  const long segment = keys.integer("segment"), overlap = keys.integer("overlap");
  if (segment < 8 || segment % 2 || segment > kMaxSegment || overlap < 0 || overlap >= segment)
    keys.fail("segment", "'segment' must be even, from 8 to " + std::to_string(kMaxSegment) +
                             ", and 0 <= 'overlap' < 'segment'");
  r.welch.segment = static_cast<int>(segment);
  r.welch.overlap = static_cast<int>(overlap);
  r.segments = keys.integer("segments");
  const std::string shrink = keys.get("shrink");
  if (shrink != "bendat-piersol" && shrink != "none")
    keys.fail("shrink", "'shrink' is not bendat-piersol or none");
  r.regularisation.shrink = shrink != "none";
  r.regularisation.min_coherence = keys.number("min_coherence");
  if (keys.get("columns") != kColumns)
    keys.fail("columns", std::string("'columns' must be '") + kColumns + "'");
  r.history = keys.kv.all("history");
  const long bins = keys.integer("bins");
  if (bins != r.welch.segment / 2 + 1) keys.fail("bins", "'bins' must be segment / 2 + 1");
  r.h.resize(bins);
  r.coherence.resize(bins);
  r.syy.resize(bins);
  // Bin k is on line first + k: after the magic, the header and the empty line.
  const long first = 3 + static_cast<long>(std::count(head.begin(), head.end(), '\n'));
  std::istringstream in{std::string(rest)};
  std::string line;
  double gain = 0;
  for (long k = 0; k < bins; ++k) {
    const std::string at = "line " + std::to_string(first + k) + ": bin " + std::to_string(k);
    if (!std::getline(in, line))
      throw DataError(source, "the response ends after " + std::to_string(k) + " of " +
                                  std::to_string(bins) + " bins");
    std::istringstream row(line);
    std::string f[5], extra;
    double v[5];
    for (int i = 0; i < 5; ++i) {
      const auto p = (row >> f[i]) ? parse_number(f[i]) : std::nullopt;
      if (!p || !std::isfinite(*p)) throw DataError(source, at + ": five finite numbers expected");
      v[i] = *p;
    }
    if (row >> extra) throw DataError(source, at + ": five numbers expected");
    if (std::abs(v[0] - r.frequency(k)) > 1e-9 * r.rate)
      throw DataError(source, at + ": frequency is not k rate / segment");
    // A reader ignores nothing: a coherence is a squared correlation, in [0, 1].
    if (!(v[3] >= 0 && v[3] <= 1))
      throw DataError(source, at + ": coherence " + f[3] + " is outside [0, 1]");
    r.h[k] = {v[1], v[2]};
    gain += (k == 0 || k == bins - 1 ? 1 : 2) * std::abs(r.h[k]);  // H's two sides
    if (!(gain <= kMaxGain))
      throw DataError(source, at + ": the filter's gain (sum of |H|) exceeds 1.3e154 (the "
                                   "square root of the double range): its output would overflow");
    r.coherence[k] = v[3];
    r.syy[k] = v[4];
  }
  if (std::getline(in, line) && !line.empty()) throw DataError(source, "text after the last bin");
  return r;
}

Response read_response(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, "cannot open the response");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_response(s.str(), path);
}

Eigen::VectorXd centred_taps(const Response& r) {
  // The Hann window over the centred taps: a response sampled on bins is exact only at the bins;
  // between them the untapered FIR interpolates with the Dirichlet kernel, whose 1/k sidelobes
  // carry a large gain from one end of the band to the other (profile -> ABA grows as w^2: a
  // 1e7 gain at 1 kHz leaks into 1 Hz). Tapered, the response is H smoothed over three bins,
  // with sidelobes falling as 1/k^3.
  Eigen::VectorXd g = dsp::centred_taps(r.h, r.welch.segment);
  const int n = r.welch.segment;
  for (int j = 0; j < n; ++j) g[j] *= 0.5 - 0.5 * std::cos(2 * std::numbers::pi * j / n);
  return g;
}

}  // namespace rtw::wiener
