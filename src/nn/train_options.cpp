// rtw-train's options: their registration, their checks and the model they describe
// (rtw/nn/train.hpp).
#include <algorithm>
#include <cmath>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/nn/train.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::nn {

void TrainerOptions::register_on(cli::Parser& p) {
  TrainOptions& t = training;
  p.files("train", &train, "FILE...", "training streams (several after one flag, or repeated)");
  p.files("val", &val, "FILE...", "validation streams (several after one flag, or repeated)");
  p.files("train-journeys", &train_journeys, "FILE...",
          "the whole pre-processed journeys of the --train files, in their order: the ABA is "
          "read from them, the loss masked to where the target exists");
  p.files("val-journeys", &val_journeys, "FILE...", "the same for the --val files");
  p.option("linear", &t.linear, "wiener|none",
           "linear paths beside the stacks, initialised from the Wiener filter (encoder) and the "
           "second difference (decoder); none: the paper's plain networks");
  p.option("linear-segment", &t.linear_segment, "S",
           "seconds of the encoder's linear path (its Welch segment)");
  p.option("decoder-segment", &t.decoder_segment, "S",
           "seconds of the decoder's linear path (its Welch segment)");
  p.option("linear-lr", &t.linear_lr, "F",
           "the linear paths' steps: lr * F * their largest initial tap");
  p.option("input", &input, "NAME", "ABA channel");
  p.option("target", &target, "NAME", "profile channel");
  p.option("lambda", &lambda, "L", "weight of the ABA terms");
  p.option("beta", &beta, "B",
           "share of the decoder term in the ABA terms, 0..1; 1 removes the physics term, 0 the "
           "decoder term");
  p.option("physics", &physics, "second-derivative|qcar|none",
           "the physics term: the ABA as the profile's second time derivative (eq. 9), as the "
           "quarter car's response to it (--params), or no physics term");
  p.option("params", &vehicle, "FILE",
           "the quarter car of --physics qcar (rtw-qcar fit's params file, the LTI model)");
  p.flag("no-physics", &no_physics, "the same as --physics none");
  p.option(
      "window", 1, "N", "samples per training window",
      [&t](auto v) { t.window = cli::to_int("--window", v[0]); },
      cli::Default::value(static_cast<double>(t.window)));
  p.option("batch", &t.batch, "N", "windows per batch");
  p.option("epochs", &t.epochs, "N", "maximum number of epochs");
  p.option("lr", &t.lr, "R", "Adam learning rate");
  p.option("patience", &t.patience, "P",
           "stop after P epochs without a better validation loss; 0 never");
  p.option(
      "seed", 1, "S", "random seed of weights and windows",
      [&t](auto v) {
        const int s = cli::to_int("--seed", v[0]);
        if (s < 0) throw UsageError("--seed must be >= 0");
        t.seed = static_cast<std::uint64_t>(s);
      },
      cli::Default::value(static_cast<double>(t.seed)));
  p.threads(&t.threads);
  p.option("encoder", &encoder, "ARCH", "encoder layers CHANNELS:KERNEL:DILATION,...");
  p.option("decoder", &decoder, "ARCH", "decoder layers");
  p.option("activation", &activation, "tanh|relu|elu|gelu", "hidden activation");
}

void TrainerOptions::validate() const {
  const TrainOptions& t = training;
  if (train.empty()) throw UsageError("give at least one --train FILE");
  if (val.empty()) throw UsageError("give at least one --val FILE");
  if (!(lambda >= 0)) throw UsageError("--lambda must be >= 0");
  if (!(beta >= 0 && beta <= 1)) throw UsageError("--beta must be from 0 to 1");
  if (!(t.lr > 0)) throw UsageError("--lr must be positive");
  if (t.window < 16) throw UsageError("--window must be at least 16");
  if (t.batch < 1 || t.batch > 1024) throw UsageError("--batch must be 1 to 1024");
  if (t.epochs < 1) throw UsageError("--epochs must be at least 1");
  if (t.patience < 0) throw UsageError("--patience must be >= 0");
  if (t.linear != "wiener" && t.linear != "none")
    throw UsageError("--linear must be wiener or none, not '" + t.linear + "'");
  if (!(t.linear_segment > 0)) throw UsageError("--linear-segment must be positive");
  if (!(t.decoder_segment > 0)) throw UsageError("--decoder-segment must be positive");
  if (!(t.linear_lr >= 0)) throw UsageError("--linear-lr must be >= 0");
  Physics ph;
  try {
    ph = parse_physics(physics);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--physics: ") + e.what());
  }
  if (no_physics && ph != Physics::none && ph != Model{}.physics)
    throw UsageError("--no-physics and --physics " + physics + " contradict each other");
  if (ph == Physics::qcar && vehicle.empty())
    throw UsageError("--physics qcar needs the quarter car: give --params FILE");
  if (ph != Physics::qcar && !vehicle.empty())
    throw UsageError("--params goes with --physics qcar");
  if (!train_journeys.empty() && train_journeys.size() != train.size())
    throw UsageError("--train-journeys needs one journey per --train file");
  if (!val_journeys.empty() && val_journeys.size() != val.size())
    throw UsageError("--val-journeys needs one journey per --val file");
}

Model TrainerOptions::make_model() const {
  auto arch = [](const std::string& option, const std::string& text) {
    try {
      return parse_arch(text);
    } catch (const std::invalid_argument& e) {
      throw UsageError(option + ": " + e.what());
    }
  };
  Activation act;
  try {
    act = parse_activation(activation);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--activation: ") + e.what());
  }
  const auto enc = arch("--encoder", encoder), dec = arch("--decoder", decoder);
  Model model;
  try {
    model = Model::make(enc, dec, act);
  } catch (const std::length_error& e) {
    throw UsageError(std::string("--encoder and --decoder: ") + e.what());
  }
  model.input_name = input;
  model.target_name = target;
  model.lambda = lambda;
  model.beta = beta;
  model.physics = no_physics ? Physics::none : parse_physics(physics);
  if (model.physics == Physics::qcar) {
    model.vehicle = qcar::read_params(vehicle);
    if (!model.vehicle.linear())
      throw DataError(vehicle,
                      "the physics term needs the LTI quarter car: c_h, f_c and k_3 must be 0");
  }
  return model;
}

}  // namespace rtw::nn
