// The accelerometer chain's response and its file, rtw-sensor(5) (rtw/dsp/sensor.hpp).
#include "rtw/dsp/sensor.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/io/keyvalues.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

std::complex<double> SensorResponse::at(double f) const {
  // s / (s + w_k) with s = j 2 pi f, w_k = 2 pi f_k: the 2 pi cancels.
  std::complex<double> h = gain;
  const std::complex<double> jf(0, f);
  for (double fk : highpass) h *= jf / (jf + fk);
  return h;
}

namespace {
// A positive finite number, or a DataError naming the line (the source is added by the caller).
double positive(const std::string& text, int line, const std::string& key) {
  const auto v = parse_number(text);
  if (!v || !std::isfinite(*v) || !(*v > 0))
    throw DataError("line " + std::to_string(line) + ": " + key +
                    ": a positive number expected, got '" + text + "'");
  return *v;
}
}  // namespace

SensorResponse parse_sensor(std::string_view text, const std::string& source) {
  return with_source(source, [&] {
    io::KeyValueRules rules;
    rules.separator = ":";
    rules.space = " \t\r";
    rules.hand_written = true;
    const io::KeyValues kv = io::KeyValues::parse(text, rules);
    SensorResponse s;
    for (const io::KeyValue& e : kv.entries()) {
      std::istringstream words(e.value);
      std::vector<std::string> values;
      for (std::string w; words >> w;) values.push_back(w);
      if (e.key == "highpass") {
        if (values.empty())
          throw DataError("line " + std::to_string(e.line) +
                          ": highpass: at least one corner (Hz) expected");
        for (const auto& v : values) s.highpass.push_back(positive(v, e.line, e.key));
      } else if (e.key == "gain") {
        if (values.size() != 1)
          throw DataError("line " + std::to_string(e.line) + ": gain: one number expected, got '" +
                          e.value + "'");
        s.gain = positive(values[0], e.line, e.key);
      } else {
        throw DataError("line " + std::to_string(e.line) + ": unknown key '" + e.key +
                        "' (rtw-sensor(5): highpass, gain)");
      }
    }
    return s;
  });
}

SensorResponse read_sensor(const std::string& path) {
  return parse_sensor(read_small_text(path, "sensor file"), Input::name_of(path));
}

std::string format_sensor(const SensorResponse& s) {
  std::string out = "# rtw-sensor(5): the accelerometer chain's response\n";
  if (!s.highpass.empty()) {
    out += "highpass:";
    for (double f : s.highpass) out += " " + format_number(f);
    out += "\n";
  }
  out += "gain: " + format_number(s.gain) + "\n";
  return out;
}

SensorFilter::SensorFilter(const SensorResponse& s, double rate, int channels, bool inverse)
    : gain_(s.gain), channels_(channels), inverse_(inverse) {
  const double T = 1 / rate;
  for (double f : s.highpass) {
    Section c;
    c.w = 2 * std::numbers::pi * f;
    const double h = c.w * T;
    c.a = std::exp(-h);
    // I0 = int_0^T exp(-w (T - t)) dt, I1 = int_0^T exp(-w (T - t)) t / T dt.
    const double i0 = -std::expm1(-h) / c.w;
    const double i1 = (1 - (-std::expm1(-h)) / h) / c.w;
    c.b0 = i0 - i1;
    c.b1 = i1;
    c.z = c.last = Eigen::VectorXd::Zero(channels);
    sections_.push_back(std::move(c));
  }
}

Eigen::MatrixXd SensorFilter::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  Eigen::MatrixXd y = x;
  if (inverse_) y /= gain_;
  const auto n = y.rows();
  auto section = [&](Section& c) {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int j = 0; j < channels_; ++j) {
        double& z = c.z[j];
        const double in = y(i, j);
        if (!inverse_) {
          if (started_ || i > 0) z = c.a * z + c.b0 * c.last[j] + c.b1 * in;
          c.last[j] = in;
          y(i, j) = in - c.w * z;
        } else {
          if (started_ || i > 0) z += (c.b0 * c.last[j] + c.b1 * in) / (1 - c.b1 * c.w);
          c.last[j] = in;
          y(i, j) = in + c.w * z;
        }
      }
    }
  };
  if (!inverse_) {
    for (auto& c : sections_) section(c);
  } else {
    for (auto it = sections_.rbegin(); it != sections_.rend(); ++it) section(*it);
  }
  if (n > 0) started_ = true;
  if (!inverse_) y *= gain_;
  return y;
}

Eigen::VectorXd SensorFilter::run(const SensorResponse& s, double rate,
                                  const Eigen::Ref<const Eigen::VectorXd>& x, bool inverse) {
  SensorFilter f(s, rate, 1, inverse);
  return f.push(x);
}

}  // namespace rtw::dsp
