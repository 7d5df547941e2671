// The spectral route of rtw-roughness(1) --from-aba (rtw/condition/roughness.hpp): the profile's
// band power from the ABA's periodograms over the vehicle-track transfer, with its interval.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <complex>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "rtw/condition/roughness.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/dsp/fft.hpp"
#include "rtw/error.hpp"

namespace rtw::condition {

double AbaNoise::at(double f) const {
  if (lowpass <= 0) return density;
  const double r4 = std::pow(f / lowpass, 4);
  return density / ((1 + r4) * (1 + r4));  // |LP|^4 of the zero-phase Butterworth
}

namespace {

// The contact filter in power at wavelength v / f: sinc^2 of the contact length over it.
double contact_power(double length, double f, double speed) {
  const double u = std::numbers::pi * length * f / speed;
  if (u < 1e-9) return 1;
  const double c = std::sin(u) / u;
  return c * c;
}

}  // namespace

double AbaTransfer::at(double f, double speed) const {
  if (frequency.size() < 2 || !(f >= frequency.front()) || !(f <= frequency.back())) return 0;
  const auto hi = std::lower_bound(frequency.begin(), frequency.end(), f);
  const std::size_t k = std::max<std::size_t>(1, static_cast<std::size_t>(hi - frequency.begin()));
  const double g0 = gain2[k - 1], g1 = gain2[k];
  if (!(g0 > 0) || !(g1 > 0)) return 0;
  const double t = std::log(f / frequency[k - 1]) / std::log(frequency[k] / frequency[k - 1]);
  return std::exp((1 - t) * std::log(g0) + t * std::log(g1)) *
         contact_power(contact_length, f, speed);
}

double AbaTransfer::log_variance(double f, double section_windows) const {
  if (frequency.size() < 2 || !(f >= frequency.front()) || !(f <= frequency.back())) return 0;
  const auto k = static_cast<std::size_t>(std::min<std::ptrdiff_t>(
      std::lower_bound(frequency.begin(), frequency.end(), f) - frequency.begin(),
      static_cast<std::ptrdiff_t>(frequency.size()) - 1));
  const double s2 = spread.size() > k ? spread[k] * spread[k] : 0;
  const double m = windows.size() > k && windows[k] > 0 ? windows[k] : 1;
  return s2 / std::max(section_windows, 1.0) + std::numbers::pi / 2 * s2 / m;
}

bool AbaTransfer::on_line(double f, double speed) const {
  const double wavelength = speed / f;
  for (double line : lines)
    if (std::abs(wavelength / line - 1) < line_width) return true;
  return false;
}

namespace {

// The regularised lower incomplete gamma function P(a, x): its series below a + 1, the
// continued fraction of 1 - P above (modified Lentz), both to 1e-14.
double gamma_p(double a, double x) {
  if (x <= 0) return 0;
  const double log_front = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1) {
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000 && std::abs(term) > 1e-14 * sum; ++n)
      term *= x / (a + n), sum += term;
    return sum * std::exp(log_front);
  }
  constexpr double tiny = 1e-300;
  double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b, d = std::abs(d) < tiny ? tiny : d;
    c = b + an / c, c = std::abs(c) < tiny ? tiny : c;
    d = 1 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1) < 1e-14) break;
  }
  return 1 - std::exp(log_front) * h;
}

}  // namespace

