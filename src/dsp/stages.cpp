// rtw-filter, rtw-integrate and rtw-resample as stages, with their options (rtw/dsp/stages.hpp).
#include "rtw/dsp/stages.hpp"

#include <cmath>
#include <optional>

#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"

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

std::string default_text(int v) {
  return " (default " + std::to_string(v) + ")";
}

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
  p.option("order", &order, "N", "order as scipy.signal.butter's N, 1..20" + default_text(order));
  p.flag("causal", &causal, "filter forwards only (sosfilt, zero initial state)");
  p.option("pad", &pad, "TYPE", "zero-phase edge extension: odd (default), even, constant, none");
  p.option("padlen", &padlen, "N", "samples of extension at each end (default SciPy's)");
  p.option("channel", &channels, "NAME", "filter this channel (repeatable)");
  p.threads(&threads);
}

void FilterOptions::validate() const {
  if (band.empty()) throw UsageError("give one of --bandpass, --lowpass, --highpass, --bandstop");
  if (order < 1 || order > 20)
    throw UsageError("--order must be 1..20, not " + std::to_string(order));
  parse_pad_type(pad);
  if (padlen < -1) throw UsageError("--padlen must be >= 0");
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
    return std::make_unique<PadHint>(
        std::make_unique<ZeroPhaseFilter>(sos, n, zo),
        " (for a shorter signal, shorten it with --padlen N or --pad none)");
  };
  return std::make_unique<stage::ChannelStage>(std::move(s));
}

void IntegrateStageOptions::register_on(cli::Parser& p) {
  IntegrateOptions& i = integrate;
  p.option("times", &i.times, "1|2", "integrate once (velocity, default) or twice (displacement)");
  p.option("method", 1, "spectral|trapezoid",
           "exact integration over the band (default) or the trapezoidal rule", [&i](auto v) {
             if (v[0] == "spectral")
               i.method = IntegrationMethod::spectral;
             else if (v[0] == "trapezoid")
               i.method = IntegrationMethod::trapezoid;
             else
               throw UsageError("--method must be spectral or trapezoid, not " + v[0]);
           });
  p.option("highpass", &i.cutoff, "F",
           "drift high-pass cut-off (default: spectral " +
               format_number(default_drift_cutoff(Domain::time, IntegrationMethod::spectral)) +
               " Hz, " +
               format_number(default_drift_cutoff(Domain::space, IntegrationMethod::spectral)) +
               " cycles/m; trapezoid " + format_number(default_drift_cutoff(Domain::time)) +
               " Hz, " + format_number(default_drift_cutoff(Domain::space)) +
               " cycles/m; 0: none, trapezoid only)");
  p.option("order", &i.order, "N", "order of the drift high-pass" + default_text(i.order));
  p.flag("differentiate", &differentiate,
         "differentiate instead: the central difference, once or twice (the inverse)");
  p.option("channel", &channels, "NAME", "integrate this channel (repeatable)");
  output.register_on(p, "integrated");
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
  output.validate();
}

std::string integrated_name(const std::string& name, int times) {
  return name + (times == 1 ? "_velocity" : "_displacement");
}

std::string differentiated_name(const std::string& name, int times) {
  return name + (times == 1 ? "_derivative" : "_derivative2");
}

std::unique_ptr<stage::Stage> integrate_stage(const IntegrateStageOptions& o) {
  o.validate();
  stage::ChannelStage::Spec s;
  s.channels = o.channels;
  s.output = o.output;
  const int times = o.integrate.times;
  s.kernel = [o](const Header& in, const std::vector<int>& cols) -> std::unique_ptr<stage::Kernel> {
    if (o.differentiate)
      return std::make_unique<CentralDifference>(in.rate(), o.integrate.times,
                                                 static_cast<int>(cols.size()));
    if (o.integrate.method == IntegrationMethod::spectral)
      return spectral_integrator(in.rate(), in.domain(), static_cast<int>(cols.size()),
                                 o.integrate);
    return std::make_unique<PadHint>(
        std::make_unique<Integrator>(in.rate(), in.domain(), static_cast<int>(cols.size()),
                                     o.integrate, o.threads),
        " of the drift high-pass (--highpass 0 turns it off)");
  };
  s.derive = [times, diff = o.differentiate](const Header& in, const stage::Channel& c) {
    stage::Channel d{diff ? differentiated_name(c.name, times) : integrated_name(c.name, times),
                     c.unit};
    for (int t = 0; t < times; ++t)
      d.unit = diff ? differentiated_unit(d.unit, in.axis_unit())
                    : integrated_unit(d.unit, in.axis_unit());
    return d;
  };
  return std::make_unique<stage::ChannelStage>(std::move(s));
}

void RateOptions::register_on(cli::Parser& p) {
  p.option("rate", &rate, "R", "new sample rate (per second or per metre)");
  p.option("window-beta", &fir.beta, "B", "Kaiser window beta of the FIR (default 5)");
  p.option("half-length", 1, "N", "FIR taps each side of the centre (default 10 max(up, down))",
           [this](auto v) { fir.half_length = cli::to_int("--half-length", v[0]); });
  p.threads(&threads);
}

