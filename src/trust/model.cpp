// SD models, their file (rtw-sd(5)), the trust options and the extent of a response
// (rtw/trust/trust.hpp).
#include <cmath>
#include <fstream>
#include <sstream>

#include "rtw/cli/cli.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/keyvalues.hpp"
#include "rtw/trust/trust.hpp"

namespace rtw::trust {

Extent energy_extent(const Eigen::Ref<const Eigen::VectorXd>& h, Eigen::Index centre, double tail) {
  const Eigen::Index n = h.size();
  Eigen::VectorXd cum(n + 1);  // cum[i]: the energy of h[0, i)
  cum(0) = 0;
  for (Eigen::Index i = 0; i < n; ++i) cum(i + 1) = cum(i) + h(i) * h(i);
  const double total = cum(n);
  if (n == 0 || !(total > 0)) return {};
  const double keep = (1 - tail) * total;
  // The shortest span [lo, hi] holding at least `keep` (two pointers over the cumulative sum;
  // of equally short ones the first), read as lags about the centre.
  Eigen::Index best_lo = 0, best_hi = n - 1;
  for (Eigen::Index lo = 0, hi = 0; lo < n; ++lo) {
    if (hi < lo) hi = lo;
    while (hi < n - 1 && cum(hi + 1) - cum(lo) < keep) ++hi;
    if (cum(hi + 1) - cum(lo) < keep) break;
    if (hi - lo < best_hi - best_lo) best_lo = lo, best_hi = hi;
  }
  // h[centre + k] weighs x[j - k]: positive lags reach back (before), negative ones ahead.
  return {std::max<Eigen::Index>(0, best_hi - centre), std::max<Eigen::Index>(0, centre - best_lo)};
}

Eigen::VectorXd impulse_response(stage::Kernel& k, Eigen::Index length) {
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(length, 1);
  x(length / 2, 0) = 1;
  Eigen::MatrixXd y = stage::run_kernel(k, x);
  return y.col(0);
}

Extent band_extent(const Eigen::VectorXd& h, double rate, double band_low) {
  if (!(band_low > 0) || !(band_low < rate / 2) || h.size() < 64)
    return energy_extent(h, h.size() / 2);
  const dsp::Sos hp = dsp::design_butterworth(2, dsp::BandType::highpass, {band_low}, rate);
  return energy_extent(dsp::filtfilt(hp, h), h.size() / 2);
}

std::string source_name(SdFeature::Source s) {
  return s == SdFeature::Source::input ? "input" : "estimate";
}

std::optional<SdFeature::Source> parse_source(const std::string& name) {
  if (name == "input") return SdFeature::Source::input;
  if (name == "estimate") return SdFeature::Source::estimate;
  return std::nullopt;
}

double SdModel::sd(const Eigen::Ref<const Eigen::VectorXd>& p) const {
  double v = floor;
  for (std::size_t k = 0; k < features.size(); ++k)
    v += features[k].gain * p(static_cast<Eigen::Index>(k));
  return std::isnan(v) ? v : std::sqrt(std::max(0.0, v));
}

namespace {
constexpr const char* kMagic = "RTWS1";

double number(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    throw DataError(what + ": a finite number expected, got '" + text + "'");
  return v;
}
}  // namespace

std::string print_sd_model(const SdModel& m) {
  io::KeyValues kv;
  kv.add("kind", "sd");
  kv.add("unit", m.unit);
  kv.add("input_unit", m.input_unit);
  kv.add("method", m.method);
  kv.add("window", format_number(m.window));
  kv.add("floor", format_number(m.floor));
  for (const auto& f : m.features)
    kv.add("feature", source_name(f.source) + " " + format_number(f.low) + " " +
                          format_number(f.high) + " " + format_number(f.gain));
  for (const auto& f : m.fitted_on) kv.add("fitted_on", f);
  return std::string(kMagic) + "\n" + kv.print();
}

void write_sd_model(const std::string& path, const SdModel& m) {
  Output out(path);
  out.write(print_sd_model(m));
  out.commit();
}

SdModel read_sd_model(const std::string& path) {
  return with_source(path, [&] {
    std::ifstream in(path);
    if (!in) throw DataError("cannot open the SD model");
    std::stringstream text;
    text << in.rdbuf();
    std::string all = text.str();
    if (all.rfind(std::string(kMagic) + "\n", 0) != 0)
      throw DataError("not an SD model (rtw-sd(5): the first line is " + std::string(kMagic) + ")");
    io::KeyValueRules rules;
    rules.first_line = 2;
    rules.may_repeat = [](std::string_view k) { return k == "feature" || k == "fitted_on"; };
    const io::KeyValues kv = io::KeyValues::parse(std::string_view(all).substr(6), rules);
    auto need = [&](const char* key) {
      auto v = kv.get(key);
      if (!v) throw DataError(std::string("key '") + key + "' missing");
      return *v;
    };
    if (need("kind") != "sd") throw DataError("kind is not 'sd'");
    SdModel m;
    m.unit = need("unit");
    m.input_unit = need("input_unit");
    m.method = kv.get("method").value_or("");
    m.window = number(need("window"), "window");
    m.floor = number(need("floor"), "floor");
    if (!(m.window > 0)) throw DataError("window must be positive");
    if (m.floor < 0) throw DataError("floor must not be negative");
    for (const auto& f : kv.all("feature")) {
      std::istringstream row(f);
      std::string source, low, high, gain, extra;
      if (!(row >> source >> low >> high >> gain) || (row >> extra))
        throw DataError("feature '" + f + "': SOURCE LOW HIGH GAIN expected");
      SdFeature sf;
      const auto from = parse_source(source);
      if (!from) throw DataError("feature '" + f + "': the source is input or estimate");
      sf.source = *from;
      sf.low = number(low, "feature low edge");
      sf.high = number(high, "feature high edge");
      sf.gain = number(gain, "feature gain");
      if (sf.low < 0 || sf.high < 0 || (sf.high > 0 && sf.high <= sf.low) || sf.gain < 0)
        throw DataError("feature '" + f + "': 0 <= LOW < HIGH (or HIGH 0) and GAIN >= 0");
      m.features.push_back(sf);
    }
    m.fitted_on = kv.all("fitted_on");
    return m;
  });
}

void TrustOptions::register_on(cli::Parser& p) {
  p.option("band-low", &validity.band_low, "F",
           "the low edge of the input's band (Hz): the method's response over the band sets the "
           "invalid margins (0: the whole response)");
  p.option("min-speed", &validity.min_speed, "V",
           "estimates where the speed channel is below V m/s are marked invalid (0: no check)");
  p.option("clip", &validity.clip, "A",
           "input samples with |value| >= A (the sensor's range) are clipped: the estimate "
           "around them is marked invalid (0: no check)");
  p.option("sd-model", &sd_model, "F",
           "the SD model (rtw-sd(5), made by rtw-calibrate) for the NAME_sd channel",
           cli::Default::words("the method's own, if it has one; else no NAME_sd"));
  p.flag("no-trust", &none, "append no NAME_valid and NAME_sd channels");
}

void TrustOptions::validate() const {
  if (!(validity.band_low >= 0)) throw UsageError("--band-low must be 0 or more");
  if (!(validity.min_speed >= 0)) throw UsageError("--min-speed must be 0 or more");
  if (!(validity.clip >= 0)) throw UsageError("--clip must be 0 or more");
  if (none && !sd_model.empty()) throw UsageError("give --sd-model or --no-trust, not both");
}

}  // namespace rtw::trust
