// rtw-wiener's two commands as library calls with their option structs: fit (training streams
// -> a response file, rtw-wiener(5)) and apply (a stage: the response on a channel of a stream).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "rtw/stage/stage.hpp"
#include "rtw/trust/trust.hpp"
#include "rtw/wiener/wiener.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::wiener {

struct FitOptions {
  std::vector<std::string> train;  // streams holding both channels
  std::string input, target;       // channel names (or indices)
  double segment = 4;              // seconds (or metres in the space domain)
  double overlap = 0.5;            // fraction of a segment
  Regularisation regularisation;
  bool no_shrink = false;
  void register_on(cli::Parser& p);
  void validate() const;  // UsageError
};
// Samples per segment for a stream of `rate`: segment * rate rounded to an even number.
int segment_samples(double segment, double rate);
// Reads every training stream and fits; `history` is recorded in the response.
Response fit_streams(const FitOptions& o, const std::string& history);

struct ApplyOptions {
  std::string response;               // the response file
  std::vector<std::string> channels;  // default: the response's input channel
  stage::OutputChannels output;
  trust::TrustOptions trust;  // NAME_valid, NAME_sd (rtw/trust/trust.hpp)
  void register_on(cli::Parser& p);
  void validate() const;
};
// The SD model of a response's own fit (rtw-wiener apply without --sd-model): in each of the
// input bands of trust::default_features, the ratio of the fit's error power to the input's,
// S_ee / S_xx summed over the band's bins (S_ee = S_yy (1 - (2 w - w^2) g2) for the shrunk
// filter h = w S_xy / S_xx); the error outside the bands and where h is 0 is the floor.
trust::SdModel own_sd_model(const Response& r);
// Whether the response falls with frequency (its mean gain over the lowest tenth of the bins it
// passes above that over the highest tenth): apply sees zeros outside the record, else the odd
// extension.
bool integrating(const Response& r);
// The name of the channel the response derives from `name`: NAME_wiener.
std::string applied_name(const std::string& name);
// Reads the response; the stage checks that the stream's domain, rate and unit match it.
std::unique_ptr<stage::Stage> apply_stage(const ApplyOptions& o);

}  // namespace rtw::wiener
