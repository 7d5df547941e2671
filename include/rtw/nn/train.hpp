// Training of the physics-informed encoder-decoder (paper section 3.3, equation (9)):
// backpropagation over Eigen, Adam, random windows per batch, validation each epoch, early
// stopping keeping the best model. Deterministic: the gradient of a batch is the sum of the
// per-window gradients in window order, whatever the thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rtw/nn/model.hpp"
#include "rtw/qcar/operator.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::nn {

// Equation (9): L = |u_hat - u|^2 + lambda*beta*|a_d - a|^2 + lambda*(1-beta)*|a_ph - a|^2,
// means over samples, everything in normalised units. The physics model a_ph of the
// de-normalised u_hat, normalised with the ABA statistics:
// - second derivative (the axle follows the rail): the central second difference,
//   a_ph_n = k * (u[t+1] - 2u[t] + u[t-1]) + offset;
// - quarter car (`vehicle` set): a_ph_n = k * H(u)[t] + offset, H the exact discretisation
//   started at rest `warmup` samples before the window (the start forgotten to 1 % of the ABA),
//   its gradient by H's adjoint.
struct LossConfig {
  double decoder_weight = 0.5;  // lambda * beta
  double physics_weight = 0.5;  // lambda * (1 - beta), 0 for Physics::none
  double k = 1, offset = 0;
  std::shared_ptr<const qcar::QuarterCarOperator> vehicle;
  Eigen::Index warmup = 0;
};
LossConfig loss_config(const Model& m);
// The u_hat samples the loss needs beyond the window before it (after it: the decoder's
// receptive half, at least 1): the decoder's, the second difference's or the quarter car's.
Eigen::Index context_before(const Model& m, const LossConfig& cfg);

struct LossTerms {
  double profile = 0, decoder = 0, physics = 0;  // unweighted means
  double total = 0;                              // equation (9)
};

// The loss of one window (a, u normalised) and, when grad_enc/grad_dec are given, its gradient
// added to them (parameter order of each network). The physics term is a mean over the
// interior samples, where the central difference exists (the quarter car's: over the samples
// from `warmup` on).
template <typename S>
LossTerms window_loss(const Network<S>& enc, const Network<S>& dec, const LossConfig& cfg,
                      const Vec<S>& a, const Vec<S>& u, S* grad_enc, S* grad_dec);
// The same with the window's input context and a mask: a_ext holds the ABA of the window with
// `context` samples before and after it (the whole journey around the window, zero beyond its
// ends), u and mask the window's target and where it exists (1) or not (0). The profile term is
// the mean over the window of mask * (u_hat - u)^2: eq. 9 where the target exists.
template <typename S>
LossTerms window_loss(const Network<S>& enc, const Network<S>& dec, const LossConfig& cfg,
                      const Vec<S>& a_ext, Eigen::Index context, const Vec<S>& u,
                      const Vec<S>& mask, S* grad_enc, S* grad_dec);

// One recording: the ABA of the whole journey and the aligned profile where it exists, frames
// [target_begin, target_end) (0 outside), raw units.
struct Recording {
  std::string source;
  std::vector<double> aba, profile;
  Eigen::Index target_begin = 0, target_end = 0;
};

struct TrainingSet {
  double rate = 0;
  std::string input_unit, target_unit;
  std::vector<Recording> recordings;
  Eigen::Index frames() const;
};

// Reads the channels from each file. Throws DataError naming the file for a missing channel,
// a rate differing from the first file's, a time-domain mismatch or non-finite samples.
TrainingSet read_training_set(const std::vector<std::string>& files, const std::string& input,
                              const std::string& target);
// The same with the whole journeys: the ABA from each journey file (the pre-processed
// recording), the target from the matching file (rtw-align's output, a part of the journey whose
// `start:` header key places it), which must hold the same ABA there (DataError otherwise).
TrainingSet read_training_set(const std::vector<std::string>& files,
                              const std::vector<std::string>& journeys, const std::string& input,
                              const std::string& target);

// The linear paths: the encoder's a long FIR initialised from the Wiener filter of
// the training data (rtw-wiener's fit: Welch, Hann segments of `linear_segment` seconds, 50 %
// overlap, shrunk where the coherence is low), the decoder's the physics model's second
// difference followed by the Wiener filter from it to the ABA; the stacks' last layers start at
// zero, so the untrained twin is the linear one and training learns the residual. "none": the
// paper's plain networks.
struct TrainOptions {
  Eigen::Index window = 2048;
  int batch = 16, epochs = 100, patience = 15, threads = 1;
  double lr = 1e-3;
  std::uint64_t seed = 1;
  std::string linear = "wiener";  // wiener | none
  double linear_segment = 4;      // seconds: the encoder path's length
  double decoder_segment = 0.25;  // seconds: the decoder path's length (two taps more)
  // Adam's steps on a path's taps are lr * linear_lr times its largest initial tap, so that
  // fine-tuning is relative to the path's scale (the taps span orders of magnitude).
  double linear_lr = 0.01;
};

// rtw-train's options: the data, the model's architecture and loss, and TrainOptions, each
// default written once (here and in Model, TrainOptions).
struct TrainerOptions {
  std::vector<std::string> train, val;  // files
  // The whole pre-processed journeys, one per train / val file (empty: the files alone).
  std::vector<std::string> train_journeys, val_journeys;
  std::string input = "aba_right", target = "profile_right";
  std::string encoder = kDefaultArch, decoder = kDefaultArch, activation = "tanh";
  double lambda = Model{}.lambda, beta = Model{}.beta;
  std::string physics = to_string(Model{}.physics);
  std::string vehicle;      // --params: the quarter car of --physics qcar
  bool no_physics = false;  // --no-physics, the same as --physics none
  TrainOptions training;
  void register_on(cli::Parser& p);
  void validate() const;  // UsageError
  // An untrained model of the chosen architecture and loss, named for its channels.
  Model make_model() const;
};

struct EpochReport {
  int epoch = 0;
  LossTerms train, val;
  double seconds = 0;
  bool best = false;
};

// Trains `model` (architecture, lambda, beta and physics set; statistics are computed here from
// the training set) and leaves the best weights by validation loss in it. Throws DataError when
// a recording is shorter than one window or the loss stops being finite.
void train(Model& model, const TrainingSet& train_set, const TrainingSet& val_set,
           const TrainOptions& options, const std::function<void(const EpochReport&)>& on_epoch);

// The validation loss of a model on a set (windows tiling each recording).
LossTerms evaluate(const Model& model, const TrainingSet& set, Eigen::Index window, int threads);

// Weights drawn like PyTorch's Conv1d default: U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
void initialise(Network<float>& net, std::uint64_t& rng_state);

}  // namespace rtw::nn
