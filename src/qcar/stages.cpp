// rtw-qcar's commands as stages and the fit of a stream (rtw/qcar/stages.hpp).
#include "rtw/qcar/stages.hpp"

#include <algorithm>
#include <iostream>
#include <sstream>

#include "rtw/cli/cli.hpp"
#include "rtw/dsp/sensor.hpp"
#include "rtw/error.hpp"

namespace rtw::qcar {

void QcarOptions::register_on(cli::Parser& p, Command c) {
  if (c == Command::params) {
    p.flag("example", &example, "print a documented starting set");
    return;
  }
  p.option("params", &params, "FILE", "parameters, `key: value` lines (see rtw-qcar(1))",
           c == Command::fit ? cli::Default::words("the example set") : cli::Default{});
  p.option("sensor", &sensor, "FILE",
           c == Command::simulate
               ? "record the ABA through this accelerometer chain (rtw-sensor(5))"
           : c == Command::invert ? "undo this accelerometer chain (rtw-sensor(5)) before inverting"
           : c == Command::smooth ? "the accelerometer chain (rtw-sensor(5)) in the model"
                                  : "the accelerometer chain (rtw-sensor(5)) in the forward model "
                                    "(also --output-only)",
           cli::Default::none());
  if (c == Command::fit) {
    register_fit(p);
    return;
  }
  if (c == Command::smooth) {
    register_smooth(p);
    return;
  }
  const bool inverse = c == Command::invert;
  const IntegratorOptions defaults = inverse ? inverse_integrator() : integrator;
  p.option("channel", &channel, "NAME", "channel to read",
           cli::Default::words(std::string(inverse ? "aba" : "profile") + ", or the only channel"));
  output.register_on(p, inverse ? "inverted (profile)" : "simulated (aba)");
  p.option("method", &method, "cvode|exact", "CVODE or the exact discretisation (LTI only)");
  p.option("multistep", &multistep, "adams|bdf", "CVODE method");
  p.option("linear-solver", &solver, "none|dense|band",
           "CVODE: none = fixed-point iteration; dense or band = Newton with the Jacobian (stiff "
           "parameter sets, with bdf)");
  // Not --input: that is -i FILE, which every command reads.
  p.option("interpolant", &interpolant, "cubic|linear",
           "CVODE: the input between samples, a C1 cubic or linear with a stop at every sample "
           "(slow)");
  p.option(
      "rtol", 1, "R", "CVODE relative tolerance",
      [this](auto v) { rtol = cli::to_double("--rtol", v[0]); },
      cli::Default::value(defaults.rtol));
  p.option(
      "atol", 1, "A",
      inverse ? "CVODE absolute tolerance, on the profile in m"
              : "CVODE absolute tolerance: on the positions in m, on the velocities times the "
                "wheel mode's angular frequency",
      [this](auto v) { atol = cli::to_double("--atol", v[0]); },
      cli::Default::value(defaults.atol));
  p.flag("allow-negative", &allow_negative,
         "accept negative LTI parameters (nonphysical; to study unstable inverses)");
  if (!inverse) {
    p.flag("states", &states, "also output x_s x_us v_s v_us f_contact");
    return;
  }
  p.option("highpass", &invert.highpass, "HZ", "drift suppression cut-off; 0 off");
  p.option("zero-tol", &invert.zero_tol, "T", "|eigenvalue| <= T ||A*|| counts as zero");
  p.flag("regularize", &invert.regularize,
         "Tikhonov-regularised deconvolution instead (for unstable inverses)");
  p.option("lambda", &invert.lambda, "L", "the weight of --regularize");
  trust.register_on(p);
  p.threads(&threads);
}

void QcarOptions::register_smooth(cli::Parser& p) {
  p.option("channel", &channel, "NAME", "ABA channel to read",
           cli::Default::words("aba, or the only m/s^2 channel"));
  p.option("speed-channel", &speed, "NAME", "the speed channel (m/s) the prior follows");
  p.option("prior", &prior, "FILE", "the profile's prior and the ABA's noise (rtw-prior(5))",
           cli::Default::words("the German low-disturbance spectrum, an IEPE acquisition's noise"));
  p.option("lag", &smoother.lag, "S",
           "smooth each sample with at least S s of the record after it");
  p.option("block", &smoother.block, "S", "samples finished per backward pass");
  p.flag("exact", &smoother.exact,
         "recurse the covariances sample by sample (the exact conditional moments; slower)");
  output.register_on(p, "smoothed (profile)");
  trust.register_on(p);
}

void QcarOptions::register_fit(cli::Parser& p) {
  p.option("u", &u, "NAME", "profile channel");
  p.option("a", &a, "NAME", "acceleration channel");
  p.option("measured", &measured, "FILE", "the measured acceleration in a second stream",
           cli::Default::words("the input holds both"));
  p.option(
      "fix", 1, "KEY", "hold KEY at its --params value (repeatable)",
      [this, first = true](auto v) mutable {
        if (first) fit.fixed.clear(), first = false;
        fit.fixed.push_back(v[0]);
      },
      cli::Default::value(fit.fixed));
  p.flag("free-scale", &fit.free_scale, "fix nothing, report the four identifiable ratios");
  p.option("bounds", &bounds, "KEY=LO:HI", "search range of KEY (repeatable)");
  p.option("fit-span", &fit_span, "S", "fit on the first S seconds of the streams, skip the rest");
  // The smoother's objective costs a Kalman smoother per evaluation: a smaller global search.
  auto with_smoother = [](auto value, auto smoother) {
    return cli::Default::words(std::to_string(value) +
                               "; --objective profile: " + std::to_string(smoother));
  };
  p.option(
      "global-evals", 1, "N", "evaluations of the global search",
      [this](auto v) { global_evals = cli::to_int("--global-evals", v[0]); },
      with_smoother(fit.global_evals, kSmootherSearch.evals));
  p.option(
      "global-samples", 1, "N", "samples the global search uses",
      [this](auto v) { global_samples = cli::to_int("--global-samples", v[0]); },
      with_smoother(fit.global_samples, kSmootherSearch.samples));
  p.option("max-iterations", &fit.max_iterations, "N", "Levenberg-Marquardt iterations");
  p.option("objective", &objective, "aba|profile",
           "what the fit matches: the simulated ABA to the measured one, or the smoother's "
           "profile (with --prior, --sensor, --speed) to the reference");
  p.option("prior", &prior, "FILE",
           "--objective profile: the smoother's prior; --output-only: the start of the fitted "
           "prior (rtw-prior(5))",
           cli::Default::words("the German low-disturbance spectrum, an IEPE acquisition's noise"));
  p.flag("output-only", &output_only,
         "fit the vehicle, the prior's level and the noise from the ABA and the speed alone");
  p.files("journeys", &journeys, "FILE...",
          "--output-only: more journeys of the vehicle (one rate), fitted together with -i");
  p.option("aba", &aba, "NAME", "--output-only: the acceleration channel");
  p.option("speed", &speed, "NAME", "--output-only, --objective profile: the speed channel");
  p.option("prior-out", &prior_out, "FILE",
           "--output-only, --objective profile: write the fitted prior and noise density to FILE",
           cli::Default::words("none"));
  p.option("window", &identify.whittle.window, "S", "--output-only: periodogram window (Hann)");
  p.option("f-lo", &identify.whittle.f_lo, "HZ",
           "--output-only: the likelihood's lowest frequency");
  p.option("f-hi", &identify.whittle.f_hi, "HZ",
           "--output-only: the likelihood's highest frequency");
  p.option("lowpass", &identify.whittle.lowpass, "HZ",
           "--output-only: the pre-processing's zero-phase low-pass; 0 none");
  p.option("max-speed-change", &identify.whittle.max_speed_change, "R",
           "--output-only: skip windows whose speed varies by more than R of its mean");
  p.flag("fit-roughness", &identify.fit_roughness,
         "--output-only: fit the prior's roughness level a_r too");
  p.flag("fit-support", &identify.fit_support,
         "--output-only: fit the level of the support's lines (sleeper passing) too");
  p.flag("calibrate-sd", &calibrate_sd,
         "--output-only: scale every noise intensity so that the smoother's estimate has the "
         "variance the model predicts for it (method of moments; the estimate unchanged)");
  p.flag("datasheet-noise", &datasheet_noise,
         "--output-only: the fitted prior carries the noise density of --prior (the sensor's "
         "datasheet; default an IEPE acquisition's), the fitted one only the likelihood's");
  p.option("local-evals", &identify.local_evals, "N",
           "--output-only: evaluations of the local search (BOBYQA)");
  p.flag("quiet", &quiet, "no progress and no report on stderr (warnings are still shown)");
  p.flag("strict", &strict,
         "a warning (no better than zero, a parameter at its bound, a singular covariance) is an "
         "error: exit 1, no parameter file");
}

IntegratorOptions QcarOptions::integrator_options(bool inverse) const {
  IntegratorOptions o = integrator;
  const IntegratorOptions defaults = inverse ? inverse_integrator() : IntegratorOptions{};
  o.rtol = rtol.value_or(defaults.rtol);
  o.atol = atol.value_or(defaults.atol);
  if (method == "exact")
    o.method = Method::exact;
  else if (method != "cvode")
    throw UsageError("--method must be cvode or exact");
  if (multistep == "adams")
    o.multistep = Multistep::adams;
  else if (multistep == "bdf")
    o.multistep = Multistep::bdf;
  else
    throw UsageError("--multistep must be bdf or adams");
  if (solver == "band")
    o.solver = LinearSolver::band;
  else if (solver == "dense")
    o.solver = LinearSolver::dense;
  else if (solver == "none")
    o.solver = LinearSolver::fixed_point;
  else
    throw UsageError("--linear-solver must be none, dense or band");
  if (interpolant == "linear")
    o.interpolant = Interpolant::linear;
  else if (interpolant == "cubic")
    o.interpolant = Interpolant::cubic;
  else
    throw UsageError("--interpolant must be cubic or linear");
  if (!(o.rtol > 0 && o.rtol < 1)) throw UsageError("--rtol must be in (0, 1)");
  if (!(o.atol > 0)) throw UsageError("--atol must be positive");
  return o;
}

InvertOptions QcarOptions::invert_options() const {
  InvertOptions o = invert;
  o.integrator = integrator_options(true);
  if (!(o.highpass >= 0)) throw UsageError("--highpass must be >= 0");
  if (!(o.lambda > 0)) throw UsageError("--lambda must be positive");
  if (!(o.zero_tol > 0)) throw UsageError("--zero-tol must be positive");
  return o;
}

FitOptions QcarOptions::fit_options() const {
  FitOptions o = fit;
  const bool smoother = objective == "profile";
  o.global_evals = global_evals.value_or(smoother ? kSmootherSearch.evals : fit.global_evals);
  o.global_samples =
      global_samples.value_or(smoother ? kSmootherSearch.samples : fit.global_samples);
  if (o.free_scale && (o.fixed != FitOptions{}.fixed))
    throw UsageError("give --free-scale or --fix, not both");
  if (o.global_evals < 0) throw UsageError("--global-evals must be >= 0");
  if (o.global_samples < 16) throw UsageError("--global-samples must be >= 16");
  if (o.max_iterations < 1) throw UsageError("--max-iterations must be >= 1");
  for (const auto& b : bounds) {
    auto eq = b.find('='), colon = b.find(':');
    if (eq == std::string::npos || colon == std::string::npos || colon < eq)
      throw UsageError("--bounds: expected KEY=LO:HI, not '" + b + "'");
    o.bounds.push_back({b.substr(0, eq),
                        {cli::to_double("--bounds", b.substr(eq + 1, colon - eq - 1)),
                         cli::to_double("--bounds", b.substr(colon + 1))}});
  }
  return o;
}

int quarter_car_channel(const Header& h, const std::string& wanted, const std::string& fallback,
                        const std::string& unit) {
  if (h.domain() != Domain::time)
    throw DataError(
        "space-domain input: the quarter car needs a time-domain stream "
        "(resample it to time with the vehicle speed first)");
  int c = 0;
  if (!wanted.empty()) {
    c = h.channel_index(wanted);
  } else if (auto f = h.find_channel(fallback)) {
    c = *f;
  } else if (h.channels() != 1) {
    throw DataError(std::to_string(h.channels()) + " channels and none named '" + fallback +
                    "': choose one with --channel");
  }
  const std::string got = h.units()[c];
  if (got != unit && got != "-")
    throw DataError("channel '" + h.names()[c] + "' has unit '" + got + "', expected " + unit);
  return c;
}

namespace {

// f(header, rate): the quarter car's kernel for one channel of a stream of that rate.
using KernelFactory = std::function<std::unique_ptr<stage::Kernel>(double rate)>;

// One channel of the quarter car through a kernel, with its derived channel appended by the
// output-channel policy.
std::unique_ptr<stage::Stage> channel_stage(const QcarOptions& o, const std::string& fallback,
                                            const std::string& unit, stage::Channel result,
                                            std::vector<stage::Channel> extra, KernelFactory f) {
  stage::ChannelStage::Spec s;
  s.select = [channel = o.channel, fallback, unit](const Header& in) {
    return std::vector<int>{quarter_car_channel(in, channel, fallback, unit)};
  };
  s.output = o.output;
  s.derive = [result](const Header&, const stage::Channel&) { return result; };
  s.extra = std::move(extra);
  s.kernel = [f](const Header& in, const std::vector<int>&) { return f(in.rate()); };
  return std::make_unique<stage::ChannelStage>(std::move(s));
}

// The simulated ABA (column 0 of the kernel's output) recorded through the sensor.
class ThroughSensor : public stage::Kernel {
 public:
  ThroughSensor(std::unique_ptr<stage::Kernel> inner, const dsp::SensorResponse& s, double rate)
      : inner_(std::move(inner)), sensor_(s, rate, 1) {}
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    return recorded(inner_->push(x));
  }
  Eigen::MatrixXd finish() override { return recorded(inner_->finish()); }

