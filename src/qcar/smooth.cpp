// rtw-qcar smooth: the Kalman/RTS smoother as a stage (rtw/qcar/stages.hpp).
#include <cmath>

#include "rtw/error.hpp"
#include "rtw/qcar/smoother.hpp"
#include "rtw/qcar/stages.hpp"
#include "rtw/trust/trust.hpp"

namespace rtw::qcar {

namespace {

// The ABA and speed columns in, the profile and its SD out; every input channel passes through.
class SmoothStage : public stage::Stage {
 public:
  SmoothStage(SmootherModel m, SmootherOptions so, const QcarOptions& o)
      : model_(std::move(m)),
        so_(so),
        channel_(o.channel),
        speed_name_(o.speed),
        output_(o.output) {}

  Header header(const Header& in) override {
    aba_ = quarter_car_channel(in, channel_, "aba", "m/s^2");
    const auto speed = in.find_channel(speed_name_);
    if (!speed)
      throw DataError("no channel '" + speed_name_ +
                      "': the smoother's prior follows the speed (--speed-channel NAME)");
    speed_ = *speed;
    if (in.units()[speed_] != "m/s")
      throw DataError("channel '" + speed_name_ + "' is in " + in.units()[speed_] + ", not m/s");
    Header out = in;
    profile_ = stage::place_channels(out, {aba_}, {{"profile", "m"}}, output_)[0];
    sd_ = stage::place_channels(out, {}, {}, stage::OutputChannels{},
                                {{out.names()[profile_] + "_sd", "m"}})[0];
    in_channels_ = in.channels();
    out_channels_ = out.channels();
    smoother_ = std::make_unique<KalmanSmoother>(model_, in.rate(), so_);
    return out;
  }

  Frames push(const Frames& in) override {
    pending_.push(in);
    return merge(smoother_->push(in.col(aba_), in.col(speed_)));
  }
  Frames finish() override { return merge(smoother_->finish()); }
  std::vector<Derived> derived() const override { return {{aba_, profile_, sd_}}; }

 private:
  Frames merge(const Eigen::MatrixXd& y) {
    const Frames in = pending_.pop(y.rows(), in_channels_);
    Frames out(y.rows(), out_channels_);
    out.leftCols(in_channels_) = in;
    out.col(profile_) = y.col(0);
    out.col(sd_) = y.col(1);
    return out;
  }

  SmootherModel model_;
  SmootherOptions so_;
  std::string channel_, speed_name_;
  stage::OutputChannels output_;
  std::unique_ptr<KalmanSmoother> smoother_;
  stage::FrameQueue pending_;
  int aba_ = 0, speed_ = 0, profile_ = 0, sd_ = 0, in_channels_ = 0, out_channels_ = 0;
};

// Speed of the impulse response that sets the validity extent: the band's high-pass (in time)
// sets the response's length more than the speed does.
constexpr double kExtentSpeed = 20;

// The smoother's response to an impulse at constant speed, centred, over 2 (lag + block).
Eigen::VectorXd impulse(const SmootherModel& m, const SmootherOptions& so, double rate) {
  const auto half = static_cast<Eigen::Index>(std::ceil((so.lag + so.block) * rate));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * half);
  x[half] = 1;
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(x.size(), kExtentSpeed);
  return smooth(m, x, v, rate, so).profile;
}

}  // namespace

SmootherModel smoother_model(const QcarOptions& o) {
  if (o.params.empty()) throw UsageError("smooth needs --params FILE");
  const QuarterCarParams p = read_params(o.params);
  if (!p.linear())
    throw UsageError("smooth needs the LTI model (c_h, f_c, k_3 zero in " + o.params + ")");
  return smoother_model(p, o);
}

SmootherModel smoother_model(const QuarterCarParams& vehicle, const QcarOptions& o) {
  SmootherModel m;
  m.vehicle = vehicle;
  if (!o.prior.empty()) {
    const Stochastics s = read_prior(o.prior);
    m.prior = s.profile;
    m.support = s.support;
    m.noise_density = s.noise_density;
  }
  if (!o.sensor.empty()) m.sensor = dsp::read_sensor(o.sensor);
  return m;
}

std::unique_ptr<stage::Stage> smooth_stage(const SmootherModel& m, const QcarOptions& o) {
  SmootherOptions so = o.smoother;
  if (!(so.lag > 0) || !(so.block > 0)) throw UsageError("--lag and --block must be positive");
  if (!o.trust.sd_model.empty())
    throw UsageError("--sd-model: the smoother gives its own SD (its posterior)");
  trust::Method method;
  method.response = [m, so](const Header& in) { return impulse(m, so, in.rate()); };
  return trust::with_trust(std::make_unique<SmoothStage>(m, so, o), std::move(method), o.trust);
}

}  // namespace rtw::qcar
