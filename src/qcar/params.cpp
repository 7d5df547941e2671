// The params file: `key: value` lines in SI units, '#' comments.
#include <cmath>

#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/keyvalues.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar {

double QuarterCarParams::hertz_compression() const {
  return c_h > 0 ? std::pow(load() / c_h, 2.0 / 3.0) : 0.0;
}

const std::vector<std::string>& lti_keys() {
  static const std::vector<std::string> keys(param_keys().begin(), param_keys().begin() + 5);
  return keys;
}

const std::vector<std::string>& param_keys() {
  static const std::vector<std::string> keys = {"m_s", "m_us",        "k_s", "c",   "k_us",
                                                "c_h", "static_load", "f_c", "v_c", "k_3"};
  return keys;
}

double& param(QuarterCarParams& p, std::string_view key) {
  if (key == "m_s") return p.m_s;
  if (key == "m_us") return p.m_us;
  if (key == "k_s") return p.k_s;
  if (key == "c") return p.c;
  if (key == "k_us") return p.k_us;
  if (key == "c_h") return p.c_h;
  if (key == "static_load") return p.static_load;
  if (key == "f_c") return p.f_c;
  if (key == "v_c") return p.v_c;
  if (key == "k_3") return p.k_3;
  throw UsageError("unknown parameter '" + std::string(key) +
                   "' (known: m_s m_us k_s c k_us c_h "
                   "static_load f_c v_c k_3)");
}

double param(const QuarterCarParams& p, std::string_view key) {
  return param(const_cast<QuarterCarParams&>(p), key);
}

QuarterCarParams parse_params(std::string_view text, const std::string& source,
                              bool allow_negative) {
  io::KeyValueRules rules;
  rules.separator = ":";
  rules.space = " \t\r";
  rules.hand_written = true;
  rules.key_word = "parameter";
  const io::KeyValues kv = with_source(source, [&] { return io::KeyValues::parse(text, rules); });
  QuarterCarParams p;
  for (const auto& [key, value, line] : kv.entries()) {
    auto fail = [&](const std::string& what) {
      throw DataError(source, "line " + std::to_string(line) + ": " + what);
    };
    bool known = false;
    for (const auto& k : param_keys()) known = known || k == key;
    if (!known)
      fail("unknown parameter '" + key +
           "' (known: m_s m_us k_s c k_us c_h static_load f_c v_c "
           "k_3)");
    auto v = parse_number(value);
    if (!v || !std::isfinite(*v)) fail("parameter '" + key + "': '" + value + "' is not a number");
    bool lti = false;
    for (const auto& k : lti_keys()) lti = lti || k == key;
    if (*v < 0 && !(lti && allow_negative))
      fail("parameter '" + key + "' is negative (" + value + ")");
    if (key == "v_c" && *v == 0) fail("parameter 'v_c' must be positive");
    param(p, key) = *v;
  }
  for (const auto& k : lti_keys())
    if (!kv.find(k)) throw DataError(source, "parameter '" + k + "' missing");
  if (p.m_s == 0 || p.m_us == 0 || p.k_us == 0)
    throw DataError(source, "m_s, m_us and k_us must be nonzero");
  return p;
}

QuarterCarParams read_params(const std::string& path, bool allow_negative) {
  return parse_params(read_small_text(path, "params file"), Input::name_of(path), allow_negative);
}

std::string format_params(const QuarterCarParams& p) {
  QuarterCarParams defaults;
  std::string out;
  for (const auto& k : param_keys()) {
    bool lti = false;
    for (const auto& l : lti_keys()) lti = lti || l == k;
    if (!lti && param(p, k) == param(defaults, k)) continue;
    out += io::KeyValues::line(k, format_number(param(p, k)));
  }
  return out;
}

QuarterCarParams example() {
  return parse_params(example_params(), "example");
}

std::string example_params() {
  return R"(# Quarter car of a shunting locomotive wheel (rtw-qcar params --example). SI units.
# Only four ratios are identifiable from profile and acceleration: rtw-qcar fit holds m_us.
m_s: 4000       # kg, sprung mass: the axle-frame share carried by one wheel's primary suspension
m_us: 750       # kg, unsprung mass: half a wheelset with axle box
k_s: 1.5e6      # N/m, primary suspension stiffness (sprung mode about 3 Hz)
c: 2e4          # N s/m, primary suspension damping (damping ratio about 0.13)
k_us: 1e8       # N/m, contact in series with the track support (wheel-on-track mode about 58 Hz)
# Nonlinear options, off when zero (see rtw-qcar(1)):
c_h: 0          # N/m^1.5, Hertzian contact F = c_h max(0, d0 + u - x_us)^1.5 instead of k_us
static_load: 0  # N, static wheel load for the Hertzian contact; 0 = (m_s + m_us) 9.81
f_c: 0          # N, Coulomb friction in the suspension, F_c = f_c tanh((x_s' - x_us') / v_c)
v_c: 1e-3       # m/s, smoothing velocity of the friction
k_3: 0          # N/m^3, cubic spring F_k = k_3 (x_s - x_us)^3
)";
}

}  // namespace rtw::qcar