double chi2_quantile(double p, double nu) {
  // P(nu / 2, q / 2) = p by bisection (the CDF is monotone; 200 halvings reach rounding).
  double lo = 0, hi = nu + 40 * std::sqrt(2 * nu) + 100;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (gamma_p(nu / 2, mid / 2) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void FromAbaOptions::validate() const {
  if (!(window >= 0)) throw UsageError("--window must not be negative");
  if (!(confidence > 0 && confidence < 1)) throw UsageError("--confidence must be in (0, 1)");
  if (!(noise.density >= 0)) throw UsageError("--noise-density must not be negative");
  if (!(noise.lowpass >= 0)) throw UsageError("--lowpass must not be negative");
  if (!(max_speed_change > 0)) throw UsageError("--max-speed-change must be positive");
}

void TransferFitOptions::validate() const {
  if (!(window > 0)) throw UsageError("--window must be positive");
  if (!(contact_length >= 0)) throw UsageError("--contact-length must not be negative");
  if (!(line_width > 0 && line_width < 0.5)) throw UsageError("--line-width must be in (0, 0.5)");
  for (double l : lines)
    if (!(l > 0)) throw UsageError("--line must be a positive wavelength, m");
  if (!(shortest_reference >= 0)) throw UsageError("--shortest-reference must not be negative");
  if (!(despike_length >= 0 && despike_threshold > 0))
    throw UsageError("--despike must be a non-negative length");
  if (!(noise.density >= 0)) throw UsageError("--noise-density must not be negative");
}

namespace {

// The windows [j step, j step + window) on one grid along the track (step half a window) of a
// stream as it arrives. A window's run of frames ends when a frame outside it (or without a
// finite position) follows frames inside it; a run at or above the minimum speed, its speed
// within max_change of its mean, of at least 16 frames is handed to `emit(j, speed, columns)`
// (the chosen columns of its frames). A window entered again later is `split`: not one run,
// left out as a whole by the caller (its emission void). Only the frames of the open windows
// whose speed is still steady are held: a window of track, not the journey.
class WindowRuns {
 public:
  using Emit = std::function<void(long long, double, const Eigen::MatrixXd&)>;
  WindowRuns(const Header& h, const TrackOptions& t, double window, double max_change,
             std::vector<int> columns, Emit emit)
      : step_(window / 2),
        max_change_(max_change),
        min_speed_(t.min_speed),
        shift_(track_shift(h)),
        position_(h.channel_index(t.position)),
        speed_(h.channel_index(t.speed)),
        columns_(std::move(columns)),
        emit_(std::move(emit)) {}

  void push(const Frames& block) {
    for (Eigen::Index r = 0; r < block.rows(); ++r) frame(block.row(r));
  }
  void finish() {
    while (!open_.empty()) close(open_.begin()->first, next_);
  }
  const std::set<long long>& split() const { return split_; }
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;

 private:
  struct Open {
    long long first;  // frame index
    double vmin = std::numeric_limits<double>::infinity(), vmax = 0, vsum = 0;
    bool steady = true;
  };
  double step_, max_change_, min_speed_, shift_;
  int position_, speed_;
  std::vector<int> columns_;
  Emit emit_;
  std::map<long long, Open> open_;
  std::set<long long> seen_, split_;
  std::deque<std::vector<double>> held_;  // speed, then the columns, of frames base_...
  long long base_ = 0, next_ = 0;

  void frame(const Eigen::Ref<const Eigen::RowVectorXd>& f) {
    const double x = f[position_] - shift_, v = std::abs(f[speed_]);
    const long long i = next_++;
    if (std::isfinite(x) && v >= min_speed_)
      lowest = std::min(lowest, x), highest = std::max(highest, x);
    long long j0 = 1, j1 = 0;  // the windows holding x (none without a position)
    if (std::isfinite(x)) j1 = static_cast<long long>(std::floor(x / step_)), j0 = j1 - 1;
    for (auto it = open_.begin(); it != open_.end();) {
      const long long w = (it++)->first;
      if (w < j0 || w > j1) close(w, i);
    }
    for (long long w = j0; w <= j1; ++w) {
      if (open_.count(w)) continue;
      if (seen_.count(w))
        split_.insert(w);
      else
        open_[w] = Open{i};
    }
    for (long long w = j0; w <= j1; ++w) {
      Open& o = open_[w];
      o.vmin = std::min(o.vmin, v), o.vmax = std::max(o.vmax, v), o.vsum += v;
      // Unsteady whatever comes: the mean is at most vmax.
      if (o.vmax - o.vmin > max_change_ * o.vmax) o.steady = false;
    }
    std::vector<double> row{v};
    for (int c : columns_) row.push_back(f[c]);
    held_.push_back(std::move(row));
    // Drop the frames no steady open window needs.
    long long keep = next_;
    for (const auto& [w, o] : open_)
      if (o.steady) keep = std::min(keep, o.first);
    while (base_ < keep) held_.pop_front(), ++base_;
  }

  // The run of window w: frames [first, end).
  void close(long long w, long long end) {
    const Open o = open_.at(w);
    open_.erase(w);
    seen_.insert(w);
    const long long n = end - o.first;
    const double mean = o.vsum / static_cast<double>(std::max(n, 1LL));
    if (n < 16 || !o.steady || !(mean >= min_speed_) || o.vmax - o.vmin > max_change_ * mean)
      return;
    Eigen::MatrixXd cols(n, static_cast<Eigen::Index>(columns_.size()));
    for (long long k = 0; k < n; ++k)
      for (std::size_t c = 0; c < columns_.size(); ++c)
        cols(k, static_cast<Eigen::Index>(c)) =
            held_[static_cast<std::size_t>(o.first + k - base_)][c + 1];
    emit_(w, mean, cols);
  }
};

// The one-sided Hann periodogram of x, scaled as qcar::periodogram (white noise of density S
// gives S), zero-padded to the next fast FFT length (2^a 3^b 5^c) so that no window's length
// meets a large prime factor: its bins rate / size() apart, x.size() / size() of a bin apart
// in resolution.
Eigen::VectorXd padded_periodogram(const Eigen::Ref<const Eigen::VectorXd>& x, double rate,
                                   Eigen::Index& fft_size) {
  const Eigen::Index n = x.size();
  fft_size = dsp::fast_size(n);
  Eigen::VectorXd y(n);
  double w2 = 0;
  const double mean = x.mean();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = 0.5 * (1 - std::cos(2 * std::numbers::pi * static_cast<double>(i) / n));
    y[i] = w * (x[i] - mean), w2 += w * w;
  }
  Eigen::VectorXd I = (2 / (rate * w2)) * dsp::rfft(y, fft_size).cwiseAbs2();
  I[0] /= 2;
  if (fft_size % 2 == 0) I[fft_size / 2] /= 2;
  return I;
}

// The index of channel `name` of a time-domain stream, which must be in `unit`, with the
// position and speed channels the windows need.
int spectral_channel(const Header& h, const std::string& name, const std::string& unit,
                     const TrackOptions& track) {
  if (h.domain() != Domain::time)
    throw DataError("the spectral route needs a time-domain stream (with position and speed)");
  const int c = h.channel_index(name);
  if (h.units()[static_cast<std::size_t>(c)] != unit)
    throw DataError("channel '" + name + "' is in " + h.units()[static_cast<std::size_t>(c)] +
                    ", not " + unit);
  h.channel_index(track.position);
  if (!h.find_channel(track.speed))
    throw DataError("no speed channel '" + track.speed +
                    "': the spectral route needs the speed of every window");
  return c;
}

// Dirt spikes out of a reference: samples more than `threshold` robust SDs above the running
// median over `samples` (odd) take the median; NaN stays NaN.
Eigen::VectorXd despike(const Eigen::VectorXd& z, Eigen::Index samples, double threshold) {
  const Eigen::Index n = z.size(), half = samples / 2;
  if (half < 1) return z;
  Eigen::VectorXd median(n), deviation(n);
  std::vector<double> w;
  std::vector<double> finite_dev;
  for (Eigen::Index i = 0; i < n; ++i) {
    w.clear();
    for (Eigen::Index k = std::max<Eigen::Index>(0, i - half); k <= std::min(n - 1, i + half); ++k)
      if (std::isfinite(z[k])) w.push_back(z[k]);
    median[i] = std::nan("");
    if (w.empty() || !std::isfinite(z[i])) continue;
    std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2), w.end());
    median[i] = w[w.size() / 2];
    finite_dev.push_back(std::abs(z[i] - median[i]));
  }
  if (finite_dev.empty()) return z;
  std::nth_element(finite_dev.begin(),
                   finite_dev.begin() + static_cast<std::ptrdiff_t>(finite_dev.size() / 2),
                   finite_dev.end());
  const double sd = 1.4826 * finite_dev[finite_dev.size() / 2];
  Eigen::VectorXd out = z;
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::isfinite(z[i]) && z[i] - median[i] > threshold * sd) out[i] = median[i];
  return out;
}

