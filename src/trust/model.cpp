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
  if (n == 0) return {};
  const double total = h.squaredNorm();
  if (!(total > 0)) return {};
  // Grow the span one sample at a time on the side whose next sample carries more energy, until
  // what is left outside is at most `tail`.
  Eigen::Index lo = centre, hi = centre;  // output j uses x[j - k], k = index - centre
  double inside = h(centre) * h(centre);
  while (total - inside > tail * total && (lo > 0 || hi < n - 1)) {
    const double left = lo > 0 ? h(lo - 1) * h(lo - 1) : -1;
    const double right = hi < n - 1 ? h(hi + 1) * h(hi + 1) : -1;
    if (right >= left)
      inside += right, ++hi;
    else
      inside += left, --lo;
  }
  // h[centre + k] weighs x[j - k]: positive lags reach back (before), negative ones ahead.
  return {hi - centre, centre - lo};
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

double SdModel::sd(const Eigen::Ref<const Eigen::VectorXd>& p) const {
  double v = floor;
  for (std::size_t k = 0; k < features.size(); ++k)
    v += features[k].gain * p(static_cast<Eigen::Index>(k));
  return std::isnan(v) ? v : std::sqrt(std::max(0.0, v));
}

namespace {
constexpr const char* kMagic = "RTWS1";

std::string source_name(SdFeature::Source s) {
  return s == SdFeature::Source::input ? "input" : "estimate";
}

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
      if (source == "input")
        sf.source = SdFeature::Source::input;
      else if (source == "estimate")
        sf.source = SdFeature::Source::estimate;
      else
        throw DataError("feature '" + f + "': the source is input or estimate");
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
           cli::Default::words("the method's own, if it has one; else NAME_sd is NaN"));
  p.flag("no-trust", &none, "append no NAME_valid and NAME_sd channels");
}

void TrustOptions::validate() const {
  if (!(validity.band_low >= 0)) throw UsageError("--band-low must be 0 or more");
  if (!(validity.min_speed >= 0)) throw UsageError("--min-speed must be 0 or more");
  if (!(validity.clip >= 0)) throw UsageError("--clip must be 0 or more");
  if (none && !sd_model.empty()) throw UsageError("give --sd-model or --no-trust, not both");
}

}  // namespace rtw::trust
