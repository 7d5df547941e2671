// Running a trained model over a stream block by block. Each chunk of output is computed from
// the input around it with the receptive field as overlap, and the 'same' zero padding applied
// only at the true ends of the stream, so the output equals running the whole signal at once
// while memory stays independent of the length.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rtw/nn/model.hpp"
#include "rtw/stage/stage.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::nn {

enum class Mode {
  encode,  // ABA in, profile out
  decode,  // profile in, aba_decoder out
  both     // ABA in: profile, aba_decoder, aba_physics, trust_decoder, trust_physics out
};

struct RunOptions {
  Mode mode = Mode::encode;
  std::string channel;  // input channel (name or index); empty: the model's training channel
  stage::OutputChannels output;  // the derived channel: profile (encode) or aba_decoder (decode)
  int threads = 1;
  // Output frames computed per step (per thread); 0: 16384, or 4 times the input context when
  // that is more (a long linear path: its context is then a small part of each FFT).
  Eigen::Index chunk = 0;
  double trust_window = 0.5;  // seconds of the trailing RMS window of the trust channels
};

class Runner {
 public:
  // Throws DataError for a rate differing from the model's, the space domain, a missing input
  // channel or an output name that exists already.
  Runner(const Model& model, const Header& input, RunOptions options);
  // The output header (input header with the new channels; no history added).
  const Header& header() const { return out_header_; }
  // Feeds frames; returns the output frames that are ready (maybe none).
  Frames push(const Frames& block);
  // The remaining output frames, at the end of the input.
  Frames finish();

 private:
  Frames emit(Eigen::Index out_end, bool at_end);
  // Model outputs for global frames [begin, end) from input segment [seg_begin, seg_end).
  Mat<double> compute(Eigen::Index begin, Eigen::Index end, Eigen::Index seg_begin,
                      Eigen::Index seg_end, bool at_end) const;

  const Model& model_;
  RunOptions o_;
  Header out_header_;
  int in_channel_ = 0, margin_ = 0, in_columns_ = 0;
  std::vector<int> out_columns_;  // where each output goes (stage::place_channels)
  Frames pending_;                // input frames from buf_start_ on
  Eigen::Index buf_start_ = 0, emitted_ = 0;
  // Trailing RMS state of the trust channels.
  Eigen::Index trust_n_ = 1, trust_count_ = 0;
  std::vector<double> ring_dec_, ring_ph_;
  double sum_dec_ = 0, sum_ph_ = 0;
};

// rtw-cnn as a stage: the Runner made for the input's header.
class CnnStage : public stage::Stage {
 public:
  CnnStage(const Model& model, RunOptions options) : model_(model), options_(std::move(options)) {}
  Header header(const Header& in) override;
  Frames push(const Frames& in) override { return runner_->push(in); }
  Frames finish() override { return runner_->finish(); }

 private:
  const Model& model_;
  RunOptions options_;
  std::optional<Runner> runner_;
};

// rtw-cnn's options.
struct CnnOptions {
  std::string model;
  bool encode = false, decode = false, both = false;
  RunOptions run;
  void register_on(cli::Parser& p);
  RunOptions validated() const;  // UsageError
};

}  // namespace rtw::nn