// The 1/6-octave bands of the fit: edges 2^(e / 6) Hz from 1 Hz up to the Nyquist frequency.
std::vector<double> fit_edges(double nyquist) {
  std::vector<double> edges;
  for (int e = 0; std::pow(2.0, e / 6.0) <= nyquist; ++e) edges.push_back(std::pow(2.0, e / 6.0));
  return edges;
}

}  // namespace

TransferFit::TransferFit(std::string aba, std::string reference, const TrackOptions& track,
                         const TransferFitOptions& o)
    : aba_(std::move(aba)), reference_(std::move(reference)), track_(track), o_(o) {
  track_.validate();
  o_.validate();
}

template <class Feed>
void TransferFit::add(const Header& h, Feed&& feed) {
  if (rate_ == 0) rate_ = h.rate(), edges_ = fit_edges(rate_ / 2);
  if (h.rate() != rate_)
    throw DataError("the training streams have different rates (" + format_number(rate_) + " and " +
                    format_number(h.rate()) + " Hz)");
  const int y = spectral_channel(h, aba_, "m/s^2", track_);
  const int z = h.channel_index(reference_);
  if (h.units()[static_cast<std::size_t>(z)] != "m")
    throw DataError("the reference '" + reference_ + "' is not a profile in m");
  AbaTransfer lines;
  lines.lines = o_.lines, lines.line_width = o_.line_width;
  // Per window, the ratio of each band of frequency it reaches: (band, ratio).
  std::map<long long, std::vector<std::pair<std::size_t, double>>> found;
  WindowRuns runs(
      h, track_, o_.window, o_.max_speed_change, {y, z},
      [&](long long j, double speed, const Eigen::MatrixXd& cols) {
        if (!cols.allFinite()) return;
        Eigen::VectorXd zw = cols.col(1);
        if (o_.despike_length > 0)
          zw = despike(zw,
                       2 * static_cast<Eigen::Index>(o_.despike_length / (speed / rate_) / 2) + 1,
                       o_.despike_threshold);
        Eigen::Index size = 0;
        const Eigen::VectorXd Iy = padded_periodogram(cols.col(0), rate_, size);
        const Eigen::VectorXd Ix = padded_periodogram(zw, rate_, size);
        const double df = rate_ / static_cast<double>(size);
        auto& out = found[j];
        for (std::size_t e = 0; e + 1 < edges_.size(); ++e) {
          if (speed / edges_[e + 1] < o_.shortest_reference) break;  // its floor
          double num = 0, den = 0;
          int bins = 0;
          for (auto b = static_cast<Eigen::Index>(std::ceil(edges_[e] / df));
               b < Iy.size() && static_cast<double>(b) * df < edges_[e + 1]; ++b) {
            const double f = static_cast<double>(b) * df;
            if (f <= 0 || lines.on_line(f, speed)) continue;
            num += Iy[b] - o_.noise.at(f);
            den += Ix[b] * contact_power(o_.contact_length, f, speed);
            ++bins;
          }
          if (bins >= 2 && den > 0) out.emplace_back(e, num / den);
        }
      });
  feed(runs);
  runs.finish();
  if (ratios_.size() < edges_.size()) ratios_.resize(edges_.size());
  for (const auto& [j, list] : found)
    if (!runs.split().count(j))
      for (const auto& [e, r] : list) ratios_[e].push_back(r);
}