 private:
  Eigen::MatrixXd recorded(Eigen::MatrixXd y) {
    if (y.rows()) y.col(0) = sensor_.push(y.col(0));
    return y;
  }
  std::unique_ptr<stage::Kernel> inner_;
  dsp::SensorFilter sensor_;
};

// The recorded ABA with the sensor undone (its exact inverse) before the inverse quarter car, and
// the drift suppression once more between them: 1 / H adds a pole at 0 per high-pass, which
// would use up the zero-phase high-pass's four zeros at DC with the inverse's double integration
// (a finite gain at DC: a response that never ends); a second pass restores them.
class SensorUndone : public stage::Kernel {
 public:
  SensorUndone(std::unique_ptr<stage::Kernel> inner, const dsp::SensorResponse& s, double rate,
               double highpass, int threads)
      : inner_(std::move(inner)), sensor_(s, rate, 1, true) {
    if (highpass > 0) drift_ = drift_kernel(rate, highpass, threads);
  }
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    const Eigen::MatrixXd a = sensor_.push(x);
    return inner_->push(drift_ ? drift_->push(a) : a);
  }
  Eigen::MatrixXd finish() override {
    if (!drift_) return inner_->finish();
    const Eigen::MatrixXd head = inner_->push(drift_->finish());
    const Eigen::MatrixXd tail = inner_->finish();
    Eigen::MatrixXd out(head.rows() + tail.rows(), std::max(head.cols(), tail.cols()));
    if (head.rows()) out.topRows(head.rows()) = head;
    if (tail.rows()) out.bottomRows(tail.rows()) = tail;
    return out;
  }

