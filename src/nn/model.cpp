// The .rtwm model: the two networks, their normalisation, reading and writing (rtw/nn/model.hpp).
#include "rtw/nn/model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/keyvalues.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::nn {

namespace {

constexpr std::size_t kMaxModelHeader = 64 * 1024;
constexpr std::size_t kMaxModelBytes = std::size_t(1) << 31;

// FNV-1a, 64 bit: detects damaged weights.
std::uint64_t fnv1a(const char* p, std::size_t n, std::uint64_t h = 0xcbf29ce484222325ull) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(p[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

void put_f32(std::string& out, float v) {
  std::uint32_t u = std::bit_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((u >> (8 * i)) & 0xff));
}

float get_f32(const char* p) {
  std::uint32_t u = 0;
  for (int i = 0; i < 4; ++i) u |= std::uint32_t(static_cast<unsigned char>(p[i])) << (8 * i);
  return std::bit_cast<float>(u);
}

// The parameter count of a network of `arch` on one input channel, computed from the
// specification alone (nothing allocated), saturating at 2^60 (4 bytes each still fit in 64 bits).
std::uint64_t arch_parameters(const std::vector<LayerSpec>& arch) {
  const unsigned __int128 cap = std::uint64_t{1} << 60;
  unsigned __int128 n = 0, in = 1;
  for (const auto& l : arch) {
    const unsigned __int128 out = static_cast<unsigned>(std::max(l.channels, 0));
    n += out * (in * static_cast<unsigned>(std::max(l.kernel, 0)) + 1);
    if (n > cap) return static_cast<std::uint64_t>(cap);
    in = out;
  }
  return static_cast<std::uint64_t>(n);
}

std::string format_linear(const Network<float>& n) {
  if (!n.has_linear()) return "none";
  return std::to_string(n.linear().taps()) + ":" + std::to_string(n.linear().lead);
}

// The vehicle line: the quarter car's five LTI parameters, SI units.
constexpr const char* kVehicleKeys[] = {"m_s", "m_us", "k_s", "c", "k_us"};
double* vehicle_field(qcar::QuarterCarParams& p, int i) {
  double* f[] = {&p.m_s, &p.m_us, &p.k_s, &p.c, &p.k_us};
  return f[i];
}

std::string format_vehicle(qcar::QuarterCarParams p) {
  std::string s;
  for (int i = 0; i < 5; ++i)
    s += (i ? " " : "") + std::string(kVehicleKeys[i]) + "=" + format_number(*vehicle_field(p, i));
  return s;
}

// The five `key=value` words of format_vehicle, in its order, each finite and positive.
bool parse_vehicle(std::string_view text, qcar::QuarterCarParams& p) {
  p = {};
  for (int i = 0; i < 5; ++i) {
    const std::string key = std::string(kVehicleKeys[i]) + "=";
    if (!text.starts_with(key)) return false;
    text.remove_prefix(key.size());
    const auto space = std::min(text.find(' '), text.size());
    const auto v = parse_number(text.substr(0, space));
    if (!v || !std::isfinite(*v) || !(*v > 0)) return false;
    *vehicle_field(p, i) = *v;
    text.remove_prefix(space);
    if (i < 4 && !text.starts_with(' ')) return false;
    if (i < 4) text.remove_prefix(1);
  }
  return text.empty();
}

// Each physics term's name (rtw-train --physics) and its header value: on/off as before the
// quarter car, so that such a model stays readable by older readers.
struct PhysicsNames {
  Physics physics;
  const char* name;
  const char* key;
};
constexpr PhysicsNames kPhysicsNames[] = {{Physics::none, "none", "off"},
                                          {Physics::second_derivative, "second-derivative", "on"},
                                          {Physics::qcar, "qcar", "qcar"}};
const PhysicsNames& names_of(Physics p) {
  return *std::find_if(std::begin(kPhysicsNames), std::end(kPhysicsNames),
                       [p](const PhysicsNames& n) { return n.physics == p; });
}

}  // namespace

const char* to_string(Physics p) {
  return names_of(p).name;
}

Physics parse_physics(std::string_view text) {
  for (const auto& n : kPhysicsNames)
    if (text == n.name) return n.physics;
  throw std::invalid_argument("'" + std::string(text) +
                              "' is not a physics term (second-derivative, qcar or none)");
}

Model Model::make(const std::vector<LayerSpec>& encoder_arch,
                  const std::vector<LayerSpec>& decoder_arch, Activation act) {
  // Refused before anything is allocated: a model that its file (4 bytes a weight, at most
  // 2 GiB) could not hold.
  const std::uint64_t n = arch_parameters(encoder_arch) + arch_parameters(decoder_arch);
  if (n > kMaxModelBytes / 4)
    throw std::length_error(std::to_string(n) + " parameters, more than the " +
                            std::to_string(kMaxModelBytes / 4) +
                            " a model file holds (its limit is 2 GiB)");
  Model m;
  m.activation = act;
  m.encoder = Network<float>(1, encoder_arch, act);
  m.decoder = Network<float>(1, decoder_arch, act);
  return m;
}

double length_to_metres(const std::string& unit) {
  if (unit == "mm") return 1e-3;
  if (unit == "um" || unit == "µm") return 1e-6;
  if (unit == "cm") return 1e-2;
  return 1;
}

double acceleration_to_si(const std::string& unit) {
  if (unit == "g") return 9.80665;
  if (unit == "mm/s^2") return 1e-3;
  return 1;
}

double Model::physics_scale() const {
  return length_to_metres(target_unit) / acceleration_to_si(input_unit);
}

std::string serialize_model(const Model& m) {
  std::string weights;
  const Eigen::Index n = m.parameter_count();
  std::vector<float> p(static_cast<std::size_t>(n));
  m.encoder.get_parameters(p.data());
  m.decoder.get_parameters(p.data() + m.encoder.parameter_count());
  weights.reserve(p.size() * 4);
  for (float v : p) put_f32(weights, v);

  // Version 1 (the paper's plain networks) is written as before, so such a model stays
  // readable by older readers; linear paths need version 2.
  const bool v2 = m.encoder.has_linear() || m.decoder.has_linear();
  std::string h = "RTWM" + std::to_string(v2 ? kModelVersion : 1) + "\n";
  auto line = [&](const std::string& k, const std::string& v) { h += io::KeyValues::line(k, v); };
  line("format", "f32le");
  line("rate", format_number(m.rate));
  line("activation", to_string(m.activation));
  line("encoder", format_arch(m.encoder.specs()));
  line("decoder", format_arch(m.decoder.specs()));
  if (v2) {
    line("encoder_linear", format_linear(m.encoder));
    line("decoder_linear", format_linear(m.decoder));
  }
  line("input", m.input_name);
  line("input_unit", m.input_unit);
  line("target", m.target_name);
  line("target_unit", m.target_unit);
  line("input_mean", format_number(m.input.mean));
  line("input_std", format_number(m.input.std));
  line("target_mean", format_number(m.target.mean));
  line("target_std", format_number(m.target.std));
  line("lambda", format_number(m.lambda));
  line("beta", format_number(m.beta));
  line("physics", names_of(m.physics).key);
  if (m.physics == Physics::qcar) line("vehicle", format_vehicle(m.vehicle));
  for (const auto& [k, v] : m.info) line(k, v);
  line("parameters", std::to_string(n));
  // The checksum covers the header above it and the weights: damage anywhere is detected.
  line("checksum",
       "fnv1a64:" + hex(fnv1a(weights.data(), weights.size(), fnv1a(h.data(), h.size()))));
  h += "\n";
  return h + weights;
}

Model parse_model(const std::string& bytes, const std::string& source) {
  auto fail = [&](const std::string& what) -> DataError { return DataError(source, what); };
  if (bytes.size() < 5 || bytes.compare(0, 4, "RTWM") != 0)
    throw fail("not an rtw model file (.rtwm): it does not start with RTWM");
  auto eol = bytes.find('\n');
  if (eol == std::string::npos || eol > 16)
    throw fail("not an rtw model file (.rtwm): bad first line");
  const std::string version = bytes.substr(4, eol - 4);
  if (version != "1" && version != std::to_string(kModelVersion))
    throw fail("unsupported model file version '" + version + "' (this rtw reads versions 1 to " +
               std::to_string(kModelVersion) + ")");
  const bool v2 = version != "1";
  auto end = bytes.find("\n\n", eol);
  if (end == std::string::npos || end > kMaxModelHeader)
    throw fail(end == std::string::npos && bytes.size() < kMaxModelHeader
                   ? "truncated model file: the header does not end"
                   : "model header longer than 64 KiB");
  static const char* kKnown[] = {
      "format",         "rate",           "activation",  "encoder",    "decoder",    "input",
      "input_unit",     "target",         "target_unit", "input_mean", "input_std",  "target_mean",
      "target_std",     "lambda",         "beta",        "physics",    "parameters", "checksum",
      "encoder_linear", "decoder_linear", "vehicle"};
  auto known = [](std::string_view k) {
    return std::any_of(std::begin(kKnown), std::end(kKnown), [&](const char* s) { return k == s; });
  };
  io::KeyValueRules rules;
  rules.first_line = 2;                                              // line 1 is the magic
  rules.may_repeat = [&](std::string_view k) { return !known(k); };  // information keys
  io::KeyValues kv;
  try {
    kv = io::KeyValues::parse(std::string_view(bytes).substr(eol + 1, end - eol), rules);
  } catch (const DataError& e) {
    throw fail(std::string("damaged model header: ") + e.what());
  }
  std::vector<std::pair<std::string, std::string>> info;
  for (const auto& e : kv.entries())
    if (!known(e.key)) info.emplace_back(e.key, e.value);
  auto get = [&](const char* k) {
    auto v = kv.get(k);
    if (!v) throw fail(std::string("damaged model header: no '") + k + "' key");
    return *v;
  };
  auto num = [&](const char* k) {
    auto v = parse_number(get(k));
    if (!v || !std::isfinite(*v)) throw fail(std::string("damaged model header: bad '") + k + "'");
    return *v;
  };
  if (get("format") != "f32le") throw fail("unsupported weight format '" + get("format") + "'");
  Model m;
  try {
    auto act = parse_activation(get("activation"));
    const auto enc = parse_arch(get("encoder")), dec = parse_arch(get("decoder"));
    // Version 2's linear paths, TAPS:LEAD or none (their taps are read with the weights).
    struct Linear {
      Eigen::Index taps = 0;
      int lead = 0;
    };
    auto linear = [&](const char* k) {
      if (!v2) return Linear{};
      const std::string v = get(k);
      if (v == "none") return Linear{};
      const auto colon = v.find(':');
      const auto taps = parse_number(v.substr(0, colon == std::string::npos ? 0 : colon));
      const auto lead = parse_number(colon == std::string::npos ? "" : v.substr(colon + 1));
      if (!taps || !lead || *taps < 1 || *taps > 1e7 || *lead < 0 || *lead >= *taps ||
          *taps != std::floor(*taps) || *lead != std::floor(*lead))
        throw fail(std::string("damaged model header: bad '") + k + "' (TAPS:LEAD or none)");
      return Linear{static_cast<Eigen::Index>(*taps), static_cast<int>(*lead)};
    };
    const Linear el = linear("encoder_linear"), dl = linear("decoder_linear");
    // The architecture is checked against the file before any layer is allocated: a damaged
    // or hostile header must not cost more memory than the file itself.
    // A linear path holds its taps and a bias.
    auto path = [](const Linear& l) { return static_cast<std::uint64_t>(l.taps ? l.taps + 1 : 0); };
    const std::uint64_t n = arch_parameters(enc) + arch_parameters(dec) + path(el) + path(dl);
    if (get("parameters") != std::to_string(n))
      throw fail("damaged model header: parameters: " + get("parameters") +
                 " but the architecture has " + std::to_string(n));
    const std::size_t have = bytes.size() - (end + 2);
    if (have < 4 * n)
      throw fail("truncated model file: " + std::to_string(have) + " weight bytes of " +
                 std::to_string(4 * n));
    m = Model::make(enc, dec, act);
    auto set = [&](const Linear& l, Network<float>& net, const char* k) {
      if (l.taps == 0) return;
      if (net.in_channels() != 1)
        throw fail(std::string("damaged model header: bad '") + k + "' (TAPS:LEAD or none)");
      LinearPath<float> p;
      p.g = Vec<float>::Zero(l.taps);
      p.lead = l.lead;
      net.set_linear(std::move(p));
    };
    set(el, m.encoder, "encoder_linear");
    set(dl, m.decoder, "decoder_linear");
  } catch (const std::invalid_argument& e) {
    throw fail(std::string("damaged model header: ") + e.what());
  }
  m.rate = num("rate");
  m.input_name = get("input");
  m.input_unit = get("input_unit");
  m.target_name = get("target");
  m.target_unit = get("target_unit");
  m.input = {num("input_mean"), num("input_std")};
  m.target = {num("target_mean"), num("target_std")};
  m.lambda = num("lambda");
  m.beta = num("beta");
  if (!(m.rate > 0) || !(m.input.std > 0) || !(m.target.std > 0))
    throw fail("damaged model header: rate and standard deviations must be positive");
  const std::string physics = get("physics");
  const auto named = std::find_if(std::begin(kPhysicsNames), std::end(kPhysicsNames),
                                  [&](const PhysicsNames& n) { return physics == n.key; });
  if (named == std::end(kPhysicsNames))
    throw fail("damaged model header: bad 'physics' (on, off or qcar)");
  m.physics = named->physics;
  if ((m.physics == Physics::qcar) != kv.get("vehicle").has_value())
    throw fail("damaged model header: 'vehicle' goes with 'physics: qcar', and only with it");
  if (m.physics == Physics::qcar && !parse_vehicle(get("vehicle"), m.vehicle))
    throw fail(
        "damaged model header: bad 'vehicle' (m_s=.. m_us=.. k_s=.. c=.. k_us=.., positive)");
  m.info = std::move(info);
  const auto n = static_cast<std::size_t>(m.parameter_count());
  if (get("parameters") != std::to_string(n))
    throw fail("damaged model header: parameters: " + get("parameters") +
               " but the architecture has " + std::to_string(n));
  const std::size_t begin = end + 2, have = bytes.size() - begin;
  if (have < 4 * n)
    throw fail("truncated model file: " + std::to_string(have) + " weight bytes of " +
               std::to_string(4 * n));
  if (have > 4 * n)
    throw fail("damaged model file: " + std::to_string(have - 4 * n) + " bytes after the weights");
  if (kv.entries().back().key != "checksum")
    throw fail("damaged model header: 'checksum' is not the last line");
  // The checksum covers the bytes before its line.
  const std::size_t checksum_line =
      begin - 1 - io::KeyValues::line("checksum", get("checksum")).size();
  const std::uint64_t sum = fnv1a(bytes.data() + begin, 4 * n, fnv1a(bytes.data(), checksum_line));
  if (get("checksum") != "fnv1a64:" + hex(sum))
    throw fail("damaged model file: the header or the weights do not match their checksum");
  std::vector<float> p(n);
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = get_f32(bytes.data() + begin + 4 * i);
    if (!std::isfinite(p[i]))
      throw fail("damaged model file: non-finite weight " + std::to_string(i));
  }
  m.encoder.set_parameters(p.data());
  m.decoder.set_parameters(p.data() + m.encoder.parameter_count());
  // rtw-cnn computes in float: a linear path of a gain (sum of |taps|) above sqrt(FLT_MAX)
  // overflows on normalised inputs of ordinary size, and the output's overflow would then be
  // blamed on the input stream.
  const double max_gain = std::sqrt(double(std::numeric_limits<float>::max()));
  for (const auto& [net, name] : {std::pair{&m.encoder, "encoder"}, {&m.decoder, "decoder"}}) {
    if (!net->has_linear()) continue;
    const double gain = net->linear().g.cast<double>().cwiseAbs().sum();
    if (!(gain <= max_gain)) {
      char what[160];
      std::snprintf(what, sizeof what,
                    "the %s's linear path has a gain (sum of |taps|) of %.3g, above %.3g: its "
                    "output would overflow",
                    name, gain, max_gain);
      throw fail(what);
    }
  }
  return m;
}

Model load_model(const std::string& path) {
  Input in(path);
  std::string bytes;
  char buf[65536];
  while (std::size_t got = in.read(buf, sizeof buf)) {
    bytes.append(buf, got);
    if (bytes.size() > kMaxModelBytes) throw DataError(in.name(), "model file larger than 2 GiB");
  }
  return parse_model(bytes, in.name());
}

void save_model(const Model& model, const std::string& path) {
  Output out(path);
  out.write(serialize_model(model));
  out.commit();
}

}  // namespace rtw::nn
