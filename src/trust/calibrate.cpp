// Fitting an SD model on journeys with a reference (rtw/trust/calibrate.hpp): rtw-calibrate.
#include "rtw/trust/calibrate.hpp"

#include <cmath>
#include <nlopt.hpp>
#include <sstream>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"

namespace rtw::trust {

std::vector<SdFeature> default_features() {
  using S = SdFeature::Source;
  std::vector<SdFeature> f;
  for (auto [lo, hi] : std::vector<std::pair<double, double>>{
           {1, 2}, {2, 5}, {5, 10}, {10, 30}, {30, 100}, {100, 1000}})
    f.push_back({S::input, lo, hi, 0});
  f.push_back({S::estimate, 1, 2, 0});
  f.push_back({S::estimate, 0, 1, 0});
  return f;
}

namespace {

std::vector<SdFeature> parse_features(const std::string& text) {
  std::vector<SdFeature> out;
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) {
    std::stringstream parts(item);
    std::string source, lo, hi;
    if (!std::getline(parts, source, ':') || !std::getline(parts, lo, ':') ||
        !std::getline(parts, hi))
      throw UsageError("--features: SOURCE:LOW:HIGH expected, got '" + item + "'");
    SdFeature f;
    const auto from = parse_source(source);
    if (!from)
      throw UsageError("--features: the source is input or estimate, not '" + source + "'");
    f.source = *from;
    f.low = cli::to_double("--features", lo);
    f.high = cli::to_double("--features", hi);
    if (f.low < 0 || f.high < 0 || (f.high > 0 && f.high <= f.low))
      throw UsageError("--features: 0 <= LOW < HIGH (or HIGH 0) in '" + item + "'");
    out.push_back(f);
  }
  if (out.empty()) throw UsageError("--features lists no feature");
  return out;
}

// The features of one source column over the whole signal (LocalPower), one column each.
Eigen::MatrixXd powers(const Eigen::VectorXd& x, double rate, double window,
                       const std::vector<SdFeature>& features, SdFeature::Source source) {
  std::vector<std::pair<double, double>> bands;
  for (const auto& f : features)
    if (f.source == source) bands.push_back({f.low, f.high});
  if (bands.empty()) return Eigen::MatrixXd(x.size(), 0);
  LocalPower p(rate, window, bands);
  return stage::run_kernel(p, x);
}

}  // namespace

void CalibrateOptions::register_on(cli::Parser& p) {
  p.positional(&pairs, "ESTIMATE:REFERENCE", 1);
  p.option("estimate", &estimate, "NAME", "the estimate's channel in the ESTIMATE streams");
  p.option("input", &input, "NAME", "the input channel the ESTIMATE streams carry (e.g. aba_left)",
           cli::Default::words("required"));
  p.option("reference", &reference, "NAME", "the reference's channel in the REFERENCE streams",
           cli::Default::words("required"));
  p.option("features", &features, "LIST",
           "the model's features, SOURCE:LOW:HIGH,... (SOURCE input or estimate, the band in Hz; "
           "0:0 the whole signal)",
           cli::Default::words("input:1:2,input:2:5,input:5:10,input:10:30,input:30:100,"
                               "input:100:1000,estimate:1:2,estimate:0:1"));
  p.option("window", &window, "S", "the windows of the fit and of the model's local power (s)");
  p.output(&output);
}

void CalibrateOptions::validate() const {
  if (input.empty()) throw UsageError("give the input channel with --input");
  if (reference.empty()) throw UsageError("give the reference channel with --reference");
  if (!(window > 0)) throw UsageError("--window must be positive");
  if (!features.empty()) parse_features(features);
  for (const auto& p : pairs)
    if (p.find(':') == std::string::npos)
      throw UsageError("'" + p + "': ESTIMATE:REFERENCE expected");
}