 private:
  std::unique_ptr<stage::Kernel> inner_;
  dsp::SensorFilter sensor_;
  std::unique_ptr<stage::Kernel> drift_;
};

dsp::SensorResponse sensor_of(const QcarOptions& o) {
  return o.sensor.empty() ? dsp::SensorResponse{} : dsp::read_sensor(o.sensor);
}

}  // namespace

std::unique_ptr<stage::Stage> simulate_stage(const QuarterCarParams& p, const QcarOptions& o) {
  const IntegratorOptions io = o.integrator_options();
  if (io.method == Method::exact && !p.linear())
    throw UsageError("--method exact needs the LTI model (c_h, f_c, k_3 zero in " + o.params + ")");
  std::vector<stage::Channel> states;
  if (o.states)
    states = {{"x_s", "m"}, {"x_us", "m"}, {"v_s", "m/s"}, {"v_us", "m/s"}, {"f_contact", "N"}};
  const dsp::SensorResponse sensor = sensor_of(o);
  return channel_stage(o, "profile", "m", {"aba", "m/s^2"}, states,
                       [p, io, with_states = o.states, sensor](double rate) {
                         auto k = simulate_kernel(p, rate, io, with_states);
                         if (sensor.ideal()) return k;
                         return std::unique_ptr<stage::Kernel>(
                             std::make_unique<ThroughSensor>(std::move(k), sensor, rate));
                       });
}

