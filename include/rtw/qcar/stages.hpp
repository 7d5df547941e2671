// rtw-qcar's options and its commands as stages: simulate (profile in, ABA appended) and invert
// (ABA in, profile appended) run through the stage driver; fit reads a stream that holds both.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtw/qcar/identify.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/qcar/smoother.hpp"
#include "rtw/stage/stage.hpp"
#include "rtw/trust/trust.hpp"

namespace rtw::cli {
class Parser;
}

namespace rtw::qcar {

// rtw-qcar's commands.
enum class Command { params, simulate, invert, fit, smooth };

// Every option of rtw-qcar, each default taken from the library's option structs.
// The global search of fit --objective profile, whose every evaluation runs the smoother.
struct SmootherSearch {
  int evals;
  Eigen::Index samples;
};
inline constexpr SmootherSearch kSmootherSearch{200, 10000};

struct QcarOptions {
  std::string params, channel, method = "cvode", multistep = "adams", solver = "none",
                               interpolant = "cubic";
  bool example = false, states = false, allow_negative = false, quiet = false, strict = false;
  int threads = 0;  // invert: the drift suppression's blocks (--threads)
  IntegratorOptions integrator;
  std::optional<double> rtol, atol;  // --rtol, --atol; none: the command's default
  InvertOptions invert;
  FitOptions fit;
  std::string u = "profile", a = "aba", measured;  // fit: channels; a second stream
  std::string objective = "aba";                   // fit: aba or profile (fit_smoother)
  // fit: --global-evals, --global-samples; none: FitOptions' defaults, or kSmootherSearch's
  // with --objective profile.
  std::optional<int> global_evals;
  std::optional<Eigen::Index> global_samples;
  // simulate, invert, fit, smooth: the accelerometer chain (rtw-sensor(5)); empty: none.
  std::string sensor;
  std::vector<std::string> bounds;  // fit: KEY=LO:HI
  // fit: seconds of the streams fitted on, from their start; the rest is read and skipped, so
  // memory (about 300 bytes a frame) follows the span, not the recording's length.
  double fit_span = 60;
  // fit --output-only: the vehicle and the prior from the ABA and the speed (rtw/qcar/identify.hpp)
  bool output_only = false;
  // The fitted prior's noise density: the prior file's (the sensor's datasheet), not the fit's.
  bool datasheet_noise = false;
  // The fitted intensities scaled by the method of moments (moment_scale, rtw/qcar/smoother.hpp).
  bool calibrate_sd = false;
  std::string aba = "aba", speed = "speed", prior_out;
  std::vector<std::string> journeys;
  OutputOnlyOptions identify;
  stage::OutputChannels output;
  trust::TrustOptions trust;  // invert, smooth: NAME_valid, NAME_sd (rtw/trust/trust.hpp)
  // smooth: the prior file (rtw-prior(5); none: its defaults), the speed channel, the lag.
  std::string prior;  // (with `speed` and `sensor` above)
  SmootherOptions smoother;
  // The options command `c` uses, on the parser of that command.
  void register_on(cli::Parser& p, Command c);
  // The validated integrator (simulate's, or with `inverse` invert's default tolerances), inverse
  // and fit options (UsageError).
  IntegratorOptions integrator_options(bool inverse = false) const;
  InvertOptions invert_options() const;
  FitOptions fit_options() const;

 private:
  void register_fit(cli::Parser& p);
  void register_smooth(cli::Parser& p);
};

// The time-domain channel the quarter car computes on: `wanted`, else the one named `fallback`,
// else the only channel; checked for its unit. Throws DataError (no source).
int quarter_car_channel(const Header& h, const std::string& wanted, const std::string& fallback,
                        const std::string& unit);

// simulate: the ABA (and with states x_s, x_us, v_s, v_us, f_contact) appended as `aba`.
std::unique_ptr<stage::Stage> simulate_stage(const QuarterCarParams& p, const QcarOptions& o);
// invert: the profile appended as `profile`.
std::unique_ptr<stage::Stage> invert_stage(const QuarterCarParams& p, const QcarOptions& o);

// smooth: the Kalman/RTS smoother of the model m; the profile and its posterior SD appended as
// `profile` and `profile_sd` (and profile_valid by the trust rules).
std::unique_ptr<stage::Stage> smooth_stage(const SmootherModel& m, const QcarOptions& o);
// The smoother's model from the files the options name (UsageError, DataError naming the file).
SmootherModel smoother_model(const QcarOptions& o);
// The same with the vehicle given (the prior and the sensor from o's files).
SmootherModel smoother_model(const QuarterCarParams& vehicle, const QcarOptions& o);

// fit: the parameters from the profile and ABA channels of `input` (or the ABA of o.measured);
// returns the parameter file's text (with the fit's RMSE as a comment) and reports on stderr
// unless quiet.
std::string fit_streams(const std::string& input, const QcarOptions& o);

}  // namespace rtw::qcar