void TransferFit::add(StreamReader& reader) {
  add(reader.header(), [&](WindowRuns& runs) {
    Frames block;
    while (reader.read(block)) runs.push(block);
  });
}

void TransferFit::add(const Signal& s) {
  add(s.header, [&](WindowRuns& runs) { runs.push(s.frames); });
}

AbaTransfer TransferFit::result() const {
  AbaTransfer t;
  t.contact_length = o_.contact_length, t.lines = o_.lines, t.line_width = o_.line_width;
  for (std::size_t e = 0; e < ratios_.size(); ++e) {
    std::vector<double> r = ratios_[e];
    if (r.empty() || static_cast<int>(r.size()) < o_.min_windows) continue;
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    const double median = r[r.size() / 2];
    t.frequency.push_back(std::sqrt(edges_[e] * edges_[e + 1]));
    t.gain2.push_back(median > 0 ? median : 0);
    // The spread of ln(ratio): 1.4826 MAD of the logs of the positive ratios.
    std::vector<double> dev;
    for (double x : r)
      if (x > 0 && median > 0) dev.push_back(std::abs(std::log(x / median)));
    double spread = 0;
    if (!dev.empty()) {
      std::nth_element(dev.begin(), dev.begin() + static_cast<std::ptrdiff_t>(dev.size() / 2),
                       dev.end());
      spread = 1.4826 * dev[dev.size() / 2];
    }
    t.spread.push_back(spread);
    t.windows.push_back(static_cast<int>(r.size()));
  }
  if (t.frequency.size() < 2)
    throw DataError("no band of the transfer has " + std::to_string(o_.min_windows) +
                    " windows of steady speed in the training streams");
  return t;
}

