// One journey of rtw-synth(1), the segment data set's and the line's alike: the motion along its
// plan, both wheels on the track, then per sample the sensor and the georeferencing, block by
// block with every state carried.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "common.hpp"
#include "rtw/error.hpp"
#include "rtw/parallel.hpp"

namespace rtw::synth::detail {

Georeference draw_georeference(Rng& rng, double period_lo, double period_hi, bool in_distance,
                               bool ideal) {
  Georeference g;
  g.offset = kGnssOffsetSigma * rng.normal();
  g.amplitude = rng.uniform(0.2, 0.6);
  g.period = rng.uniform(period_lo, period_hi);
  g.phase = 2 * kPi * rng.uniform();
  g.scale_error = 0.005 * rng.normal();
  g.in_distance = in_distance;
  if (ideal) g.offset = g.amplitude = g.scale_error = 0;
  return g;
}

void draw_start(Route& r, Rng& rng) {
  r.angle0[0] = 2 * kPi * rng.uniform();
  r.angle0[1] = 2 * kPi * rng.uniform();
  r.tone_phase0 = 2 * kPi * rng.uniform();
}

namespace {

// The sensor and the georeferencing, one sample at a time. The sensor: a speed-dependent
// gear-mesh tone (phase integrated from the wheel speed), the sensor low-pass, then either the
// IEPE chain (high-passes, 1/f and white noise, clipping) or the ideal sensor (a bias and white
// noise); both take one normal of the rail's white stream per sample. The georeferencing: the
// offset, the drift (in time, held at rest; or in distance, which holds still by itself) and the
// speed scale error.
class Recorder {
 public:
  Recorder(const SynthOptions& o, const Vehicle& veh, const Route& r)
      : o_(o),
        veh_(veh),
        r_(r),
        cutoff_(std::min(veh.sensor.lowpass, 0.4 * o.rate)),
        lowpass_{SensorLowpass(cutoff_, o.rate), SensorLowpass(cutoff_, o.rate)},
        phase_(r.tone_phase0),
        k_(2 * kPi / r.gnss.period) {
    if (o.sensor == SensorModel::iepe)
      for (int s = 0; s < 2; ++s) iepe_[s].emplace(o.iepe, o.rate, *r.white[s], *r.flicker[s]);
  }

  // aba_left, aba_right, position, speed as recorded, from the wheels' accelerations and the
  // true position x and speed v at time t.
  void step(const double aba[2], double x, double v, double t, double* frame) {
    const auto& sp = veh_.sensor;
    const double v_ref = 7.0;
    const double tone =
        sp.tone_amplitude * (v / v_ref) * (std::sin(phase_) + 0.3 * std::sin(2 * phase_ + 1));
    phase_ += 2 * kPi * sp.gear_teeth * v / (2 * kPi * sp.wheel_radius) / o_.rate;
    for (int s = 0; s < 2; ++s) {
      double a = lowpass_[s].step(aba[s] + veh_.tone_gain[s] * tone);
      if (o_.sensor == SensorModel::ideal)
        a += veh_.bias[s] + sp.noise * r_.white[s]->normal();
      else
        a = iepe_[s]->step(a);
      frame[s] = sp.enabled ? a : aba[s];
    }
    const Georeference& g = r_.gnss;
    const double u = g.in_distance ? x : t;
    // d drift / dt: the slope times the speed in distance; in time, none at rest.
    const double slope = g.in_distance ? v : (v > 0 ? r_.dir : 0.0);
    const double drift = g.amplitude * (std::sin(k_ * u + g.phase) - std::sin(g.phase));
    frame[2] = x + g.offset + drift;
    frame[3] = std::max(
        0.0, v * (1 + g.scale_error) + slope * g.amplitude * k_ * std::cos(k_ * u + g.phase));
  }

