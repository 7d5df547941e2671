// Trust in an estimate, sample by sample, so that an estimate can be used where no trolley has
// been: every estimator appends, beside each channel NAME it derives, NAME_valid (1 where the
// estimate can be used, 0 where not) and NAME_sd (the predicted standard deviation of its error, in
// NAME's unit). One decorator, with_trust(), adds both to any estimator's stage, so that the rules
// are written once:
// - valid: output sample j depends on the input samples j - before .. j + after (the method's
//   Extent); it is valid when every one of them exists (the record's ends) and is sound: finite,
//   below the clipping level, at or above the minimum speed where a `speed` channel exists, and
//   valid by the input channel's own companion where it has one;
// - the flawed input samples are faded to zero before the estimator sees them (kGateTaper), so
//   that what it makes of them does not leak into the valid estimate around them;
// - sd: sqrt(floor + sum_k gain_k * P_k(j)), P_k a feature's local power (an SdModel, fitted by
//   rtw-calibrate on journeys with a reference, or the method's own, or none: NaN).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtw/stage/stage.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::trust {

// The input samples an output sample depends on: output j uses inputs j - before .. j + after.
struct Extent {
  Eigen::Index before = 0, after = 0;
};

// The part of the tail energy left out by extent(): the samples beyond it carry at most this
// fraction of an impulse response's energy (1 %: an end effect of at most 10 % of the estimate's
// RMS for a white input).
inline constexpr double kTailEnergy = 0.01;

// s: the raised-cosine fade with which with_trust zeroes an estimator's flawed input samples
// next to sound ones (the input is delayed by as much).
inline constexpr double kGateTaper = 0.25;

// The extent of an impulse response h whose lag-0 sample is h[centre] (h[centre + k] is the
// response at lag k: output j gets x[j - k] h[centre + k]): the shortest span
// that leaves at most `tail` of the energy outside (of equally short spans the first); its lags
// that reach back give `before`, those ahead `after` (0 where the span lies on the other side).
Extent energy_extent(const Eigen::Ref<const Eigen::VectorXd>& h, Eigen::Index centre,
                     double tail = kTailEnergy);

// The impulse response of a linear kernel (one channel), measured: an impulse in the middle of
// `length` zeros run through the kernel; returns h with its centre at length / 2.
Eigen::VectorXd impulse_response(stage::Kernel& k, Eigen::Index length);

// What makes an input sample unusable besides the record's ends.
struct ValidityOptions {
  // Hz: the low edge of the input's band (the pre-processing's band-pass, 1-1000 Hz): the
  // method's impulse response is measured through a zero-phase 2nd-order high-pass there, since
  // the response below the band (a double integrator's 1/w^2) acts on no input.
  double band_low = 1.0;
  // m/s; needs a `speed` channel. 1 m/s: below it the band's low edge (1 Hz) maps to a wavelength
  // shorter than 1 m, the long end of the rail irregularities a profile of this band resolves.
  double min_speed = 1.0;
  double clip = 0;  // |input| at or above this is clipped (input unit; 0: no check)
};

// One feature of an SD model: the local power of a source channel in a band.
struct SdFeature {
  enum class Source { input, estimate };
  Source source = Source::input;
  double low = 0, high = 0;  // Hz; 0 0: the whole signal
  double gain = 0;           // error variance per unit of the feature's power
};

// "input" or "estimate", as the SD model file and rtw-calibrate --features write them.
std::string source_name(SdFeature::Source s);
std::optional<SdFeature::Source> parse_source(const std::string& name);

// sd(j)^2 = floor + sum_k gain_k P_k(j), P_k(j) the mean of feature k's band-passed source
// squared over `window` s centred on j (rtw-sd(5)).
struct SdModel {
  double window = 0.5;
  double floor = 0;  // error variance, in the estimate's unit squared
  std::vector<SdFeature> features;
  std::string unit, input_unit;  // of the estimate and of the input, as fitted
  std::string method;            // what it was fitted for (free text)
  std::vector<std::string> fitted_on;
  // The SD of a sample whose features are p (one per feature).
  double sd(const Eigen::Ref<const Eigen::VectorXd>& p) const;
};
SdModel read_sd_model(const std::string& path);
void write_sd_model(const std::string& path, const SdModel& m);
std::string print_sd_model(const SdModel& m);

// The options every estimator registers (--min-speed, --clip, --sd-model, --no-trust).
struct TrustOptions {
  ValidityOptions validity;
  std::string sd_model;  // path; empty: the method's own model, if any, else NaN
  bool none = false;     // --no-trust: no companions (the stream as before)
  void register_on(cli::Parser& p);
  void validate() const;
};

// The extent of the impulse response h (centre h.size() / 2) of a linear method over the input's
// band: energy_extent of h through a zero-phase high-pass at band_low (0: h itself).
Extent band_extent(const Eigen::VectorXd& h, double rate, double band_low);

// The extent of a method for an input stream (its rate), and its own SD model (if any). A linear
// method gives its impulse response (centre at size / 2: band_extent finds the extent), any
// other its extent.
struct Method {
  std::function<Eigen::VectorXd(const Header& in)> response;
  std::function<Extent(const Header& in)> extent;
  std::function<std::optional<SdModel>(const Header& in)> own_sd;
};

// The estimator's stage with NAME_valid and NAME_sd appended for each of its derived channels
// (Stage::derived()), after its other outputs.
std::unique_ptr<stage::Stage> with_trust(std::unique_ptr<stage::Stage> estimator, Method method,
                                         const TrustOptions& o);

// The local power of one column in each of a model's features' bands, as a stage::Kernel (one
// output column per band): zero-phase band-pass (4th order Butterworth), squared, mean over a
// centred window (shorter at the record's ends). Output lags input; over a stream, as many
// frames out as in.
class LocalPower : public stage::Kernel {
 public:
  LocalPower(double rate, double window, const std::vector<std::pair<double, double>>& bands);
  ~LocalPower() override;
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override;
  Eigen::MatrixXd finish() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rtw::trust