AbaTransfer fit_aba_transfer(const std::vector<Signal>& pairs, const std::string& aba,
                             const std::string& reference, const TrackOptions& track,
                             const TransferFitOptions& o) {
  if (pairs.empty()) throw UsageError("--fit-transfer needs --train FILE");
  TransferFit fit(aba, reference, track, o);
  for (const Signal& s : pairs) fit.add(s);
  return fit.result();
}

std::string format_transfer(const AbaTransfer& t) {
  std::string out =
      "# rtw-transfer(5): the vehicle-track transfer in power of rtw-roughness --from-aba\n";
  out += "contact_length: " + format_number(t.contact_length) + "\n";
  out += "line_width: " + format_number(t.line_width) + "\n";
  if (!t.lines.empty()) {
    out += "lines:";
    for (double l : t.lines) out += " " + format_number(l);
    out += "\n";
  }
  for (std::size_t k = 0; k < t.frequency.size(); ++k)
    out += "band: " + format_number(t.frequency[k]) + " " + format_number(t.gain2[k]) + " " +
           format_number(t.spread[k]) + " " + std::to_string(t.windows[k]) + "\n";
  return out;
}

AbaTransfer parse_transfer(const std::string& text, const std::string& source) {
  AbaTransfer t;
  t.lines.clear();
  std::istringstream in(text);
  std::string line;
  int number = 0;
  std::set<std::string> seen;
  auto bad = [&](const std::string& why) {
    return DataError(source + ":" + std::to_string(number) + ": " + why);
  };
  auto numbers = [&](const std::string& rest) {
    std::istringstream r(rest);
    std::vector<double> v;
    std::string word;
    while (r >> word) {
      char* end = nullptr;
      const double d = std::strtod(word.c_str(), &end);
      if (end == word.c_str() || *end || !std::isfinite(d) || d < 0)
        throw bad("not a number: " + word);
      v.push_back(d);
    }
    return v;
  };
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) throw bad("expected 'key: value'");
    const std::string key = line.substr(0, colon);
    const std::vector<double> v = numbers(line.substr(colon + 1));
    if (key != "band" && !seen.insert(key).second) throw bad("repeated key '" + key + "'");
    if (key == "contact_length" && v.size() == 1) {
      t.contact_length = v[0];
    } else if (key == "line_width" && v.size() == 1) {
      t.line_width = v[0];
    } else if (key == "lines") {
      t.lines = v;
    } else if (key == "band" && v.size() == 4) {
      if (!t.frequency.empty() && !(v[0] > t.frequency.back()))
        throw bad("band frequencies must increase");
      if (v[3] != std::floor(v[3])) throw bad("a band's windows must be a whole number");
      t.frequency.push_back(v[0]), t.gain2.push_back(v[1]), t.spread.push_back(v[2]);
      t.windows.push_back(static_cast<int>(v[3]));
    } else {
      throw bad("unknown key or wrong number of values: '" + key + "'");
    }
  }
  if (t.frequency.size() < 2) throw DataError(source + ": fewer than two bands");
  return t;
}

AbaTransfer read_transfer(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw DataError(path + ": cannot open: " + std::strerror(errno));
  std::stringstream text;
  text << f.rdbuf();
  return parse_transfer(text.str(), path);
}

