// The data set of rtw-synth(1): track, vehicle, journeys, trolley, truth, written atomically.
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <thread>

#include "rtw/cli/cli.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/synth/synth.hpp"
#include "rtw/version.hpp"

#include "common.hpp"

namespace rtw::synth::detail {

std::string two_digits(int id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%02d", id);
  return buf;
}

struct World {
  Grid grid;
  double margin = 0;
  Eigen::VectorXd irr[2], rough[2], defects[2], profile[2], effective[2];
  std::vector<Defect> defect_list;
};

SpeedPlan fastest_plan() {
  SpeedPlan p;
  p.cruise = kSpeedClasses[0] / 3.6 * 1.05;
  return p;
}

Eigen::VectorXd running_mean(const Eigen::VectorXd& v, int window) {
  const Eigen::Index n = v.size(), h = window / 2;
  Eigen::VectorXd c(n + 1), out(n);
  c[0] = 0;
  for (Eigen::Index i = 0; i < n; ++i) c[i + 1] = c[i] + v[i];
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = std::max<Eigen::Index>(0, i - h),
                       b = std::min<Eigen::Index>(n, i + h + 1);
    out[i] = (c[b] - c[a]) / static_cast<double>(b - a);
  }
  return out;
}

World make_world(const SynthOptions& o) {
  World w;
  const SpeedPlan fast = fastest_plan();
  w.margin = std::ceil(std::max(run_in_distance(fast), run_out_distance(fast)) + 2.0);
  w.grid.dx = kTruthSpacing;
  w.grid.x0 = -w.margin;
  w.grid.n = static_cast<Eigen::Index>(std::llround((o.length + 2 * w.margin) / kTruthSpacing)) + 1;
  Rng ri(o.seed, kIrregularity);
  auto pair = irregularity(w.grid, GermanSpectrum::of(o.track), kIrregularityMin, o.length,
                           kCoherenceWavelength, ri);
  w.irr[0] = std::move(pair.left);
  w.irr[1] = std::move(pair.right);
  const int window = std::max(1, static_cast<int>(std::lround(kContactLength / kTruthSpacing))) | 1;
  for (int r = 0; r < 2; ++r) {
    Rng rr(o.seed, kRoughness + r);
    w.rough[r] = roughness(w.grid, o.roughness_db, rr);
    Rng rd(o.seed, kDefects + r);
    auto list = random_defects(r, 0.0, o.length, rd);
    w.defects[r] = defect_profile(w.grid, list);
    w.defect_list.insert(w.defect_list.end(), list.begin(), list.end());
    w.profile[r] = w.irr[r] + w.rough[r] + w.defects[r];
    w.effective[r] = o.ideal ? w.profile[r] : running_mean(w.profile[r], window);
  }
  return w;
}

Vehicle make_vehicle(const SynthOptions& o) {
  Vehicle v;
  Rng rng(o.seed, kVehicle);
  for (int r = 0; r < 2; ++r) {
    v.oor[r] = Eigen::VectorXd::Zero(kOorTable);
    for (int h = 1; h <= v.sensor.oor_harmonics; ++h) {
      const double amp = v.sensor.oor_amplitude / h * rng.uniform(0.5, 1.5);
      const double phase = 2 * kPi * rng.uniform();
      for (int i = 0; i < kOorTable; ++i)
        v.oor[r][i] += amp * std::cos(2 * kPi * h * i / kOorTable + phase);
    }
    v.bias[r] = v.sensor.bias_sigma * rng.normal();
    v.tone_gain[r] = rng.uniform(0.6, 1.2);
  }
  if (o.ideal) {  // the same draws as the full world, then switched off
    v.track.hertzian = false;
    v.track.flexible_track = false;
    v.track.support_variation = 0;
    v.sensor.enabled = false;
    for (int r = 0; r < 2; ++r) v.oor[r].setZero(), v.bias[r] = 0, v.tone_gain[r] = 0;
  }
  return v;
}

