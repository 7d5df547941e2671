// Fitting an SD model (rtw/trust/trust.hpp) on journeys with a reference: rtw-calibrate.
#pragma once

#include <string>
#include <vector>

#include "rtw/trust/trust.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::trust {

// The features rtw-calibrate fits by default: the input's power in six bands (the study's error
// bands, 1-2, 2-5, 5-10, 10-30, 30-100, 100-1000 Hz) and the estimate's in the band 1-2 Hz, where
// a profile's error is largest.
std::vector<SdFeature> default_features();

struct CalibrateOptions {
  std::vector<std::string> pairs;  // ESTIMATE:REFERENCE
  std::string estimate = "profile", input, reference;
  std::string features;  // SOURCE:LOW:HIGH,... ; empty: default_features()
  double window = 0.5;
  std::string output = "-";
  void register_on(cli::Parser& p);
  void validate() const;
};

// The windows of one pair: each window's mean squared error and its features' means.
struct CalibrationWindows {
  std::vector<double> mse;
  std::vector<Eigen::VectorXd> features;
};

// The windows of `window` s of an estimate stream (its channel `estimate`, the input `input`
// it carries, the estimate's NAME_valid where it exists) against a reference stream's channel
// on the span both cover, keeping windows whose every sample is valid and finite.
CalibrationWindows calibration_windows(const Signal& estimate, const Signal& reference,
                                       const CalibrateOptions& o,
                                       const std::vector<SdFeature>& features);

// The floor and gains that maximise the Gaussian likelihood of the windows' errors:
// sum_w log s_w^2 + mse_w / s_w^2, s_w^2 = floor + sum_k gain_k f_wk, floor and gains >= 0
// (NLopt's L-BFGS on their logarithms).
SdModel fit_sd_model(const std::vector<CalibrationWindows>& windows,
                     std::vector<SdFeature> features, double window);

// rtw-calibrate: the whole program, options to model file.
SdModel calibrate(const CalibrateOptions& o);

}  // namespace rtw::trust
