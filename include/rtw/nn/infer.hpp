// Running a trained model over a stream block by block. Each chunk of output is computed from
// the input around it with the receptive field as overlap, so the output equals running the
// whole signal at once while memory stays independent of the length. At the record's ends:
// - the encoder ('same' zero padding, as it was trained): the ABA is not extended. An odd
//   extension of the ABA made the profile's ends worse (journey 03: the last 1 s's largest error
//   2.5 -> 5.9 mm, docs/nn.md): the encoder's linear path (a Wiener filter, a double integrator
//   over the band) carries the extension's reflected slope into the profile;
// - the decoder runs over its input (the profile) extended by odd reflection about its end
//   samples (scipy's filtfilt padtype 'odd', as rtw-wiener apply does), by its receptive half,
//   and is cropped back to the record: the step from zero to the profile's end value, which a
//   second difference turns into a spike of 10^3 m/s^2, then never reaches the record. --both's
//   decoder runs over the encoder's output extended the same way, so that its aba_decoder is
//   --decode applied to --encode's profile.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtw/nn/model.hpp"
#include "rtw/qcar/operator.hpp"
#include "rtw/stage/stage.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/trust/trust.hpp"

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
// this many samples of a record's end depends on the record's end treatment (zero padding, the
// decoder's odd extension); beyond, on the record alone. The trust channels add their trailing
// window. The chunks' overlap.
Extent response_extent(const Model& model, Mode mode = Mode::encode);

// The extent of rtw-cnn's derived channel (the profile for encode and both, the encoder's;
// aba_decoder for decode, the decoder's) for its trust companions (trust::with_trust): each side
// the larger of the convolution stack's receptive half and the linear path's band extent
// (trust::band_extent of its taps as an impulse response, over the band above band_low Hz). Not
// the full reach of response_extent: a 4 s linear path reaches 2 s each side, but almost all of
// its energy over the band lies within a fraction of that.
trust::Extent trust_extent(const Model& model, Mode mode, double rate, double band_low);
// The linear path's taps as an impulse response h, its lag 0 at h.size() / 2 (h[centre + k]
// weighs the input k samples before the output: trust::energy_extent's convention).
Eigen::VectorXd linear_response(const LinearPath<float>& path);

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
  // The input column and the output column of the derived channel (profile or aba_decoder).
  stage::Stage::Derived derived() const { return {in_channel_, out_columns_[0]}; }
  // Feeds frames; returns the output frames that are ready (maybe none).
  Frames push(const Frames& block);
  // The remaining output frames, at the end of the input.
  Frames finish();

 private:
  Frames emit(Eigen::Index out_end, bool at_end);
  // Model outputs for global frames [begin, end) from the (for --decode, extended) input's segment
  // [seg_begin, seg_end) (frame -1 is the first of the decoder's extension before the start);
  // seg_at_end: the segment ends at the record's (the extended record's, for --decode) end.
  Mat<double> compute(Eigen::Index begin, Eigen::Index end, Eigen::Index seg_begin,
                      Eigen::Index seg_end, bool seg_at_end) const;
  // The input channel at global frame t of the extended input, -pad_ <= t < total + pad_.
  double input_at(Eigen::Index t) const;

  const Model& model_;
  RunOptions o_;
  Header out_header_;
  // margin_: the response extent of the widest output, the overlap of the chunks; for --decode
  // the length of the odd extension at each end too (pad_: the same, shortened to the frames - 1
  // of a stream shorter than that, 0 for the ABA modes; -1 until it is made).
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
  // A quarter-car model's physics ABA: the recursion run over the profile in order, from rest
  // on the first sample (the operator shared, so that the stream's view of it stays valid).
  std::shared_ptr<const qcar::QuarterCarOperator> vehicle_;
  std::optional<qcar::QuarterCarOperator::Stream> vehicle_stream_;
};

// rtw-cnn as a stage: the Runner made for the input's header.
class CnnStage : public stage::Stage {
 public:
  CnnStage(const Model& model, RunOptions options) : model_(model), options_(std::move(options)) {}
  Header header(const Header& in) override;
  Frames push(const Frames& in) override { return runner_->push(in); }
  Frames finish() override { return runner_->finish(); }
  // The profile from the ABA column (encode, both) or aba_decoder from the profile (decode).
  std::vector<Derived> derived() const override { return {runner_->derived()}; }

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
  trust::TrustOptions trust;  // the derived channel's NAME_valid, NAME_sd (rtw/trust/trust.hpp)
  void register_on(cli::Parser& p);
  RunOptions validated() const;  // UsageError
};

// rtw-cnn's stage: CnnStage with the trust companions of its derived channel (trust_extent; no
// SD model of its own: --sd-model, made by rtw-calibrate).
std::unique_ptr<stage::Stage> cnn_stage(const Model& model, const RunOptions& run,
                                        const trust::TrustOptions& trust);

}  // namespace rtw::nn