std::unique_ptr<stage::Stage> invert_stage(const QuarterCarParams& p, const QcarOptions& o) {
  const InvertOptions io = o.invert_options();
  if (!p.linear() && (io.regularize || io.integrator.method == Method::exact))
    throw UsageError("--regularize and --method exact need the LTI model (c_h, f_c, k_3 zero in " +
                     o.params + ")");
  const dsp::SensorResponse sensor = sensor_of(o);
  if (!sensor.ideal() && io.regularize)
    throw UsageError("--sensor is not for --regularize (a whole-signal deconvolution)");
  KernelFactory kernel = [p, io, params = o.params, threads = o.threads,
                          sensor](double rate) -> std::unique_ptr<stage::Kernel> {
    if (io.highpass >= rate / 2) throw UsageError("--highpass must be below rate / 2");
    // An unusable inverse is a property of the parameters.
    with_source(params, [&] { check_invertible(p, io); });
    if (!io.regularize && !sensor.ideal())
      return std::make_unique<SensorUndone>(invert_kernel(p, rate, io, threads), sensor, rate,
                                            io.highpass, threads);
    if (!io.regularize) return invert_kernel(p, rate, io, threads);
    // The regularised deconvolution is one FFT of the whole signal.
    return std::make_unique<stage::WholeKernel>([p, io, rate](const Eigen::MatrixXd& a) {
      return Eigen::MatrixXd(invert(p, a.col(0), rate, io));
    });
  };
  // The inverse's impulse response (of the LTI model; the nonlinear one's to a unit impulse),
  // measured over 16 time constants of the drift high-pass.
  trust::Method method;
  method.response = [kernel, hp = io.highpass](const Header& in) {
    const double seconds = hp > 0 ? 16 / hp : 60;
    const auto n = 2 * static_cast<Eigen::Index>(std::ceil(seconds * in.rate() / 2));
    return trust::impulse_response(*kernel(in.rate()), n);
  };
  return trust::with_trust(channel_stage(o, "aba", "m/s^2", {"profile", "m"}, {}, kernel),
                           std::move(method), o.trust);
}