double oor_at(const Eigen::VectorXd& table, double angle) {
  double s = angle / (2 * kPi) * kOorTable;
  s -= std::floor(s / kOorTable) * kOorTable;
  const auto i = static_cast<int>(s) % kOorTable;
  const double f = s - std::floor(s);
  return table[i] + f * (table[(i + 1) % kOorTable] - table[i]);
}

struct JourneyTruth {
  ManifestRow row;
  double start = 0, end = 0, cruise = 0, gnss_offset = 0, drift_amplitude = 0, drift_period = 0,
         drift_phase = 0, scale_error = 0;
  long steps[2] = {0, 0}, lost[2] = {0, 0};
  double max_abs_aba[2] = {0, 0};
};

// The accelerometer as the files' headers record it.
std::string sensor_text(const SynthOptions& o) {
  if (o.sensor == SensorModel::iepe) return o.iepe.describe(o.rate);
  return "ideal white=" + format_number(SensorParams{}.noise) +
         "m/s^2 rms per sample, no high-pass, bias per sensor";
}

Header base_header(const Header& h0, const SynthOptions& o, const std::string& command_line) {
  Header h = h0;
  h.set("synth_version", kVersion);
  h.set("synth_seed", std::to_string(o.seed));
  h.set("synth_options", options_text(o));
  h.set("synth_sensor", sensor_text(o));
  h.add_history(command_line);
  return h;
}

void write_frames(const std::string& path, const Header& h,
                  const std::vector<const Eigen::VectorXd*>& columns) {
  Output out(path);
  StreamWriter w(out, h);
  const Eigen::Index n = columns.empty() ? 0 : columns[0]->size();
  Frames block;
  for (Eigen::Index i0 = 0; i0 < n; i0 += kBlockFrames) {
    const Eigen::Index m = std::min(kBlockFrames, n - i0);
    block.resize(m, static_cast<Eigen::Index>(columns.size()));
    for (std::size_t c = 0; c < columns.size(); ++c)
      block.col(static_cast<Eigen::Index>(c)) = columns[c]->segment(i0, m);
    w.write(block);
  }
  out.commit();
}

