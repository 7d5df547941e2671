// rtw-filter, rtw-integrate and rtw-resample as stages, with their options (rtw/dsp/stages.hpp).
#include "rtw/dsp/stages.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"

namespace rtw::dsp {
namespace {

// Appends a hint to the "too short for the pad length" error of a zero-phase kernel.
class PadHint : public stage::Kernel {
 public:
  PadHint(std::unique_ptr<stage::Kernel> k, std::string hint)
      : k_(std::move(k)), hint_(std::move(hint)) {}
  Eigen::MatrixXd push(const Eigen::Ref<const Eigen::MatrixXd>& x) override {
    return hinted([&] { return k_->push(x); });
  }
  Eigen::MatrixXd finish() override {
    return hinted([&] { return k_->finish(); });
  }

 private:
  template <class F>
  Eigen::MatrixXd hinted(F&& f) {
    try {
      return f();
    } catch (DataError& e) {
      if (std::string(e.what()).find("pad length") == std::string::npos) throw;
      throw DataError(e.source(), e.what() + hint_);
    }
  }
  std::unique_ptr<stage::Kernel> k_;
  std::string hint_;
};

}  // namespace

void FilterOptions::register_on(cli::Parser& p) {
  auto band_option = [&](const std::string& type, int n, const std::string& metavar,
                         const std::string& help) {
    p.option(type, n, metavar, help, [this, type](auto v) {
      if (!band.empty())
        throw UsageError("give one of --bandpass, --lowpass, --highpass, --bandstop");
      band = type;
      for (const auto& s : v) cutoffs.push_back(cli::to_double("--" + type, s));
    });
  };
  band_option("bandpass", 2, "LO HI", "band-pass from LO to HI");
  band_option("bandstop", 2, "LO HI", "band-stop from LO to HI");
  band_option("lowpass", 1, "F", "low-pass at F");
  band_option("highpass", 1, "F", "high-pass at F");
  p.option("order", &order, "N", "order as scipy.signal.butter's N, 1..20");
  p.flag("causal", &causal, "filter forwards only (sosfilt, zero initial state)");
  p.option("pad", &pad, "TYPE", "zero-phase edge extension: odd, even, constant, none");
  p.option("padlen", &padlen, "N", "samples of extension at each end",
           cli::Default::words("SciPy's"));
  p.option("channel", &channels, "NAME", "filter this channel (repeatable)");
  p.flag("allow-short", &allow_short,
         "filter a record shorter than one period of the low edge too (as SciPy)");
  p.threads(&threads);
}

void FilterOptions::validate() const {
  if (band.empty()) throw UsageError("give one of --bandpass, --lowpass, --highpass, --bandstop");
  if (order < 1 || order > 20)
    throw UsageError("--order must be 1..20, not " + std::to_string(order));
  parse_pad_type(pad);
  if (padlen < -1 || padlen > kMaxFilterSpan)
    throw UsageError("--padlen must be 0.." + std::to_string(kMaxFilterSpan) + ", not " +
                     std::to_string(padlen));
  if (causal && (padlen >= 0 || pad != "odd"))
    throw UsageError("--pad and --padlen apply to zero-phase filtering, not --causal");
}

std::unique_ptr<stage::Stage> filter_stage(const FilterOptions& o) {
  o.validate();
  stage::ChannelStage::Spec s;
  s.channels = o.channels;
  s.in_place = true;
  s.kernel = [o](const Header& in, const std::vector<int>& cols) -> std::unique_ptr<stage::Kernel> {
    // The cut-offs are checked against this stream's Nyquist frequency: a usage error.
    const Sos sos = design_butterworth(o.order, parse_band_type(o.band), o.cutoffs, in.rate());
    const int n = static_cast<int>(cols.size());
    if (o.causal) return std::make_unique<CausalFilter>(sos, n);
    ZeroPhaseFilter::Options zo;
    zo.pad = {parse_pad_type(o.pad), o.padlen};
    zo.threads = o.threads;
    // A band-pass or high-pass has a low edge the record must carry (min_record_frames).
    RecordLengthCheck::Rule rule;
    const BandType type = parse_band_type(o.band);
    if ((type == BandType::bandpass || type == BandType::highpass) && !o.allow_short)
      rule.low_edge = o.cutoffs[0];
    rule.padlen = effective_padlen(sos, zo.pad);
    rule.rate = in.rate();
    rule.axis_unit = in.axis_unit();
    rule.what = "band's low edge";
    return std::make_unique<RecordLengthCheck>(
        std::make_unique<PadHint>(
            std::make_unique<ZeroPhaseFilter>(sos, n, zo),
            " (for a shorter signal, shorten it with --padlen N or --pad none)"),
        rule);
  };
  return std::make_unique<stage::ChannelStage>(std::move(s));
}

void IntegrateStageOptions::register_on(cli::Parser& p) {
  IntegrateOptions& i = integrate;
  p.option("times", &i.times, "1|2", "integrate once (velocity) or twice (displacement)");
  p.option(
      "method", 1, "spectral|trapezoid", "exact integration over the band or the trapezoidal rule",
      [&i](auto v) {
        if (v[0] == "spectral")
          i.method = IntegrationMethod::spectral;
        else if (v[0] == "trapezoid")
          i.method = IntegrationMethod::trapezoid;
        else
          throw UsageError("--method must be spectral or trapezoid, not " + v[0]);
      },
      cli::Default::value(i.method == IntegrationMethod::spectral ? "spectral" : "trapezoid"));
  // The cut-off's default depends on the method and the domain: stated in words, from the
  // function that sets it.
  p.option(
      "highpass", &i.cutoff, "F", "drift high-pass cut-off; 0: none, trapezoid only",
      cli::Default::words(
          "spectral " +
          format_number(default_drift_cutoff(Domain::time, IntegrationMethod::spectral)) + " Hz, " +
          format_number(default_drift_cutoff(Domain::space, IntegrationMethod::spectral)) +
          " cycles/m; trapezoid " + format_number(default_drift_cutoff(Domain::time)) + " Hz, " +
          format_number(default_drift_cutoff(Domain::space)) + " cycles/m"));
  p.option("order", &i.order, "N", "order of the drift high-pass");
  p.flag("differentiate", &differentiate,
         "differentiate instead: the central difference, once or twice (the inverse)");
  p.option("sensor", &sensor_file, "FILE",
           "deconvolve this accelerometer chain (rtw-sensor(5)) before integrating; spectral "
           "only, time domain",
           cli::Default::none());
  p.option("sensor-highpass", 1, "HZ",
           "deconvolve a first-order high-pass at HZ (a datasheet's corner; repeatable)",
           [this](auto v) {
             const auto f = parse_number(v[0]);
             if (!f || !std::isfinite(*f) || !(*f > 0))
               throw UsageError("--sensor-highpass must be a number > 0 (Hz), not '" + v[0] + "'");
             sensor_highpass.push_back(*f);
           });
  p.option("channel", &channels, "NAME", "integrate this channel (repeatable)");
  p.flag("allow-short", &allow_short,
         "integrate a record shorter than one period of the drift high-pass too");
  output.register_on(p, "integrated");
  trust.register_on(p);
  p.threads(&threads);
}

void IntegrateStageOptions::validate() const {
  const IntegrateOptions& i = integrate;
  if (i.times < 1 || i.times > 2) throw UsageError("--times must be 1 or 2");
  if (i.cutoff < 0 && i.cutoff != -1) throw UsageError("--highpass must be >= 0");
  if (i.cutoff == 0 && i.method == IntegrationMethod::spectral)
    throw UsageError(
        "--highpass 0 needs --method trapezoid (the exact integral of a whole "
        "journey without a drift high-pass has no bounded FIR)");
  if (i.order < 1 || i.order > 20) throw UsageError("--order must be 1..20");
  if (differentiate && i.cutoff != -1)
    throw UsageError("--highpass is for integration, not with --differentiate");
  for (double f : sensor_highpass)
    if (!(f > 0) || !std::isfinite(f)) throw UsageError("--sensor-highpass must be > 0 (Hz)");
  const bool sensor = !sensor_file.empty() || !sensor_highpass.empty();
  if (!sensor_file.empty() && !sensor_highpass.empty())
    throw UsageError("give --sensor or --sensor-highpass, not both");
  if (sensor && differentiate)
    throw UsageError("--sensor is for integration, not with --differentiate");
  if (sensor && i.method != IntegrationMethod::spectral)
    throw UsageError(
        "--sensor needs --method spectral (the trapezoid's filters cannot divide by H(f))");
  output.validate();
}

std::string integrated_name(const std::string& name, int times) {
  return name + (times == 1 ? "_velocity" : "_displacement");
}

std::string differentiated_name(const std::string& name, int times) {
  return name + (times == 1 ? "_derivative" : "_derivative2");
}

std::unique_ptr<stage::Kernel> integrate_kernel(const IntegrateStageOptions& o, const Header& in,
                                                int channels) {
  if (o.differentiate)
    return std::make_unique<CentralDifference>(in.rate(), o.integrate.times, channels);
  // The spectral integrator gives a finite estimate of a record of any length: what its ends
  // cost is the trust decorator's to mark (NAME_valid), not a reason to refuse a short pass.
  if (o.integrate.method == IntegrationMethod::spectral)
    return spectral_integrator(in.rate(), in.domain(), channels, o.integrate);
  // The trapezoid's drift high-pass is zero-phase: the record must carry it
  // (min_record_frames), and the padding must fit.
  RecordLengthCheck::Rule rule;
  rule.low_edge = o.allow_short            ? 0
                  : o.integrate.cutoff < 0 ? default_drift_cutoff(in.domain(), o.integrate.method)
                                           : o.integrate.cutoff;
  rule.rate = in.rate();
  rule.axis_unit = in.axis_unit();
  rule.what = "drift high-pass (--highpass)";
  const Sos hp = drift_highpass(in.rate(), in.domain(), o.integrate);
  if (hp.rows()) rule.padlen = effective_padlen(hp, o.integrate.pad);
  return std::make_unique<RecordLengthCheck>(
      std::make_unique<PadHint>(
          std::make_unique<Integrator>(in.rate(), in.domain(), channels, o.integrate, o.threads),
          " of the drift high-pass (--highpass 0 turns it off)"),
      rule);
}

namespace {
// The integrator's impulse response, measured over a probe that holds it (16 time constants of
// the drift high-pass, the spectral FIR's length at least).
Eigen::VectorXd integrate_response(const IntegrateStageOptions& o, const Header& in) {
  const double fc = o.integrate.cutoff < 0 ? default_drift_cutoff(in.domain(), o.integrate.method)
                                           : o.integrate.cutoff;
  const double seconds = fc > 0 ? 16 / fc : 60;
  auto n = std::max<Eigen::Index>(
      1024, 2 * static_cast<Eigen::Index>(std::ceil(seconds * in.rate() / 2)));
  if (o.integrate.method == IntegrationMethod::spectral && !o.differentiate)
    n = std::max<Eigen::Index>(n, 2 * spectral_taps(in.rate(), fc));
  if (o.differentiate) n = 64;
  // The trapezoid's response through the whole-signal integrate(), the same operations: the
  // streamed filter's lane buffers would outlive the probe in the freed memory the program keeps.
  if (o.integrate.method == IntegrationMethod::trapezoid && !o.differentiate) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    x(n / 2) = 1;
    return integrate(x, in.rate(), in.domain(), o.integrate);
  }
  auto k = integrate_kernel(o, in, 1);
  return trust::impulse_response(*k, n);
}
}  // namespace