CalibrationWindows calibration_windows(const Signal& est, const Signal& ref,
                                       const CalibrateOptions& o,
                                       const std::vector<SdFeature>& features) {
  const Header& he = est.header;
  const Header& hr = ref.header;
  if (he.domain() != Domain::time || hr.domain() != Domain::time)
    throw DataError("the calibration works in the time domain");
  if (std::abs(he.rate() - hr.rate()) > 1e-9 * he.rate())
    throw DataError("the estimate's rate " + format_number(he.rate()) +
                    " differs from the reference's " + format_number(hr.rate()));
  const double rate = he.rate();
  const int ce = he.channel_index(o.estimate), ci = he.channel_index(o.input);
  const int cr = hr.channel_index(o.reference);
  const std::optional<int> cv = stage::valid_column(he, ce);
  const Eigen::VectorXd x = est.frames.col(ci), y = est.frames.col(ce);
  const Eigen::MatrixXd pin = powers(x, rate, o.window, features, SdFeature::Source::input);
  const Eigen::MatrixXd pest = powers(y, rate, o.window, features, SdFeature::Source::estimate);
  // Reference frame k is estimate frame k + offset.
  const auto offset = static_cast<Eigen::Index>(std::llround((hr.start() - he.start()) * rate));
  const Eigen::Index first = std::max<Eigen::Index>(0, offset);
  const Eigen::Index end = std::min<Eigen::Index>(est.frames.rows(), ref.frames.rows() + offset);
  const auto n = std::max<Eigen::Index>(1, std::llround(o.window * rate));
  CalibrationWindows w;
  for (Eigen::Index a = first; a + n <= end; a += n) {
    double se = 0;
    Eigen::VectorXd f = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(features.size()));
    bool usable = true;
    for (Eigen::Index i = a; i < a + n && usable; ++i) {
      const double e = y(i) - ref.frames(i - offset, cr);
      usable = std::isfinite(e) && (!cv || stage::is_valid(est.frames(i, *cv)));
      se += e * e;
      for (Eigen::Index k = 0, ki = 0, ke = 0; k < f.size(); ++k)
        f(k) += features[static_cast<std::size_t>(k)].source == SdFeature::Source::input
                    ? pin(i, ki++)
                    : pest(i, ke++);
    }
    if (!usable) continue;
    w.mse.push_back(se / static_cast<double>(n));
    w.features.push_back(f / static_cast<double>(n));
  }
  return w;
}

namespace {

struct Fit {
  const std::vector<CalibrationWindows>* windows;
  double scale;  // the mean mse: the variances are fitted in its unit, for conditioning
};

// The negative log-likelihood in theta = log(floor, gains) and its gradient.
double objective(const std::vector<double>& theta, std::vector<double>& grad, void* data) {
  const Fit& fit = *static_cast<const Fit*>(data);
  const std::size_t k = theta.size();
  std::vector<double> c(k);
  for (std::size_t i = 0; i < k; ++i) c[i] = std::exp(theta[i]);
  if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
  double j = 0;
  for (const auto& w : *fit.windows)
    for (std::size_t i = 0; i < w.mse.size(); ++i) {
      double v = c[0];
      for (std::size_t f = 1; f < k; ++f)
        v += c[f] * w.features[i](static_cast<Eigen::Index>(f - 1));
      const double m = w.mse[i] / fit.scale;
      j += std::log(v) + m / v;
      if (grad.empty()) continue;
      const double d = 1 / v - m / (v * v);
      grad[0] += d * c[0];
      for (std::size_t f = 1; f < k; ++f)
        grad[f] += d * c[f] * w.features[i](static_cast<Eigen::Index>(f - 1));
    }
  return j;
}

}  // namespace