JourneyTruth run_journey(const SynthOptions& o, const World& w, const Vehicle& veh, int j,
                         const std::string& split, const std::string& tmp,
                         const std::string& command_line) {
  JourneyTruth jt;
  Rng rng(o.seed, kJourney, static_cast<std::uint64_t>(j));
  const bool forward = j % 2 == 0;
  const double speed_class = kSpeedClasses[(j / 2) % 3];
  SpeedPlan plan;
  plan.cruise = speed_class / 3.6 * std::clamp(1 + 0.02 * rng.normal(), 0.95, 1.05);
  plan.fluctuation_period = rng.uniform(15, 30);
  plan.phase = 2 * kPi * rng.uniform();
  const double run_in = run_in_distance(plan), run_out = run_out_distance(plan);
  const Motion m = plan_motion(plan, run_in + o.length + run_out, o.rate);
  const Eigen::Index n = m.distance.size();
  const double dir = forward ? 1.0 : -1.0;
  const double x_start = forward ? -run_in : o.length + run_in;
  Eigen::VectorXd position = Eigen::VectorXd::Constant(n, x_start) + dir * m.distance;

  // Both wheels: the effective profile under the contact patch plus the wheel's out-of-roundness.
  const IntegratorSettings settings;
  Eigen::VectorXd aba[2];
  const double radius = veh.sensor.wheel_radius;
  for (int r = 0; r < 2; ++r) {
    const double angle0 = 2 * kPi * rng.uniform();
    const Eigen::VectorXd& dist = m.distance;
    auto input = [&, r, angle0](double x, double t) {
      double s = t * o.rate;
      const auto i = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::max(s, 0.0)), n - 1);
      const Eigen::Index i1 = std::min<Eigen::Index>(i + 1, n - 1);
      const double d = dist[i] + (s - static_cast<double>(i)) * (dist[i1] - dist[i]);
      return interpolate(w.grid, w.effective[r], x) + oor_at(veh.oor[r], angle0 + d / radius);
    };
    SimulationResult sim = simulate_wheel(veh.track, settings, o.rate, position, input);
    jt.steps[r] = sim.steps;
    jt.lost[r] = sim.lost_contact_samples;
    aba[r] = std::move(sim.aba);
    jt.max_abs_aba[r] = aba[r].cwiseAbs().maxCoeff();
  }

  // The sensor: a speed-dependent gear-mesh tone (phase integrated from the wheel speed), the
  // sensor low-pass, then either the IEPE chain (high-passes, 1/f and white noise, clipping) or
  // the ideal sensor (a bias and white noise). Both take the same n normals of the journey's
  // stream per rail, so everything drawn after them (georeferencing) is the same for both.
  const auto& sp = veh.sensor;
  const double tone_phase0 = 2 * kPi * rng.uniform(), v_ref = 7.0;
  Eigen::VectorXd tone(n);
  double phase = tone_phase0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = m.speed[i];
    tone[i] = sp.tone_amplitude * (v / v_ref) * (std::sin(phase) + 0.3 * std::sin(2 * phase + 1));
    phase += 2 * kPi * sp.gear_teeth * v / (2 * kPi * radius) / o.rate;
  }
  const double cutoff = std::min(sp.lowpass, 0.4 * o.rate);
  for (int r = 0; r < 2; ++r) {
    Eigen::VectorXd a = sensor_lowpass(aba[r] + veh.tone_gain[r] * tone, cutoff, o.rate);
    if (o.sensor == SensorModel::ideal) {
      for (Eigen::Index i = 0; i < n; ++i) a[i] += veh.bias[r] + sp.noise * rng.normal();
    } else {
      Rng flicker(o.seed, kSensorFlicker + static_cast<std::uint64_t>(r),
                  static_cast<std::uint64_t>(j));
      a = iepe_record(o.iepe, a, o.rate, rng, flicker);
    }
    if (sp.enabled) aba[r] = std::move(a);
  }

  // Georeferencing: offset, slow drift, a speed scale error.
  jt.gnss_offset = kGnssOffsetSigma * rng.normal();
  jt.drift_amplitude = rng.uniform(0.2, 0.6);
  jt.drift_period = rng.uniform(40, 120);
  jt.drift_phase = 2 * kPi * rng.uniform();
  jt.scale_error = 0.005 * rng.normal();
  if (o.ideal) jt.gnss_offset = jt.drift_amplitude = jt.scale_error = 0;
  Eigen::VectorXd gnss_pos(n), gnss_speed(n);
  const double om = 2 * kPi / jt.drift_period;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / o.rate;
    const double drift =
        jt.drift_amplitude * (std::sin(om * t + jt.drift_phase) - std::sin(jt.drift_phase));
    gnss_pos[i] = position[i] + jt.gnss_offset + drift;
    const double v =
        m.speed[i] * (1 + jt.scale_error) +
        (m.speed[i] > 0 ? dir * jt.drift_amplitude * om * std::cos(om * t + jt.drift_phase) : 0.0);
    gnss_speed[i] = std::max(0.0, v);
  }

  const int id = j + 1;
  const std::string name = "journey_" + two_digits(id) + ".rtw";
  Header h = Header::make(4, Domain::time, o.rate, o.journey_format());
  h.set_channels({"aba_left", "aba_right", "position", "speed"}, {"m/s^2", "m/s^2", "m", "m/s"});
  h = base_header(h, o, command_line);
  h.set("journey", std::to_string(id));
  h.set("direction", forward ? "forward" : "backward");
  h.set("speed_class", format_number(speed_class) + " km/h");
  h.set("split", split);
  write_frames(tmp + "/" + name, h, {&aba[0], &aba[1], &gnss_pos, &gnss_speed});

  Header ht = Header::make(2, Domain::time, o.rate, SampleFormat::f64);
  ht.set_channels({"position", "speed"}, {"m", "m/s"});
  ht = base_header(ht, o, command_line);
  ht.set("journey", std::to_string(id));
  write_frames(tmp + "/truth/" + name, ht, {&position, &m.speed});

  double vsum = 0;
  long vn = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (position[i] >= 0 && position[i] <= o.length) vsum += m.speed[i], ++vn;
  jt.row = {id,
            name,
            forward ? "forward" : "backward",
            split,
            speed_class,
            vn ? vsum / static_cast<double>(vn) : 0.0,
            static_cast<double>(n) / o.rate};
  jt.start = x_start;
  jt.end = position[n - 1];
  jt.cruise = plan.cruise;
  return jt;
}

