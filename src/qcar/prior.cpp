// The profile prior's density in time (rtw/qcar/prior.hpp).
#include "rtw/qcar/prior.hpp"

#include <cmath>
#include <numbers>

#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/keyvalues.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar {

double prior_density(const ProfilePrior& p, double f, double speed) {
  const double w = 2 * std::numbers::pi * f / speed, w2 = w * w;  // rad/m
  const double german = p.a_v * p.w_c * p.w_c / ((w2 + p.w_r * p.w_r) * (w2 + p.w_c * p.w_c));
  const double rough = p.a_r / (w2 + p.w_b * p.w_b);
  double band = 1;
  if (p.band_low > 0) {
    const double r4 = std::pow(f / p.band_low, 4);
    band = r4 / (1 + r4);  // |HP|^2 of the 2nd-order Butterworth; zero-phase squares it
    band *= band;
  }
  return 2 * std::numbers::pi / speed * (german + rough) * band;
}

double prior_variance(const ProfilePrior& p, double speed) {
  // Trapezoids in log W from 1e-6 to 1e6 rad/m, 100 per decade (the integrand is smooth in
  // log W), the roughness term's 1 / W^2 tail beyond added exactly.
  const double lo = std::log(1e-6), hi = std::log(1e6);
  const int n = 1200;
  const double h = (hi - lo) / n;
  double sum = 0;
  for (int i = 0; i <= n; ++i) {
    const double W = std::exp(lo + i * h), f = W * speed / (2 * std::numbers::pi);
    const double g =
        prior_density(p, f, speed) * speed / (2 * std::numbers::pi) * W;  // dW = W dlnW
    sum += (i == 0 || i == n ? 0.5 : 1) * g;
  }
  return sum * h + p.a_r / std::exp(hi);
}

double support_density(const SupportModel& s, double f, double speed) {
  if (!(s.level > 0)) return 0;
  const double w = 2 * std::numbers::pi * f, z = s.damping;
  double sum = 0;
  for (int h = 1; h <= s.harmonics; ++h) {
    const double wh = 2 * std::numbers::pi * h * speed / s.spacing, d = wh * wh - w * w,
                 b = 2 * z * wh * w;
    sum += 2 * (4 * z * wh * s.level * s.level) * w * w / (d * d + b * b);
  }
  return sum;
}

namespace {

double* field(Stochastics& s, const std::string& key) {
  if (key == "a_v") return &s.profile.a_v;
  if (key == "w_c") return &s.profile.w_c;
  if (key == "w_r") return &s.profile.w_r;
  if (key == "a_r") return &s.profile.a_r;
  if (key == "w_b") return &s.profile.w_b;
  if (key == "band_low") return &s.profile.band_low;
  if (key == "support_spacing") return &s.support.spacing;
  if (key == "support_level") return &s.support.level;
  if (key == "support_damping") return &s.support.damping;
  if (key == "noise_density") return &s.noise_density;
  return nullptr;
}

const char* kPriorKeys =
    "a_v w_c w_r a_r w_b band_low support_spacing support_level support_damping "
    "support_harmonics noise_density";

}  // namespace

Stochastics parse_prior(std::string_view text, const std::string& source) {
  io::KeyValueRules rules;
  rules.separator = ":";
  rules.space = " \t\r";
  rules.hand_written = true;
  rules.key_word = "key";
  const io::KeyValues kv = with_source(source, [&] { return io::KeyValues::parse(text, rules); });
  Stochastics s;
  for (const auto& [key, value, line] : kv.entries()) {
    auto fail = [&](const std::string& what) {
      throw DataError(source, "line " + std::to_string(line) + ": " + what);
    };
    if (key == "support_harmonics") {
      const auto h = parse_number(value);
      if (!h || *h != std::floor(*h) || *h < 1 || *h > 8)
        fail("'support_harmonics' must be a whole number 1-8 ('" + value + "')");
      s.support.harmonics = static_cast<int>(*h);
      continue;
    }
    double* f = field(s, key);
    if (!f) fail("unknown key '" + key + "' (known: " + kPriorKeys + ")");
    const auto v = parse_number(value);
    if (!v || !std::isfinite(*v)) fail("'" + key + "': '" + value + "' is not a number");
    const bool may_be_zero =
        key == "a_v" || key == "a_r" || key == "band_low" || key == "support_level";
    if (*v < 0 || (*v == 0 && !may_be_zero))
      fail("'" + key + "' must be " + (may_be_zero ? "at least 0" : "positive") + " (" + value +
           ")");
    *f = *v;
  }
  return s;
}

Stochastics read_prior(const std::string& path) {
  return parse_prior(read_small_text(path, "prior file"), Input::name_of(path));
}

std::string format_prior(const Stochastics& s) {
  Stochastics copy = s;
  std::string out;
  for (const char* k : {"a_v", "w_c", "w_r", "a_r", "w_b", "band_low", "support_spacing",
                        "support_level", "support_damping"})
    out += io::KeyValues::line(k, format_number(*field(copy, k)));
  out += io::KeyValues::line("support_harmonics", std::to_string(s.support.harmonics));
  out += io::KeyValues::line("noise_density", format_number(s.noise_density));
  return out;
}

}  // namespace rtw::qcar
