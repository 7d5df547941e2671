// Journeys: speed plans with start-up, a slow fluctuation and braking.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "rtw/synth/synth.hpp"

namespace rtw::synth {

namespace {
constexpr double kSmoothing = 1.5;  // s, time constant with which the driver follows the target
double top_speed(const SpeedPlan& p) {
  return p.cruise * (1 + p.fluctuation);
}
}  // namespace

double run_in_distance(const SpeedPlan& p) {
  const double v = top_speed(p);
  return v * v / (2 * p.accel) + 0.5 * kSmoothing * v + 1.0;
}

double run_out_distance(const SpeedPlan& p) {
  const double v = top_speed(p);
  return v * v / (2 * p.decel) + 1.0;
}

Driver::Driver(const SpeedPlan& plan, double total, double rate)
    : plan_(plan), total_(total), dt_(1.0 / rate) {}

bool Driver::step() {
  const SpeedPlan& p = plan_;
  const double dt = dt_, two_pi = 2 * std::numbers::pi;
  // The driver follows a slowly fluctuating target with limited acceleration and jerk, and
  // brakes at a constant rate so as to stop at `total`.
  if (!braking_ && total_ - dist_ <= speed_ * speed_ / (2 * p.decel) + speed_ * dt) braking_ = true;
  if (braking_) {
    acc_ = -p.decel;
  } else {
    const double target =
        p.cruise *
        (1 + p.fluctuation * std::sin(two_pi * t_ / p.fluctuation_period + p.phase) +
         0.5 * p.fluctuation * std::sin(two_pi * t_ / (0.37 * p.fluctuation_period) + 2 * p.phase));
    const double want = std::clamp((target - speed_) / kSmoothing, -p.decel, p.accel);
    const double jerk = p.accel * dt;  // from rest to full acceleration in one second
    acc_ = std::clamp(want, acc_ - jerk, acc_ + jerk);
  }
  speed_ = std::max(0.0, speed_ + acc_ * dt);
  dist_ += speed_ * dt;
  t_ += dt;
  return !(braking_ && speed_ <= 0);
}

Motion plan_motion(const SpeedPlan& p, double total, double rate) {
  std::vector<double> d, v;
  const auto still = static_cast<std::size_t>(std::ceil(p.standstill * rate));
  d.assign(still, 0.0);
  v.assign(still, 0.0);
  Driver driver(p, total, rate);
  const std::size_t limit =
      still + static_cast<std::size_t>(rate * (total / (0.2 * p.cruise) + 600));
  while (d.size() < limit) {
    const bool moving = driver.step();
    d.push_back(driver.distance());
    v.push_back(driver.speed());
    if (!moving) break;
  }
  const double dist = driver.distance();
  for (std::size_t i = 0; i < still; ++i) d.push_back(dist), v.push_back(0.0);
  Motion m;
  m.distance = Eigen::Map<Eigen::VectorXd>(d.data(), static_cast<Eigen::Index>(d.size()));
  m.speed = Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  return m;
}

}  // namespace rtw::synth