Trolley trolley(const Grid& grid, const Eigen::VectorXd (&profile)[2], double start, double length,
                bool ideal, Rng& rng) {
  Trolley t;
  t.offset = kTrolleyOffsetSigma * rng.normal();
  if (ideal) t.offset = 0;
  const Eigen::Index n = static_cast<Eigen::Index>(std::floor(length / kTrolleySpacing + 1e-9)) + 1;
  for (int r = 0; r < 2; ++r) {
    Eigen::VectorXd& ref = t.profile[r];
    ref.resize(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      // The trolley's reading averages the rail over its 2 mm step.
      const double x = (start + static_cast<double>(k) * kTrolleySpacing) + t.offset;
      double s = 0;
      for (double f : {-0.375, -0.125, 0.125, 0.375})
        s += interpolate(grid, profile[r], x + f * kTrolleySpacing);
      const double noise = kTrolleyNoise * rng.normal();
      ref[k] = ideal ? interpolate(grid, profile[r], x) : 0.25 * s + noise;
    }
    // Dirt on the rail head: short sharp upward spikes the locomotive pushes away.
    const int spikes = rng.poisson_like(kSpikesPerMetre * length);
    for (int i = 0; i < spikes; ++i) {
      const auto k0 = static_cast<Eigen::Index>(rng.uniform(0, static_cast<double>(n)));
      const int width = 1 + static_cast<int>(rng.uniform(0, 3));
      const double height = rng.uniform(0.05e-3, 0.3e-3);
      for (int q = 0; q < width && k0 + q < n && !ideal; ++q) ref[k0 + q] += height;
    }
  }
  return t;
}

void write_reference(const SynthOptions& o, const World& w, const std::string& tmp,
                     const std::string& command_line, double& offset) {
  Rng rng(o.seed, kTrolley);
  const Trolley t = trolley(w.grid, w.profile, 0.0, o.length, o.ideal, rng);
  offset = t.offset;
  Header h = Header::make(2, Domain::space, 1 / kTrolleySpacing, SampleFormat::f64);
  h.set_channels({"profile_left", "profile_right"}, {"m", "m"});
  h = base_header(h, o, command_line);
  write_frames(tmp + "/reference.rtw", h, {&t.profile[0], &t.profile[1]});
}

bool is_dataset(const fs::path& p) {
  return fs::is_regular_file(p / "manifest.csv") && fs::is_directory(p / "truth");
}

void check_target(const std::string& dir) {
  std::error_code ec;
  const fs::path p(dir);
  if (!fs::exists(p, ec)) return;
  if (!fs::is_directory(p, ec)) throw DataError(dir, "exists and is not a folder");
  if (!fs::is_empty(p, ec) && !is_dataset(p))
    throw DataError(dir, "exists and is not an rtw-synth data set; not replacing it");
}

void csv_row(Output& out, const std::vector<std::string>& fields) {
  out.write(csv_line(fields));
}

