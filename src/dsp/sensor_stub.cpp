// TEMPORARY stand-in for src/dsp/sensor.cpp (another helper writes the real one): only what the
// output-only fit needs, without the format's full checks. Remove when sensor.cpp lands.
#include <sstream>

#include "rtw/dsp/sensor.hpp"
#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

std::complex<double> SensorResponse::at(double f) const {
  std::complex<double> h = gain;
  for (double fk : highpass) h *= std::complex<double>(0, f) / std::complex<double>(fk, f);
  return h;
}

SensorResponse parse_sensor(std::string_view text, const std::string& source) {
  SensorResponse s;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line)) {
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream l(line);
    std::string key;
    if (!(l >> key)) continue;
    double v = 0;
    if (key == "highpass:")
      while (l >> v) s.highpass.push_back(v);
    else if (key == "gain:" && (l >> v))
      s.gain = v;
    else
      throw DataError(source, "unknown line '" + line + "'");
  }
  return s;
}

SensorResponse read_sensor(const std::string& path) {
  Input in(path);
  std::string text(1 << 20, '\0');
  text.resize(in.read(text.data(), text.size()));
  return parse_sensor(text, in.name());
}

}  // namespace rtw::dsp