namespace {

// The first `seconds` of a stream (all of a shorter one); the rest is read and skipped, so that
// a pipe is drained, and counted in `skipped`.
Signal read_span(const std::string& path, double seconds, Eigen::Index& skipped) {
  Input in(path);
  StreamReader reader(in);
  const auto keep = static_cast<Eigen::Index>(std::floor(seconds * reader.header().rate()));
  std::vector<Frames> parts;
  Eigen::Index kept = 0;
  Frames block;
  while (const Eigen::Index n = reader.read(block)) {
    const Eigen::Index take = std::min(n, keep - kept);
    if (take > 0) parts.push_back(block.topRows(take)), kept += take;
    skipped += n - std::max<Eigen::Index>(take, 0);
  }
  Signal s{reader.header(), Frames(kept, reader.header().channels())};
  for (Eigen::Index at = 0; const auto& p : parts)
    s.frames.middleRows(at, p.rows()) = p, at += p.rows();
  return s;
}

// A fitted prior: written to `path` (rtw-prior(5); none if empty) and returned as the
// parameter file's comments (its format has no such keys).
std::string fitted_prior(const Stochastics& s, const std::string& command,
                         const std::string& path) {
  const std::string prior = "# rtw-qcar " + command +
                            ": the profile's prior and the ABA's noise (rtw-prior(5))\n" +
                            format_prior(s);
  if (!path.empty()) {
    Output out(path);
    out.write(prior);
    out.commit();
  }
  std::string text;
  std::istringstream lines(prior);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty() && line[0] != '#') text += "# prior_" + line + "\n";
  return text;
}