void vehicle_rows(const Row& row, const Vehicle& vehicle, const SynthOptions& o) {
  const auto& p = vehicle.track;
  const auto& s = vehicle.sensor;
  row("m_s", p.m_s, "kg");
  row("m_w", p.m_w, "kg");
  row("k_p", p.k_p, "N/m");
  row("c_p", p.c_p, "N s/m");
  row("c_h", p.c_h, "N/m^1.5");
  row("k_lin", p.k_lin(), "N/m");
  row("static_load", p.static_load(), "N");
  row("static_deflection", p.static_deflection(), "m");
  row("m_r", p.m_r, "kg");
  row("k_pad", p.k_pad, "N/m");
  row("c_pad", p.c_pad, "N s/m");
  row("m_sl", p.m_sl, "kg");
  row("k_b", p.k_b, "N/m");
  row("c_b", p.c_b, "N s/m");
  row("sleeper_spacing", p.sleeper_spacing, "m");
  row("support_variation", p.support_variation, "-");
  row("sensor_noise", s.noise, "m/s^2");
  row("sensor_lowpass", std::min(s.lowpass, 0.4 * o.rate), "Hz");
  row("sensor_bias_left", vehicle.bias[0], "m/s^2");
  row("sensor_bias_right", vehicle.bias[1], "m/s^2");
  row("tone_amplitude", s.tone_amplitude, "m/s^2 at 7 m/s");
  row("tone_gain_left", vehicle.tone_gain[0], "-");
  row("tone_gain_right", vehicle.tone_gain[1], "-");
  row("gear_teeth", s.gear_teeth, "-");
  row("wheel_radius", s.wheel_radius, "m");
  row("oor_amplitude", s.oor_amplitude, "m");
  row("oor_harmonics", s.oor_harmonics, "-");
}

void sensor_rows(Output& out, const SynthOptions& o) {
  auto row = [&](const std::string& k, double v, const std::string& u) {
    csv_row(out, {k, format_number(v), u});
  };
  csv_row(out, {"sensor_model", to_string(o.sensor), "-"});
  if (o.sensor == SensorModel::iepe) {
    const auto& q = o.iepe;
    row("sensor_sensitivity", q.sensitivity, "V/g");
    row("sensor_range", q.range, "g");
    row("sensor_broadband_noise", q.broadband_noise, "g rms");
    row("sensor_noise_band_low", q.noise_band_low, "Hz");
    row("sensor_noise_band_high", q.noise_band_high, "Hz");
    row("sensor_discharge_time_constant", q.discharge_time_constant, "s");
    row("sensor_highpass", q.sensor_highpass(), "Hz");
    row("sensor_white", q.sensor_white(), "(m/s^2)^2/Hz");
    row("sensor_flicker_corner", q.flicker_corner, "Hz");
    row("daq_noise_density", q.daq_noise_density, "V/sqrt(Hz)");
    row("daq_white", q.daq_white(), "(m/s^2)^2/Hz");
    row("daq_coupling", q.daq_coupling, "Hz");
    row("flicker_lowest", q.flicker_lowest, "Hz");
    row("flicker_top", q.flicker_top(o.rate), "Hz");
    row("flicker_sections_per_decade", q.sections_per_decade, "-");
  }
}