namespace {
// The integrator's stage with a header key recording the sensor it deconvolved.
class RecordSensor : public stage::Stage {
 public:
  RecordSensor(std::unique_ptr<Stage> inner, std::string text)
      : inner_(std::move(inner)), text_(std::move(text)) {}
  Header header(const Header& in) override {
    Header out = inner_->header(in);
    out.set("integrate_sensor", text_);
    return out;
  }
  Frames push(const Frames& in) override { return inner_->push(in); }
  Frames finish() override { return inner_->finish(); }
  Frames drain() override { return inner_->drain(); }
  std::optional<Header> late_header() const override { return inner_->late_header(); }
  bool writes_nonfinite() const override { return inner_->writes_nonfinite(); }
  std::vector<Derived> derived() const override { return inner_->derived(); }

 private:
  std::unique_ptr<Stage> inner_;
  std::string text_;
};

std::string describe_sensor(const SensorResponse& s) {
  std::string t = "highpass=";
  for (std::size_t k = 0; k < s.highpass.size(); ++k)
    t += (k ? "," : "") + format_number(s.highpass[k]);
  return t + "Hz gain=" + format_number(s.gain) + " (deconvolved: 1/H(f))";
}
}  // namespace

std::unique_ptr<stage::Stage> integrate_stage(const IntegrateStageOptions& o_in) {
  o_in.validate();
  IntegrateStageOptions o = o_in;
  if (!o.sensor_file.empty()) o.integrate.sensor = read_sensor(o.sensor_file);
  if (!o.sensor_highpass.empty())
    o.integrate.sensor = SensorResponse{.highpass = o.sensor_highpass};
  stage::ChannelStage::Spec s;
  s.channels = o.channels;
  s.output = o.output;
  const int times = o.integrate.times;
  s.kernel = [o](const Header& in, const std::vector<int>& cols) {
    return integrate_kernel(o, in, static_cast<int>(cols.size()));
  };
  s.derive = [times, diff = o.differentiate](const Header& in, const stage::Channel& c) {
    stage::Channel d{diff ? differentiated_name(c.name, times) : integrated_name(c.name, times),
                     c.unit};
    for (int t = 0; t < times; ++t)
      d.unit = diff ? differentiated_unit(d.unit, in.axis_unit())
                    : integrated_unit(d.unit, in.axis_unit());
    return d;
  };
  trust::Method method{.response = [o](const Header& in) { return integrate_response(o, in); }};
  std::unique_ptr<stage::Stage> st = std::make_unique<stage::ChannelStage>(std::move(s));
  if (!o.integrate.sensor.ideal())
    st = std::make_unique<RecordSensor>(std::move(st), describe_sensor(o.integrate.sensor));
  return trust::with_trust(std::move(st), std::move(method), o.trust);
}