void RateOptions::validate() const {
  if (!(rate > 0)) throw UsageError("--rate must be positive");
  if (fir.half_length < -1) throw UsageError("--half-length must be >= 0");
  if (!(fir.beta >= 0)) throw UsageError("--window-beta must be >= 0");
}

namespace {

// Every channel through the polyphase resampler; the rate changes, the start stays (output
// sample 0 is at input sample 0).
class RateStage : public stage::Stage {
 public:
  explicit RateStage(RateOptions o) : o_(std::move(o)) {}
  Header header(const Header& in) override {
    const Ratio r = rational_factor(in.rate(), o_.rate);
    rs_.emplace(r.up, r.down, in.channels(), o_.fir, o_.threads);
    Header h = in;
    h.set_rate(o_.rate);
    return h;
  }
  Frames push(const Frames& in) override { return Frames(rs_->push(in)); }
  Frames finish() override { return Frames(rs_->finish()); }

 private:
  RateOptions o_;
  std::optional<PolyphaseResampler> rs_;
};

}  // namespace

std::unique_ptr<stage::Stage> rate_stage(const RateOptions& o) {
  o.validate();
  return std::make_unique<RateStage>(o);
}

void DomainOptions::register_on(cli::Parser& p) {
  p.option("position", &position, "NAME", "the position channel (m)");
  p.option("spacing", &to_space.spacing, "S", "grid spacing in metres (default 0.002)");
  p.option("interp", &interp, "linear|cubic", "interpolation (default linear)");
  p.flag("drop-reversals", &to_space.drop_reversals,
         "skip samples moving backwards instead of failing");
  p.option("reference", &reference, "FILE", "time-domain stream whose frames are sampled");
  p.option("fill", &fill, "V", "value for positions outside the space stream (default: error)");
}

std::unique_ptr<stage::Stage> to_space_stage(const DomainOptions& o) {
  if (o.position.empty()) throw UsageError("--to-space and --to-time need --position NAME");
  if (!(o.to_space.spacing > 0)) throw UsageError("--spacing must be positive");
  ToSpaceOptions so = o.to_space;
  so.interp = parse_interp(o.interp);
  const std::string position = o.position;
  auto header = [position](const Header& in) {
    if (in.domain() != Domain::time)
      throw DataError(
          "--to-space needs a time-domain stream; this one is already in the space domain");
    in.channel_index(position);
    if (in.channels() < 2) throw DataError("no channel besides the position");
    return in;
  };
  auto process = [position, so](Signal s) {
    Header& h = s.header;
    const int pc = h.channel_index(position);
    Eigen::VectorXd pos = s.frames.col(pc);
    Eigen::MatrixXd values(s.frames.rows(), h.channels() - 1);
    for (int c = 0, k = 0; c < h.channels(); ++c)
      if (c != pc) values.col(k++) = s.frames.col(c);
    s.frames.resize(0, 0);
    const SpaceSignal space = dsp::to_space(pos, values, so);
    h.remove_channel(pc);
    h.set_domain(Domain::space);
    h.set_rate(1.0 / so.spacing);
    h.set_start(space.start);
    return Signal{h, Frames(space.values)};
  };
  return std::make_unique<stage::WholeSignalStage>(header, process);
}

std::unique_ptr<stage::Stage> to_time_stage(const DomainOptions& o) {
  if (o.position.empty()) throw UsageError("--to-space and --to-time need --position NAME");
  if (o.reference.empty()) throw UsageError("--to-time needs --reference FILE");
  std::optional<double> fill;
  if (!o.fill.empty()) fill = cli::to_double("--fill", o.fill);
  const Interp interp = parse_interp(o.interp);
  // The positions of the reference's frames, read when the stage starts.
  auto positions = std::make_shared<Eigen::VectorXd>();
  auto time = std::make_shared<Header>();
  auto header = [o, positions, time](const Header& in) {
    if (in.domain() != Domain::space) throw DataError("--to-time needs a space-domain stream");
    Input rin(o.reference);
    StreamReader reader(rin);
    const Header& rh = reader.header();
    with_source(reader.source(), [&] {
      if (rh.domain() != Domain::time)
        throw DataError("the --reference stream must be in the time domain");
      const int pc = rh.channel_index(o.position);
      *positions = reader.read_all().col(pc);
    });
    *time = rh;
    Header h = in;
    h.set_domain(Domain::time);
    h.set_rate(rh.rate());
    h.set_start(rh.start());
    return h;
  };
  auto process = [positions, time, interp, fill](Signal s) {
    Header& h = s.header;
    Eigen::MatrixXd y =
        dsp::to_time(h.start(), h.rate(), Eigen::MatrixXd(s.frames), *positions, interp, fill);
    h.set_domain(Domain::time);
    h.set_rate(time->rate());
    h.set_start(time->start());
    return Signal{h, Frames(y)};
  };
  return std::make_unique<stage::WholeSignalStage>(header, process);
}

}  // namespace rtw::dsp
