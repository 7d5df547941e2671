// The trained encoder-decoder and its .rtwm file (see rtwm(5)): a text header in the style of
// the RTW stream, then the little-endian f32 weights. load_model is the one loader.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rtw/nn/network.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::nn {

// Version 2 adds the linear paths (encoder_linear, decoder_linear); version 1 files load.
inline constexpr int kModelVersion = 2;
inline constexpr const char* kDefaultArch = "16:9:1,16:9:2,16:9:4,16:9:8,16:9:16,1:9:1";

// The physics term of the loss (rtw-train --physics, docs/nn.md): the ABA as the profile's
// second time derivative (eq. 9: the wheel follows the rail, the vehicle is a rigid mass), as
// the quarter car's response to the profile (the fitted vehicle), or no physics term.
enum class Physics { none, second_derivative, qcar };
// "none", "second-derivative", "qcar"; parse_physics throws std::invalid_argument otherwise.
const char* to_string(Physics p);
Physics parse_physics(std::string_view text);

struct Normalisation {
  double mean = 0, std = 1;
};

struct Model {
  double rate = 2667;
  Activation activation = Activation::tanh;
  std::string input_name = "aba", input_unit = "m/s^2";    // the ABA channel it was trained on
  std::string target_name = "profile", target_unit = "m";  // the profile channel
  Normalisation input, target;
  // lambda 0.01: chosen on the study's validation journeys (docs/study.md).
  double lambda = 0.01, beta = 0.5;
  // none: what the data-efficiency study shows best without a fitted vehicle (docs/nn.md).
  Physics physics = Physics::none;
  // Physics::qcar: the quarter car of the loss and of the physics ABA (its LTI parameters).
  qcar::QuarterCarParams vehicle;
  // Further `key: value` lines (training summary, command line), kept in order.
  std::vector<std::pair<std::string, std::string>> info;
  Network<float> encoder, decoder;

  // Networks with zero weights for the given architectures.
  static Model make(const std::vector<LayerSpec>& encoder_arch,
                    const std::vector<LayerSpec>& decoder_arch, Activation act);
  Eigen::Index parameter_count() const {
    return encoder.parameter_count() + decoder.parameter_count();
  }
  // a_ph in ABA units = physics_scale() * rate^2 * (second difference of the profile in its
  // units): the profile's unit converted to metres over the ABA's unit in m/s^2.
  double physics_scale() const;
};

// Metres per unit of a profile (m, mm, um), m/s^2 per unit of an ABA (m/s^2, g); 1 for units
// it does not know (taken as SI).
double length_to_metres(const std::string& unit);
double acceleration_to_si(const std::string& unit);

// Throws DataError(path, ...) for a foreign, damaged, truncated or unsupported file.
Model load_model(const std::string& path);
// Written through rtw::Output: a temporary file renamed into place.
void save_model(const Model& model, const std::string& path);
// The bytes of a model file (header + weights).
std::string serialize_model(const Model& model);
Model parse_model(const std::string& bytes, const std::string& source);

}  // namespace rtw::nn