void RateOptions::register_on(cli::Parser& p) {
  p.rate("rate", &rate, "R", "new sample rate (per second or per metre)");
  p.option("window-beta", &fir.beta, "B", "Kaiser window beta of the FIR");
  p.option(
      "half-length", 1, "N", "FIR taps each side of the centre",
      [this](auto v) { fir.half_length = cli::to_int("--half-length", v[0]); },
      cli::Default::words("10 max(up, down)"));
  p.threads(&threads);
}

void RateOptions::validate() const {
  if (!(rate > 0)) throw UsageError("--rate must be positive");
  if (fir.half_length < -1) throw UsageError("--half-length must be >= 0");
  if (!(fir.beta >= 0)) throw UsageError("--window-beta must be >= 0");
}

namespace {

// Every channel through the polyphase resampler but the positions (the position channel and
// rtw-align's position_recorded), which are interpolated
// (LinearRateResampler: a filtered position steps backwards), and the trust companions: a
// validity channel by ValidityRateResampler (valid where the filter's whole span is), an SD
// channel interpolated (an error bar is not a band-limited signal: filtered, it rings below 0).
// The rate changes, the start stays (output sample 0 is at input sample 0). Every part gives
// resample_length(n) samples, at the same instants, each part at its own pace, so the parts'
// outputs wait in queues until all have reached a frame.
class RateStage : public stage::Stage {
 public:
  explicit RateStage(RateOptions o) : o_(std::move(o)) {}
  Header header(const Header& in) override {
    const Ratio r = rational_factor(in.rate(), o_.rate);
    std::optional<int> pc;
    if (!o_.position.empty())
      pc = in.channel_index(o_.position);
    else if (const auto names = in.names();
             std::find(names.begin(), names.end(), "position") != names.end())
      pc = in.channel_index("position");
    Part position, signal, validity, sd;
    const auto names = in.names();
    for (int c = 0; c < in.channels(); ++c) {
      const std::string& name = names[static_cast<std::size_t>(c)];
      if ((pc && c == *pc) || name == stage::kRecordedPosition)
        position.cols.push_back(c);
      else if (stage::is_validity(name))
        validity.cols.push_back(c);
      else if (stage::is_sd(name))
        sd.cols.push_back(c);
      else
        signal.cols.push_back(c);
    }
    auto width = [](const Part& p) { return static_cast<int>(p.cols.size()); };
    if (!position.cols.empty())
      position.kernel = std::make_unique<LinearRateResampler>(r.up, r.down, width(position));
    if (!signal.cols.empty())
      signal.kernel =
          std::make_unique<PolyphaseResampler>(r.up, r.down, width(signal), o_.fir, o_.threads);
    if (!validity.cols.empty())
      validity.kernel =
          std::make_unique<ValidityRateResampler>(r.up, r.down, width(validity), o_.fir);
    if (!sd.cols.empty()) {
      sd.kernel = std::make_unique<LinearRateResampler>(r.up, r.down, width(sd));
      sd.nonnegative = true;
    }
    for (Part* p : {&position, &signal, &validity, &sd})
      if (p->kernel) parts_.push_back(std::move(*p));
    channels_ = in.channels();
    Header h = in;
    h.set_rate(o_.rate);
    return h;
  }
  Frames push(const Frames& in) override {
    if (parts_.size() == 1 && parts_[0].cols.size() == static_cast<std::size_t>(in.cols()))
      return Frames(parts_[0].kernel->push(in));  // one part, the channels in order
    for (auto& p : parts_) queue(p, p.kernel->push(columns(in, p.cols)));
    return take();
  }
  Frames finish() override {
    if (parts_.size() == 1 && parts_[0].cols.size() == static_cast<std::size_t>(channels_))
      return Frames(parts_[0].kernel->finish());
    for (auto& p : parts_) queue(p, p.kernel->finish());
    return take();
  }