SdModel fit_sd_model(const std::vector<CalibrationWindows>& windows,
                     std::vector<SdFeature> features, double window) {
  std::size_t count = 0;
  double mean = 0;
  for (const auto& w : windows)
    for (double m : w.mse) mean += m, ++count;
  if (count < 4 * (features.size() + 1))
    throw DataError("only " + std::to_string(count) + " windows where the estimate is valid: " +
                    std::to_string(4 * (features.size() + 1)) + " at least are needed for " +
                    std::to_string(features.size() + 1) + " coefficients");
  mean /= static_cast<double>(count);
  if (!(mean > 0))
    throw DataError("the estimates equal the references where valid: no error to model");
  // Features scaled so that each alone would explain the mean error: theta starts at log(1/k).
  const std::size_t k = features.size() + 1;
  std::vector<double> fmean(features.size(), 0.0);
  for (const auto& w : windows)
    for (const auto& f : w.features)
      for (std::size_t i = 0; i < features.size(); ++i)
        fmean[i] += f(static_cast<Eigen::Index>(i)) / static_cast<double>(count);
  std::vector<CalibrationWindows> scaled = windows;
  for (auto& w : scaled)
    for (auto& f : w.features)
      for (std::size_t i = 0; i < features.size(); ++i)
        f(static_cast<Eigen::Index>(i)) =
            fmean[i] > 0 ? f(static_cast<Eigen::Index>(i)) / fmean[i] : 0;
  Fit fit{&scaled, mean};
  const std::vector<double> start(k, std::log(1.0 / static_cast<double>(k)));
  auto minimise = [&](nlopt::algorithm a, std::vector<double>& theta) {
    nlopt::opt opt(a, static_cast<unsigned>(k));
    opt.set_min_objective(objective, &fit);
    opt.set_lower_bounds(std::vector<double>(k, -40.0));
    opt.set_upper_bounds(std::vector<double>(k, 10.0));
    opt.set_xtol_rel(1e-10);
    opt.set_maxeval(2000);
    double best = 0;
    opt.optimize(theta, best);
  };
  std::vector<double> theta = start;
  try {
    minimise(nlopt::LD_LBFGS, theta);
  } catch (const std::exception&) {
    // L-BFGS's line search can end in NLopt's generic failure near a flat optimum (a feature
    // the data hardly use): the derivative-free BOBYQA from the same start does not need one.
    theta = start;
    try {
      minimise(nlopt::LN_BOBYQA, theta);
    } catch (const nlopt::roundoff_limited&) {
    } catch (const std::exception& e) {
      throw DataError(std::string("the SD model's fit failed: ") + e.what());
    }
  }
  SdModel m;
  m.window = window;
  m.floor = std::exp(theta[0]) * mean;
  for (std::size_t i = 0; i < features.size(); ++i)
    features[i].gain = fmean[i] > 0 ? std::exp(theta[i + 1]) * mean / fmean[i] : 0;
  m.features = std::move(features);
  return m;
}

SdModel calibrate(const CalibrateOptions& o) {
  o.validate();
  const std::vector<SdFeature> features =
      o.features.empty() ? default_features() : parse_features(o.features);
  std::vector<CalibrationWindows> windows;
  std::string unit, input_unit;
  std::vector<std::string> files;
  for (const auto& pair : o.pairs) {
    const auto colon = pair.rfind(':');
    const std::string ef = pair.substr(0, colon), rf = pair.substr(colon + 1);
    const Signal est = read_signal(ef);
    const Signal ref = read_signal(rf);
    with_source(rf, [&] { ref.header.channel_index(o.reference); });
    with_source(ef, [&] {
      windows.push_back(calibration_windows(est, ref, o, features));
      const Header& h = est.header;
      const std::string u = h.units()[static_cast<std::size_t>(h.channel_index(o.estimate))];
      const std::string iu = h.units()[static_cast<std::size_t>(h.channel_index(o.input))];
      if (!unit.empty() && (u != unit || iu != input_unit))
        throw DataError("the estimate is in " + u + " from " + iu + ", the first pair's in " +
                        unit + " from " + input_unit);
      unit = u, input_unit = iu;
    });
    files.push_back(pair);
  }
  SdModel m = fit_sd_model(windows, features, o.window);
  m.unit = unit;
  m.input_unit = input_unit;
  m.method = o.estimate + " from " + o.input + " against " + o.reference;
  m.fitted_on = files;
  return m;
}

}  // namespace rtw::trust
