// The networks' descriptions: activations and layer lists as text (rtw/nn/network.hpp).
#include <sstream>
#include <stdexcept>
#include <string>

#include "rtw/nn/network.hpp"

namespace rtw::nn {

Activation parse_activation(const std::string& name) {
  if (name == "tanh") return Activation::tanh;
  if (name == "relu") return Activation::relu;
  if (name == "elu") return Activation::elu;
  if (name == "gelu") return Activation::gelu;
  if (name == "linear") return Activation::linear;
  throw std::invalid_argument("unknown activation '" + name + "' (tanh, relu, elu, gelu)");
}

std::string to_string(Activation a) {
  switch (a) {
    case Activation::tanh:
      return "tanh";
    case Activation::relu:
      return "relu";
    case Activation::elu:
      return "elu";
    case Activation::gelu:
      return "gelu";
    case Activation::linear:
      break;
  }
  return "linear";
}

std::vector<LayerSpec> parse_arch(const std::string& text) {
  std::vector<LayerSpec> specs;
  std::stringstream ss(text);
  std::string item;
  auto number = [&](const std::string& s) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() || v < 1 || v > 4096)
      throw std::invalid_argument("'" + item + "' is not CHANNELS:KERNEL:DILATION");
    return v;
  };
  while (std::getline(ss, item, ',')) {
    auto a = item.find(':'), b = item.rfind(':');
    if (a == std::string::npos || a == b)
      throw std::invalid_argument("'" + item + "' is not CHANNELS:KERNEL:DILATION");
    LayerSpec s{number(item.substr(0, a)), number(item.substr(a + 1, b - a - 1)),
                number(item.substr(b + 1))};
    if (s.kernel % 2 == 0)
      throw std::invalid_argument("kernel sizes must be odd ('same' padding is symmetric), not " +
                                  std::to_string(s.kernel));
    specs.push_back(s);
  }
  if (specs.empty()) throw std::invalid_argument("an architecture needs at least one layer");
  if (specs.size() > 64) throw std::invalid_argument("more than 64 layers");
  if (specs.back().channels != 1)
    throw std::invalid_argument("the last layer must have 1 channel (the output)");
  return specs;
}

std::string format_arch(const std::vector<LayerSpec>& specs) {
  std::string s;
  for (const auto& l : specs) {
    if (!s.empty()) s += ',';
    s += std::to_string(l.channels) + ":" + std::to_string(l.kernel) + ":" +
         std::to_string(l.dilation);
  }
  return s;
}

}  // namespace rtw::nn