 private:
  struct Part {
    std::vector<int> cols;  // the input's channels, in stream order
    std::unique_ptr<stage::Kernel> kernel;
    bool nonnegative = false;  // an SD: an extrapolated end held at 0 rather than below
    Eigen::MatrixXd pending;   // output frames not yet written
  };
  static Eigen::MatrixXd columns(const Frames& in, const std::vector<int>& cols) {
    Eigen::MatrixXd x(in.rows(), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t i = 0; i < cols.size(); ++i)
      x.col(static_cast<Eigen::Index>(i)) = in.col(cols[i]);
    return x;
  }
  static void queue(Part& p, const Eigen::MatrixXd& f) {
    if (f.rows() == 0) return;
    Eigen::MatrixXd both(p.pending.rows() + f.rows(), f.cols());
    if (p.pending.rows() > 0) both.topRows(p.pending.rows()) = p.pending;
    both.bottomRows(f.rows()) = f;
    p.pending = std::move(both);
  }
  // The frames every part has reached, in the input's channel order.
  Frames take() {
    Eigen::Index n = std::numeric_limits<Eigen::Index>::max();
    for (const auto& p : parts_) n = std::min(n, p.pending.rows());
    // (A part that has given nothing yet holds no columns to take from.)
    if (n == 0) return Frames(0, channels_);
    Frames y(n, channels_);
    for (auto& p : parts_) {
      for (std::size_t k = 0; k < p.cols.size(); ++k) {
        const auto kc = static_cast<Eigen::Index>(k);
        y.col(p.cols[k]) = p.pending.col(kc).head(n);
        if (p.nonnegative)
          y.col(p.cols[k]) = y.col(p.cols[k]).unaryExpr([](double v) {
            return v < 0 ? 0.0 : v;  // (NaN, an unknown SD, stays NaN)
          });
      }
      p.pending = p.pending.bottomRows(p.pending.rows() - n).eval();
    }
    return y;
  }
  RateOptions o_;
  int channels_ = 0;
  std::vector<Part> parts_;
};

}  // namespace