 private:
  const SynthOptions& o_;
  const Vehicle& veh_;
  const Route& r_;
  double cutoff_;
  SensorLowpass lowpass_[2];
  std::optional<IepeRecorder> iepe_[2];
  double phase_, k_;
};

constexpr Eigen::Index kLookahead = 64;  // samples of positions beyond a block (CVODE steps ahead)

}  // namespace

JourneyTotals run_route(const SynthOptions& o, const Vehicle& veh, const Route& route,
                        StreamWriter& out) {
  JourneyTotals jt;
  LineMotion motion(*route.plan, o.rate);
  const Eigen::Index block = o.block;
  // Distances travelled, true positions and speeds from `first` on, `kLookahead` beyond the
  // block being simulated.
  std::vector<double> dist, pos, spd;
  PositionWindow window, rolled;
  Eigen::Index first = 0;
  bool done = false;
  const IntegratorSettings settings;
  const double radius = veh.sensor.wheel_radius;
  long missed = 0;
  std::unique_ptr<WheelSimulator> wheel[2];
  Recorder recorder(o, veh, route);

  Frames frames;
  Eigen::VectorXd aba[2];
  for (Eigen::Index c0 = 0;; c0 += block) {
    // Slide the window: keep a few samples before the block, fill past its end.
    if (done && c0 >= first + static_cast<Eigen::Index>(pos.size())) break;
    const Eigen::Index keep = std::min<Eigen::Index>(c0 - first, 8);
    if (c0 - keep > first) {
      const auto drop = static_cast<std::ptrdiff_t>(c0 - keep - first);
      for (auto* w : {&dist, &pos, &spd}) w->erase(w->begin(), w->begin() + drop);
      first = c0 - keep;
    }
    while (!done && first + static_cast<Eigen::Index>(pos.size()) < c0 + block + kLookahead) {
      double d, v;
      if (motion.next(d, v))
        dist.push_back(d), pos.push_back(route.x_start + route.dir * d), spd.push_back(v);
      else
        done = true;
    }
    const Eigen::Index end = first + static_cast<Eigen::Index>(pos.size());
    const Eigen::Index c1 = std::min(c0 + block, end);
    if (c1 <= c0) break;
    const Eigen::Index total = done ? end : std::numeric_limits<Eigen::Index>::max();
    window = {pos.data(), first, static_cast<Eigen::Index>(pos.size()), total};
    rolled = {dist.data(), first, static_cast<Eigen::Index>(dist.size()), total};
    const auto [lo, hi] = std::minmax(pos.front(), pos.back());
    route.prepare(lo, hi);

    // Both wheels: the effective profile under the contact patch plus the wheel's
    // out-of-roundness at the distance it has rolled.
    for (int r = 0; r < 2; ++r)
      if (!wheel[r])
        wheel[r] = std::make_unique<WheelSimulator>(
            veh.track, settings, o.rate, window,
            [&route, &veh, &rolled, &missed, r, radius, rate = o.rate](double x, double t) {
              const double d = window_at(rolled, rate, t, missed);
              return route.track(r, x) + oor_at(veh.oor[r], route.angle0[r] + d / radius);
            });
    const Eigen::Index n = c1 - c0;
    auto simulate = [&](int r) {
      aba[r].resize(n);
      for (Eigen::Index i = 0; i < n; ++i) {
        const auto s = wheel[r]->next();
        aba[r][i] = s.aba;
        if (c0 + i > 0 && s.contact_force <= 0) ++jt.lost[r];
        jt.max_abs_aba[r] = std::max(jt.max_abs_aba[r], std::abs(s.aba));
      }
    };
    if (route.rail_threads) {
      parallel_jobs(2, [&](std::size_t r) { simulate(static_cast<int>(r)); });
    } else {
      simulate(0);
      simulate(1);
    }
    for (int r = 0; r < 2; ++r)
      if (wheel[r]->missed() || missed)
        throw DataError("internal error: the integrator left the window of positions");

    // The sensor and the georeferencing, sample by sample, states carried.
    frames.resize(n, 4);
    double row[4];
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto w = static_cast<std::size_t>(c0 + i - first);
      const double a[2] = {aba[0][i], aba[1][i]};
      recorder.step(a, pos[w], spd[w], static_cast<double>(c0 + i) / o.rate, row);
      for (int c = 0; c < 4; ++c) frames(i, c) = row[c];
    }
    const auto w0 = static_cast<std::size_t>(c0 - first);
    route.truth(c0, n, pos.data() + w0, spd.data() + w0);
    out.write(frames);
    jt.frames = c1;
    jt.end = pos[static_cast<std::size_t>(c1 - 1 - first)];
  }
  for (int r = 0; r < 2; ++r) jt.steps[r] = wheel[r] ? wheel[r]->steps() : 0;
  return jt;
}

}  // namespace rtw::synth::detail