// fit --output-only: the ABA and the speed of one stream.
std::string fit_output_only_stream(const std::string& input, const QcarOptions& o,
                                   const FitOptions& fo) {
  if (!o.measured.empty()) throw UsageError("--output-only reads one stream: no --measured");
  QuarterCarParams start = o.params.empty() ? example() : read_params(o.params);
  const dsp::SensorResponse sensor =
      o.sensor.empty() ? dsp::SensorResponse{} : dsp::read_sensor(o.sensor);
  OutputOnlyOptions io = o.identify;
  io.fixed = fo.fixed;
  io.free_scale = fo.free_scale;
  io.bounds = fo.bounds;
  io.global_evals = fo.global_evals;
  io.seed = fo.seed;
  if (io.local_evals < 1) throw UsageError("--local-evals must be >= 1");
  if (!(o.fit_span > 0)) throw UsageError("--fit-span must be positive");
  // -i and --journeys: the records of one vehicle, at one rate, fitted in one likelihood.
  std::vector<std::string> inputs = {input};
  inputs.insert(inputs.end(), o.journeys.begin(), o.journeys.end());
  std::vector<AbaRecord> records;
  Eigen::Index skipped = 0, kept = 0;
  double rate = 0;
  const std::string src = input == "-" ? "stdin" : input;
  for (const auto& path : inputs) {
    const std::string name = path == "-" ? "stdin" : path;
    const Signal s = read_span(path, o.fit_span, skipped);
    with_source(name, [&] {
      const int a = quarter_car_channel(s.header, o.aba, "", "m/s^2");
      const int v = s.header.channel_index(o.speed);
      if (s.header.units()[v] != "m/s" && s.header.units()[v] != "-")
        throw DataError("channel '" + o.speed + "' has unit '" + s.header.units()[v] +
                        "', expected m/s");
      if (rate > 0 && s.header.rate() != rate)
        throw DataError("rate " + format_number(s.header.rate()) + " differs from " +
                        format_number(rate) + " of " + src);
      rate = s.header.rate();
      records.push_back({s.frames.col(a), s.frames.col(v)});
      kept += s.frames.rows();
    });
  }
  if (!o.quiet && cli::stderr_is_terminal())
    io.progress = [](const std::string& m) {
      std::cerr << "rtw-qcar: " << m << "\r" << std::flush;
    };
  const std::string srcs = inputs.size() == 1 ? src : src + " and --journeys";
  // The start of the stochastic model: the prior file's, else its defaults (and the noise's
  // start from the data).
  const Stochastics prior_start = o.prior.empty() ? Stochastics{} : read_prior(o.prior);
  if (!o.prior.empty()) io.noise = prior_start.noise_density;
  io.support = prior_start.support;
  const OutputOnlyResult r = with_source(
      srcs, [&] { return fit_output_only(records, rate, start, prior_start.profile, sensor, io); });
  if (io.progress) std::cerr << "\n";
  if (!o.quiet)
    std::cerr << "rtw-qcar: fit --output-only: the suspension (k_s, c, m_s) shapes the ABA's "
                 "spectrum weakly; see its +-\n"
              << "rtw-qcar: " << r.report();
  else if (!o.strict)
    for (const auto& w : r.warnings)
      std::cerr << "rtw-qcar: warning: " << cli::printable(w) << "\n";
  if (o.strict && !r.warnings.empty())
    throw DataError(srcs, "fit: " + r.warnings.front() + " (--strict; " +
                              std::to_string(r.warnings.size()) + " warning(s))");
  std::string span;
  if (skipped > 0) {
    span = " on the first " + format_number(static_cast<double>(kept) / rate) + " s of " +
           format_number(static_cast<double>(kept + skipped) / rate) + " s (--fit-span)";
    std::cerr << "rtw-qcar: fit" << span << "\n";
  }
  SmootherModel sm;
  sm.vehicle = r.params;
  sm.prior = r.prior;
  sm.sensor = sensor;
  sm.support = r.support;
  sm.noise_density = o.datasheet_noise ? prior_start.noise_density : r.noise;
  std::string calibration;
  if (o.calibrate_sd) {
    const auto edge = static_cast<Eigen::Index>(std::ceil(rate));  // the smoother settling
    const double alpha = with_source(srcs, [&] { return moment_scale(sm, records, rate, edge); });
    sm = scale_intensities(sm, alpha);
    calibration =
        "# the posterior SD calibrated on the ABA alone (method of moments): every noise "
        "intensity scaled by " +
        format_number(alpha) + " (the estimate unchanged)\n";
  }
  Stochastics fitted = prior_start;
  fitted.profile = sm.prior;
  fitted.support = sm.support;
  fitted.noise_density = sm.noise_density;
  if (inputs.size() > 1)
    span += " on " + std::to_string(inputs.size()) + " streams (-i and --journeys)";
  std::string text = "# rtw-qcar fit --output-only" + span + ": -log L " + format_number(r.nll) +
                     ", " + std::to_string(r.windows) + " windows\n";
  for (const auto& w : r.warnings) text += "# warning: " + w + "\n";
  for (const auto& [k, v] : r.ratios) text += "# " + k + ": " + format_number(v) + "\n";
  return text + calibration + fitted_prior(fitted, "fit --output-only", o.prior_out) +
         format_params(r.params);
}

}  // namespace