std::unique_ptr<stage::Stage> rate_stage(const RateOptions& o) {
  o.validate();
  return std::make_unique<RateStage>(o);
}

void DomainOptions::register_on(cli::Parser& p) {
  p.option("position", &position, "NAME",
           "the position channel (m); with --rate interpolated, not filtered",
           cli::Default::words("with --rate, the channel named position"));
  p.option("spacing", &to_space.spacing, "S", "grid spacing in metres");
  p.option("interp", &interp, "linear|cubic", "interpolation");
  p.flag("drop-reversals", &to_space.drop_reversals,
         "skip samples moving backwards instead of failing");
  p.option("max-speed", &to_space.max_speed, "V",
           "a position step faster than V m/s is a glitch; 0: no check");
  p.flag("bridge", &to_space.bridge,
         "skip position glitches (counted in the header and on stderr) instead of failing");
  p.option("reference", &reference, "FILE", "time-domain stream whose frames are sampled");
  p.option("fill", &fill, "V", "value for positions outside the space stream",
           cli::Default::words("an error"));
}

namespace {

// --to-space: the position channel drives a SpaceMapper over the other channels; the grid's
// start is known with the first output rows (late_header). A block of output at a time (the
// rest from drain), so that a fine grid streams whatever its length.
class ToSpaceStage : public stage::Stage {
 public:
  ToSpaceStage(std::string position, ToSpaceOptions o) : position_(std::move(position)), o_(o) {}
  Header header(const Header& in) override {
    if (in.domain() != Domain::time)
      throw DataError(
          "--to-space needs a time-domain stream; this one is already in the space domain");
    pc_ = in.channel_index(position_);
    if (in.channels() < 2) throw DataError("no channel besides the position");
    o_.rate = o_.max_speed > 0 ? in.rate() : 0;
    out_ = in;
    out_.remove_channel(pc_);
    o_.carry = carry_of(out_.names());  // companions carried as such, not as signals
    mapper_.emplace(o_, in.channels() - 1);
    out_.set_domain(Domain::space);
    out_.set_rate(1.0 / o_.spacing);
    return out_;
  }
  Frames push(const Frames& in) override {
    Eigen::MatrixXd values(in.rows(), in.cols() - 1);
    for (Eigen::Index c = 0, k = 0; c < in.cols(); ++c)
      if (c != pc_) values.col(k++) = in.col(c);
    return Frames(mapper_->push(in.col(pc_), values, kBlockFrames));
  }
  Frames finish() override {
    Frames f(mapper_->finish(kBlockFrames));
    if (mapper_->glitches())
      std::cerr << "rtw-resample: warning: bridged " << mapper_->glitch_text() << "\n";
    return f;
  }
  Frames drain() override { return Frames(mapper_->drain(kBlockFrames)); }
  std::optional<Header> late_header() const override {
    Header h = out_;
    h.set_start(mapper_->start() + 0.0);  // -0 (a grid from 0) as 0
    return h;
  }