void publish(TempDir& tmp, const std::string& dir) {
  // Present the data set only now, complete: mkdtemp made the folder 0700.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(tmp.path().c_str(), 0777 & ~mask);
  ::chmod((tmp.path() + "/truth").c_str(), 0777 & ~mask);
  check_target(dir);
  std::error_code ec;
  std::string old;
  if (fs::exists(dir, ec)) {
    old = dir + ".old.XXXXXX";
    if (!::mkdtemp(old.data()) || ::rename(dir.c_str(), old.c_str()) != 0)
      throw DataError(dir,
                      std::string("cannot move the old data set aside: ") + std::strerror(errno));
  }
  if (::rename(tmp.path().c_str(), dir.c_str()) != 0)
    throw DataError(dir, std::string("cannot rename into place: ") + std::strerror(errno));
  tmp.release();
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace rtw::synth::detail

namespace rtw::synth {

using namespace detail;

std::vector<std::string> split_journeys(int journeys, std::uint64_t seed) {
  // Groups of (direction, speed class): journey j is in group j % 6. The order in which the
  // groups and their members are visited is drawn from the seed; test takes the first of every
  // group, then validation, then training the rest.
  std::vector<std::vector<int>> groups(6);
  for (int j = 0; j < journeys; ++j) groups[static_cast<std::size_t>(j % 6)].push_back(j);
  auto shuffle = [](std::vector<int>& v, Rng& rng) {
    for (std::size_t i = v.size(); i > 1; --i)
      std::swap(v[i - 1], v[static_cast<std::size_t>(rng.uniform() * static_cast<double>(i))]);
  };
  std::vector<int> order = {0, 1, 2, 3, 4, 5};
  Rng ro(seed, kGroupOrder);
  shuffle(order, ro);
  for (int g = 0; g < 6; ++g) {
    Rng rg(seed, kGroups, static_cast<std::uint64_t>(g));
    shuffle(groups[static_cast<std::size_t>(g)], rg);
  }
  std::vector<int> sequence;
  for (std::size_t round = 0; sequence.size() < static_cast<std::size_t>(journeys); ++round)
    for (int g : order)
      if (round < groups[static_cast<std::size_t>(g)].size())
        sequence.push_back(groups[static_cast<std::size_t>(g)][round]);
  int n_test = static_cast<int>(std::lround(journeys * 10.0 / 18.0));
  const int n_val = static_cast<int>(std::lround(journeys * 2.0 / 18.0));
  if (journeys - n_test - n_val < 1) n_test = std::max(0, journeys - n_val - 1);
  std::vector<std::string> split(static_cast<std::size_t>(journeys), "train");
  for (int k = 0; k < journeys; ++k)
    if (k < n_test)
      split[static_cast<std::size_t>(sequence[static_cast<std::size_t>(k)])] = "test";
    else if (k < n_test + n_val)
      split[static_cast<std::size_t>(sequence[static_cast<std::size_t>(k)])] = "val";
  return split;
}

void write_dataset(const SynthOptions& o, const std::string& dir_in,
                   const std::string& command_line) {
  validate(o);
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (dir.empty()) throw UsageError("--out needs a folder name");
  check_target(dir);
  TempDir tmp(dir);
  if (!fs::create_directory(tmp.path() + "/truth"))
    throw DataError(dir, "cannot create the truth folder");

  const World world = make_world(o);
  const Vehicle vehicle = make_vehicle(o);
  const auto split = split_journeys(o.journeys, o.seed);

  std::vector<JourneyTruth> truth(static_cast<std::size_t>(o.journeys));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (int j; (j = next++) < o.journeys;) {
      try {
        truth[static_cast<std::size_t>(j)] = run_journey(
            o, world, vehicle, j, split[static_cast<std::size_t>(j)], tmp.path(), command_line);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = o.journeys;  // stop the others
      }
    }
  };
  int threads = cli::resolve_threads(o.threads);
  threads = std::clamp(threads, 1, o.journeys);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);

  double trolley_offset = 0;
  write_reference(o, world, tmp.path(), command_line, trolley_offset);

  {  // Truth profile: components per rail on the fine grid.
    Header h = Header::make(8, Domain::space, 1 / kTruthSpacing, SampleFormat::f64);
    h.set_start(world.grid.x0);
    h.set_channels({"profile_left", "profile_right", "irregularity_left", "irregularity_right",
                    "roughness_left", "roughness_right", "defects_left", "defects_right"},
                   std::vector<std::string>(8, "m"));
    h = base_header(h, o, command_line);
    write_frames(tmp.path() + "/truth/profile.rtw", h,
                 {&world.profile[0], &world.profile[1], &world.irr[0], &world.irr[1],
                  &world.rough[0], &world.rough[1], &world.defects[0], &world.defects[1]});
  }
  {
    Output out(tmp.path() + "/truth/defects.csv");
    csv_row(out, {"rail", "kind", "position", "length", "depth", "wavelength"});
    for (const auto& d : world.defect_list)
      csv_row(out, {d.rail == 0 ? "left" : "right", to_string(d.kind), format_number(d.position),
                    format_number(d.length), format_number(d.depth), format_number(d.wavelength)});
    out.commit();
  }
  {
    Output out(tmp.path() + "/truth/journeys.csv");
    csv_row(out, {"journey", "start_position", "end_position", "cruise_speed", "gnss_offset",
                  "drift_amplitude", "drift_period", "drift_phase", "speed_scale_error",
                  "cvode_steps_left", "cvode_steps_right", "lost_contact_left",
                  "lost_contact_right", "max_abs_aba_left", "max_abs_aba_right"});
    for (const auto& t : truth)
      csv_row(out, {std::to_string(t.row.journey), format_number(t.start), format_number(t.end),
                    format_number(t.cruise), format_number(t.gnss_offset),
                    format_number(t.drift_amplitude), format_number(t.drift_period),
                    format_number(t.drift_phase), format_number(t.scale_error),
                    std::to_string(t.steps[0]), std::to_string(t.steps[1]),
                    std::to_string(t.lost[0]), std::to_string(t.lost[1]),
                    format_number(t.max_abs_aba[0]), format_number(t.max_abs_aba[1])});
    out.commit();
  }
  {
    Output out(tmp.path() + "/truth/parameters.csv");
    csv_row(out, {"name", "value", "unit"});
    auto row = [&](const std::string& k, double v, const std::string& u) {
      csv_row(out, {k, format_number(v), u});
    };
    row("seed", static_cast<double>(o.seed), "-");
    row("length", o.length, "m");
    row("journeys", o.journeys, "-");
    row("rate", o.rate, "Hz");
    row("track_a_v", GermanSpectrum::of(o.track).a_v, "m rad");
    row("track_w_c", GermanSpectrum::of(o.track).w_c, "rad/m");
    row("track_w_r", GermanSpectrum::of(o.track).w_r, "rad/m");
    row("irregularity_lambda_min", kIrregularityMin, "m");
    row("irregularity_lambda_max", o.length, "m");
    row("coherence_wavelength", kCoherenceWavelength, "m");
    row("roughness_offset", o.roughness_db, "dB");
    row("truth_spacing", kTruthSpacing, "m");
    row("truth_start", world.grid.x0, "m");
    row("contact_filter_length", kContactLength, "m");
    vehicle_rows(row, vehicle, o);
    row("trolley_spacing", kTrolleySpacing, "m");
    row("trolley_noise", kTrolleyNoise, "m");
    row("trolley_offset", trolley_offset, "m");
    row("trolley_spikes_per_metre", kSpikesPerMetre, "1/m");
    row("gnss_offset_sigma", kGnssOffsetSigma, "m");
    // The accelerometer's parameters come last, so the rows above keep the layout of data sets
    // made before the IEPE sensor.
    sensor_rows(out, o);
    out.commit();
  }
  {
    Output out(tmp.path() + "/manifest.csv");
    csv_row(out,
            {"journey", "file", "direction", "speed_class", "mean_speed", "split", "duration"});
    for (const auto& t : truth)
      csv_row(out, {two_digits(t.row.journey), t.row.file, t.row.direction,
                    format_number(t.row.speed_class), format_number(t.row.mean_speed), t.row.split,
                    format_number(t.row.duration)});
    out.commit();
  }

  publish(tmp, dir);
}

}  // namespace rtw::synth
