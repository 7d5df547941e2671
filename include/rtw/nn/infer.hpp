// Running a trained model over a stream block by block. The networks run over the input
// extended at both ends by odd reflection about the end samples (scipy's filtfilt padtype
// 'odd', as rtw-wiener apply does) by the response extent, and the output is cropped back to the
// record: the convolutions' zero padding and the linear path's step from zero to the first
// sample then never reach the record, which otherwise rings at the ends. Each chunk of output is
// computed from the (extended) input around it with the response extent as overlap, so the
// output equals running the whole extended signal at once while memory stays independent of the
// length: the extension before the start is made from the first frames, the one after the end
// at finish() from the frames held back.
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

// Input samples before and after an output sample that influence it.
struct Extent {
  int before = 0, after = 0;
  bool operator==(const Extent&) const = default;
};
// A network's: its convolution stack's receptive field ('same', symmetric) and its linear path's
// taps (taps - 1 - lead before, lead after), whichever reaches further on each side.
Extent response_extent(const Network<float>& net);
// rtw-cnn's outputs, in input samples (the ABA for encode and both, the profile for decode):
// encode, the profile: the encoder's; decode, aba_decoder: the decoder's; both: the widest of
// its derived channels, the decoder's ABA (encoder's plus decoder's) and the physics ABA
// (encoder's plus one; the profile of --both is response_extent(model)). The output within
// this many samples of a record's end depends on the odd extension there; beyond, on the
// record alone. The trust channels add their trailing window.
Extent response_extent(const Model& model, Mode mode = Mode::encode);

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
  // Model outputs for global frames [begin, end) from the extended input's segment
  // [seg_begin, seg_end) (frame -1 is the first of the extension before the start).
  Mat<double> compute(Eigen::Index begin, Eigen::Index end, Eigen::Index seg_begin,
                      Eigen::Index seg_end) const;
  // The input channel at global frame t of the extended input, -pad_ <= t < total + pad_.
  double input_at(Eigen::Index t) const;

  const Model& model_;
  RunOptions o_;
  Header out_header_;
  // margin_: the response extent of the widest output, the overlap of the chunks and the
  // length of the odd extension at each end (pad_: the same, shortened to the frames - 1 of a
  // stream shorter than that; -1 until the extension before the start is made).
  int in_channel_ = 0, margin_ = 0, in_columns_ = 0;
  Eigen::Index pad_ = -1;
  std::vector<double> before_, after_;  // the extension: before_[k - 1] is frame -k
  std::vector<int> out_columns_;        // where each output goes (stage::place_channels)
  Frames pending_;                      // input frames from buf_start_ on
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