 private:
  std::string position_;
  ToSpaceOptions o_;
  int pc_ = 0;
  Header out_;
  std::optional<SpaceMapper> mapper_;
};

// --to-time: the reference stream's positions (read as they are needed, glitches bridged)
// drive a TimeSampler over this space-domain stream.
class ToTimeStage : public stage::Stage {
 public:
  ToTimeStage(DomainOptions o, Interp interp, std::optional<double> fill)
      : o_(std::move(o)), interp_(interp), fill_(fill) {}
  Header header(const Header& in) override {
    if (in.domain() != Domain::space) throw DataError("--to-time needs a space-domain stream");
    input_ = std::make_unique<Input>(o_.reference);
    reader_ = std::make_unique<StreamReader>(*input_);
    const Header& rh = reader_->header();
    with_source(reader_->source(), [&] {
      if (rh.domain() != Domain::time)
        throw DataError("the --reference stream must be in the time domain");
      pc_ = rh.channel_index(o_.position);
    });
    bridge_.emplace(rh.rate(), o_.to_space);
    sampler_.emplace(in.start(), in.rate(), in.channels(), interp_, fill_,
                     [this](std::vector<double>& out) { return positions(out); });
    Header h = in;
    h.set_domain(Domain::time);
    h.set_rate(rh.rate());
    h.set_start(rh.start());
    return h;
  }
  Frames push(const Frames& in) override { return Frames(sampler_->push(in)); }
  Frames finish() override { return Frames(sampler_->finish()); }
  Frames drain() override { return Frames(sampler_->drain()); }

 private:
  // The next reference positions; false at the end of the reference.
  bool positions(std::vector<double>& out) {
    return with_source(reader_->source(), [&] {
      for (;;) {
        if (bridge_->pop(out, kBlockFrames)) return true;
        if (ended_) return false;
        if (reader_->read(block_) == 0) {
          ended_ = true;
          bridge_->finish();
          continue;
        }
        bridge_->push(block_.col(pc_));
      }
    });
  }
  DomainOptions o_;
  Interp interp_;
  std::optional<double> fill_;
  std::unique_ptr<Input> input_;
  std::unique_ptr<StreamReader> reader_;
  int pc_ = 0;
  bool ended_ = false;
  Frames block_;
  std::optional<BridgedPositions> bridge_;
  std::optional<TimeSampler> sampler_;
};

}  // namespace

std::unique_ptr<stage::Stage> to_space_stage(const DomainOptions& o) {
  if (o.position.empty()) throw UsageError("--to-space and --to-time need --position NAME");
  if (!valid_rate(1.0 / o.to_space.spacing) || !(o.to_space.spacing > 0))
    throw UsageError("--spacing must be from 1e-09 to 1e+06 m, not " +
                     format_number(o.to_space.spacing));
  ToSpaceOptions so = o.to_space;
  so.interp = parse_interp(o.interp);
  if (!(so.max_speed >= 0)) throw UsageError("--max-speed must be >= 0 (0: no check)");
  return std::make_unique<ToSpaceStage>(o.position, so);
}

std::unique_ptr<stage::Stage> to_time_stage(const DomainOptions& o) {
  if (o.position.empty()) throw UsageError("--to-space and --to-time need --position NAME");
  if (o.reference.empty()) throw UsageError("--to-time needs --reference FILE");
  std::optional<double> fill;
  if (!o.fill.empty()) fill = cli::to_double("--fill", o.fill);
  return std::make_unique<ToTimeStage>(o, parse_interp(o.interp), fill);
}

}  // namespace rtw::dsp