std::string fit_streams(const std::string& input, const QcarOptions& o) {
  const FitOptions fo0 = o.fit_options();
  FitOptions fo = fo0;
  if (o.output_only) return fit_output_only_stream(input, o, fo);
  if (!o.journeys.empty()) throw UsageError("--journeys needs --output-only");
  for (const auto& [given, name] : {std::pair{o.identify.fit_support, "--fit-support"},
                                    {o.datasheet_noise, "--datasheet-noise"},
                                    {o.calibrate_sd, "--calibrate-sd"}})
    if (given) throw UsageError(std::string(name) + " needs --output-only");
  const bool smoother = o.objective == "profile";
  if (!smoother && o.objective != "aba") throw UsageError("--objective must be aba or profile");
  if (!smoother && !o.prior_out.empty())
    throw UsageError("--prior-out needs --output-only or --objective profile");
  fo.sensor = sensor_of(o);
  QuarterCarParams start = o.params.empty() ? example() : read_params(o.params);
  for (const auto& k : fo.fixed) param(start, k);  // UsageError on an unknown key
  if (!(o.fit_span > 0)) throw UsageError("--fit-span must be positive");
  Eigen::Index skipped = 0, skipped_a = 0;
  const Signal su = read_span(input, o.fit_span, skipped);
  const std::string src_u = input == "-" ? "stdin" : input;
  const bool two = !o.measured.empty();
  const Signal sa = two ? read_span(o.measured, o.fit_span, skipped_a) : su;
  const std::string src_a = two ? o.measured : src_u;
  if (!two && su.header.channels() < 2)
    throw DataError(src_u,
                    "one channel only: give the measured acceleration with --measured FILE, or "
                    "one stream holding both (--u NAME --a NAME)");
  const int cu = with_source(src_u, [&] { return quarter_car_channel(su.header, o.u, "", "m"); });
  const int ca =
      with_source(src_a, [&] { return quarter_car_channel(sa.header, o.a, "", "m/s^2"); });
  if (su.header.rate() != sa.header.rate())
    throw DataError(src_a, "rate " + format_number(sa.header.rate()) + " differs from " +
                               format_number(su.header.rate()) + " of " + src_u);
  const Eigen::Index nu = su.frames.rows() + skipped,
                     na = sa.frames.rows() + (two ? skipped_a : skipped);
  if (nu != na)
    throw DataError(src_a,
                    std::to_string(na) + " samples, but " + src_u + " has " + std::to_string(nu));
  if (!o.quiet && cli::stderr_is_terminal())
    fo.progress = [](const std::string& s) {
      std::cerr << "rtw-qcar: " << s << "\r" << std::flush;
    };
  const int cs =
      smoother ? with_source(
                     src_a, [&] { return quarter_car_channel(sa.header, o.speed, "speed", "m/s"); })
               : -1;
  const FitResult r = with_source(src_a, [&] {
    if (!smoother) return fit(su.frames.col(cu), sa.frames.col(ca), su.header.rate(), start, fo);
    return fit_smoother(su.frames.col(cu), sa.frames.col(ca), sa.frames.col(cs), su.header.rate(),
                        smoother_model(start, o), fo, o.smoother);
  });
  if (fo.progress) std::cerr << "\n";
  if (!o.quiet) {
    std::string held;
    for (const auto& k : fo.free_scale ? std::vector<std::string>{} : fo.fixed)
      held += " " + k + " = " + format_number(param(start, k));
    std::cerr << "rtw-qcar: fit: only four ratios are identifiable from profile and acceleration; "
              << (fo.free_scale ? "--free-scale: the parameters below are one of the equivalent "
                                  "sets (m_us held at its start value), the ratios are the result"
                                : "held:" + held)
              << "\n";
    std::cerr << "rtw-qcar: " << r.report();
  } else if (!o.strict) {
    for (const auto& w : r.warnings)
      std::cerr << "rtw-qcar: warning: " << cli::printable(w) << "\n";
  }
  if (o.strict && !r.warnings.empty())
    throw DataError(src_a, "fit: " + r.warnings.front() + " (--strict; " +
                               std::to_string(r.warnings.size()) + " warning(s))");
  // A fit on part of the streams says so, in the file and (the data not used) on stderr.
  std::string span;
  if (skipped > 0) {
    const double rate = su.header.rate();
    span = " on the first " + format_number(static_cast<double>(su.frames.rows()) / rate) +
           " s of " + format_number(static_cast<double>(su.frames.rows() + skipped) / rate) +
           " s (--fit-span)";
    std::cerr << "rtw-qcar: fit" << span << "\n";
  }
  std::string text = "# rtw-qcar fit" + span + ": RMSE " + format_number(r.rmse) + " " + r.unit;
  if (smoother)
    text += " (the smoother's profile; prior " + (o.prior.empty() ? "the default" : o.prior) + ")";
  if (!fo.sensor.ideal()) text += "; sensor " + o.sensor + " in the model";
  text += "; predicting zero: RMSE " + format_number(r.zero_rmse) + " " + r.unit;
  text += fo.free_scale ? "; --free-scale: only the ratios are determined\n" : "\n";
  for (const auto& w : r.warnings) text += "# warning: " + w + "\n";
  if (fo.free_scale)
    for (const auto& [k, v] : r.ratios) text += "# " + k + ": " + format_number(v) + "\n";
  if (smoother) {
    Stochastics s = o.prior.empty() ? Stochastics{} : read_prior(o.prior);
    for (const auto& [k, v] : r.extra)
      (k == "a_v"             ? s.profile.a_v
       : k == "a_r"           ? s.profile.a_r
       : k == "support_level" ? s.support.level
                              : s.noise_density) = v;
    text += "# the posterior SD calibrated on the pair: every noise intensity scaled by " +
            format_number(r.sd_scale * r.sd_scale) + " (the estimate unchanged)\n";
    text += fitted_prior(s, "fit --objective profile", o.prior_out);
  }
  return text + format_params(r.params);
}

}  // namespace rtw::qcar