namespace {

// Per band, the sums of one section over its windows.
struct BandSums {
  double total = 0, noise = 0;  // sum over windows of sum_f I / G df, S_n / G df
  double bins = 0;
  int windows = 0;
  double centre_frequency = 0;  // sum over windows of the band centre's frequency there
  BandSums& operator+=(const BandSums& o) {
    total += o.total, noise += o.noise, bins += o.bins, windows += o.windows;
    centre_frequency += o.centre_frequency;
    return *this;
  }
};

// erf^-1(p) by bisection (the interval's normal quantile: sqrt 2 erf^-1(confidence)).
double erf_inverse(double p) {
  double lo = 0, hi = 6;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The Hann window's variance factors: neighbouring bins of one periodogram correlate by
// (2/3)^2 and (1/6)^2 in power, windows overlapping by half by (1/3)^2.
constexpr double kBinFactor = 1 + 2 * (4.0 / 9) + 2 * (1.0 / 36);
constexpr double kOverlapCorrelation = 1.0 / 9;

// Adds one window to the section's sums, band by band: the bins on a line left out and the
// band's sum scaled by its bins over those kept.
void add_window(const Eigen::Ref<const Eigen::VectorXd>& aba, double speed, double rate,
                double window, const std::vector<Band>& bands, const AbaTransfer& transfer,
                const AbaNoise& noise, std::vector<BandSums>& sums) {
  Eigen::Index size = 0;
  const Eigen::VectorXd I = padded_periodogram(aba, rate, size);
  const double df = rate / static_cast<double>(size);
  // The padded bins are closer than the window resolves: the degrees of freedom count them at
  // n / size each.
  const double resolved = static_cast<double>(aba.size()) / static_cast<double>(size);
  for (std::size_t b = 0; b < bands.size(); ++b) {
    if (bands[b].longest > window / 4) continue;
    double total = 0, nn = 0, bins = 0, all = 0;
    bool carried = true;
    for (Eigen::Index k = 1; k < I.size(); ++k) {
      const double f = static_cast<double>(k) * df, wavelength = speed / f;
      if (wavelength > bands[b].longest) continue;
      if (wavelength <= bands[b].shortest) break;
      ++all;
      if (transfer.on_line(f, speed)) continue;
      const double g = transfer.at(f, speed);
      if (!(g > 0)) {
        carried = false;
        break;
      }
      total += I[k] / g * df, nn += noise.at(f) / g * df, bins += 1;
    }
    if (!carried || bins == 0) continue;
    const double scale = all / bins;
    sums[b].total += total * scale, sums[b].noise += nn * scale, sums[b].bins += bins * resolved;
    sums[b].centre_frequency += speed / bands[b].centre;
    ++sums[b].windows;
  }
}
// The level and interval of one band of a section from its sums.
void band_estimate(const BandSums& s, const AbaTransfer& transfer, double confidence, double& level,
                   double& lo, double& hi) {
  level = lo = hi = std::nan("");
  if (s.windows == 0) return;
  const double w = s.windows, total = s.total / w, noise = s.noise / w;
  const double overlap = 1 + 2 * kOverlapCorrelation * (w - 1) / w;
  const double nu = 2 * s.bins / (kBinFactor * overlap);
  const double alpha = 1 - confidence;
  const double q_lo = chi2_quantile(alpha / 2, nu), q_hi = chi2_quantile(1 - alpha / 2, nu);
  const double mean_lo = total * nu / q_hi, mean_hi = total * nu / q_lo;
  auto db = [](double p) { return 10 * std::log10(p / 1e-12); };
  // The transfer's uncertainty in dB, a normal in ln G.
  const double z = std::sqrt(2.0) * erf_inverse(confidence);
  const double g =
      z * 10 / std::log(10.0) * std::sqrt(transfer.log_variance(s.centre_frequency / w, w));
  if (mean_lo - noise > 0 && total - noise > 0) {
    level = db(total - noise), lo = db(mean_lo - noise), hi = db(mean_hi - noise);
    // ... in quadrature with each half-width of the chi-square interval.
    lo = level - std::hypot(level - lo, g), hi = level + std::hypot(hi - level, g);
    return;
  }
  // An upper bound: at least the excess the noise alone could show at this confidence.
  hi = db(std::max(mean_hi - noise, noise * (nu / q_lo - 1))) + g;
}

}  // namespace

namespace {

// The spectral route over a stream fed to the windows by `feed`: each window's band sums when
// its run ends, the sections assembled at the end.
template <class Feed>
RoughnessSpectrum from_aba(const Header& h, const std::string& aba_channel,
                           const AbaTransfer& transfer, const TrackOptions& track,
                           const RoughnessOptions& o, const FromAbaOptions& opt, Feed&& feed) {
  o.validate();
  track.validate();
  opt.validate();
  const int c = spectral_channel(h, aba_channel, "m/s^2", track);
  const double rate = h.rate();
  RoughnessSpectrum out;
  out.bands = roughness_bands();
  const auto nb = static_cast<Eigen::Index>(out.bands.size());
  // (0: one window per section, weighting its track as the profile route's one Hann window does)
  const double window = opt.window > 0 ? opt.window : o.section;
  const double step = window / 2;
  std::map<long long, std::vector<BandSums>> sums_of;
  WindowRuns runs(h, track, window, opt.max_speed_change, {c},
                  [&](long long j, double speed, const Eigen::MatrixXd& cols) {
                    if (!cols.allFinite()) return;
                    auto& sums = sums_of[j];
                    sums.resize(out.bands.size());
                    add_window(cols.col(0), speed, rate, window, out.bands, transfer, opt.noise,
                               sums);
                  });
  feed(runs);
  runs.finish();
  const double lowest = runs.lowest, highest = runs.highest;
  if (!(highest > lowest)) throw DataError("no frame moves at or above the minimum speed");
  Eigen::VectorXd power_sum = Eigen::VectorXd::Zero(nb), count = Eigen::VectorXd::Zero(nb);
  for (double k = std::ceil(lowest / o.section - 1e-9); (k + 1) * o.section <= highest + 1e-9;
       k += 1) {
    const double a = k * o.section;
    std::vector<BandSums> sums(out.bands.size());
    int used = 0;
    const auto j0 = static_cast<long long>(std::ceil(a / step - 1e-9));
    for (long long w = j0; static_cast<double>(w) * step + window <= a + o.section + 1e-9; ++w) {
      const auto it = sums_of.find(w);
      if (it == sums_of.end() || runs.split().count(w)) continue;
      for (std::size_t b = 0; b < sums.size(); ++b) sums[b] += it->second[b];
      ++used;
    }
    if (used == 0) {
      ++out.left_out;
      continue;
    }
    Section sec{a, a + o.section, Eigen::VectorXd(nb), Eigen::VectorXd(nb), Eigen::VectorXd(nb)};
    for (Eigen::Index b = 0; b < nb; ++b) {
      band_estimate(sums[static_cast<std::size_t>(b)], transfer, opt.confidence, sec.level[b],
                    sec.lo[b], sec.hi[b]);
      if (std::isfinite(sec.level[b]))
        power_sum[b] += std::pow(10.0, sec.level[b] / 10), ++count[b];
    }
    out.sections.push_back(std::move(sec));
  }
  if (out.sections.empty()) {
    if (out.left_out > 0)
      throw DataError("no whole section of " + format_number(o.section) +
                      " m has a window of steady speed: no spectrum");
    throw DataError("the journey (" + format_number(lowest) + " to " + format_number(highest) +
                    " m) covers no whole section of " + format_number(o.section) + " m");
  }
  out.all = Eigen::VectorXd::Constant(nb, std::nan(""));
  for (Eigen::Index b = 0; b < nb; ++b)
    if (count[b] > 0) out.all[b] = 10 * std::log10(power_sum[b] / count[b]);
  return out;
}

}  // namespace

RoughnessSpectrum roughness_from_aba(const Signal& s, const std::string& aba_channel,
                                     const AbaTransfer& transfer, const TrackOptions& track,
                                     const RoughnessOptions& o, const FromAbaOptions& opt) {
  return from_aba(s.header, aba_channel, transfer, track, o, opt,
                  [&](WindowRuns& runs) { runs.push(s.frames); });
}

RoughnessSpectrum roughness_from_aba(StreamReader& reader, const std::string& aba_channel,
                                     const AbaTransfer& transfer, const TrackOptions& track,
                                     const RoughnessOptions& o, const FromAbaOptions& opt) {
  return from_aba(reader.header(), aba_channel, transfer, track, o, opt, [&](WindowRuns& runs) {
    Frames block;
    while (reader.read(block)) runs.push(block);
  });
}

}  // namespace rtw::condition
