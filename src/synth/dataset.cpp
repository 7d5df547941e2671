// The data set of rtw-synth(1): track, vehicle, journeys, trolley, truth, written atomically.
#include <algorithm>
#include <atomic>
#include <cmath>

#include "common.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/io/io.hpp"
#include "rtw/parallel.hpp"
#include "rtw/stream/stream.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::synth::detail {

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
  JourneyRow journey;
};

// The samples of a plan's motion, counted by running it.
Eigen::Index count_samples(const LinePlan& plan, double rate) {
  LineMotion motion(plan, rate);
  Eigen::Index n = 0;
  for (double d, v; motion.next(d, v);) ++n;
  return n;
}

// Journey j over the segment: the line's journey on a plan of one leg, from rest before the
// segment to rest beyond it, forward or backward.
JourneyTruth run_journey(const SynthOptions& o, const World& w, const Vehicle& veh, int j,
                         const std::string& split, const std::string& tmp,
                         const std::string& command_line) {
  Rng rng(o.seed, kJourney, static_cast<std::uint64_t>(j));
  const bool forward = j % 2 == 0;
  const double speed_class = kSpeedClasses[(j / 2) % 3];
  SpeedPlan leg;
  leg.cruise = speed_class / 3.6 * std::clamp(1 + 0.02 * rng.normal(), 0.95, 1.05);
  leg.fluctuation_period = rng.uniform(15, 30);
  leg.phase = 2 * kPi * rng.uniform();
  const double run_in = run_in_distance(leg), run_out = run_out_distance(leg);
  const LinePlan plan{{run_in + o.length + run_out}, {}, {leg}};
  Route route;
  route.plan = &plan;
  route.dir = forward ? 1.0 : -1.0;
  route.x_start = forward ? -run_in : o.length + run_in;
  draw_start(route, rng);
  // The journey's one stream gives, after the start, rail 0's sensor noise (one normal per
  // sample), then rail 1's, then the georeferencing (the order that defines the data set's
  // bytes): each starts from a copy of the stream advanced past the draws before it.
  const Eigen::Index n = count_samples(plan, o.rate);
  Rng white[2] = {rng, rng};
  for (Eigen::Index i = 0; i < n; ++i) white[1].normal();
  Rng after = white[1];
  for (Eigen::Index i = 0; i < n; ++i) after.normal();
  route.gnss = draw_georeference(after, 40, 120, false, o.ideal);
  Rng flicker[2] = {Rng(o.seed, kSensorFlicker, static_cast<std::uint64_t>(j)),
                    Rng(o.seed, kSensorFlicker + 1, static_cast<std::uint64_t>(j))};
  for (int r = 0; r < 2; ++r) route.white[r] = &white[r], route.flicker[r] = &flicker[r];
  route.track = [&w](int r, double x) { return interpolate(w.grid, w.effective[r], x); };

  const int id = j + 1;
  const std::string name = "journey_" + two_digits(id) + ".rtw";
  Output out(tmp + "/" + name);
  StreamWriter writer(out, journey_header(o, command_line, id, forward ? "forward" : "backward",
                                          format_number(speed_class) + " km/h", split));
  Header ht = Header::make(2, Domain::time, o.rate, SampleFormat::f64);
  ht.set_channels({"position", "speed"}, {"m", "m/s"});
  ht = base_header(ht, o, command_line);
  ht.set("journey", std::to_string(id));
  Output truth_out(tmp + "/truth/" + name);
  StreamWriter truth(truth_out, ht);
  // The true positions and speeds, and the mean speed over the segment.
  double vsum = 0;
  long vn = 0;
  Frames block;
  route.truth = [&](Eigen::Index, Eigen::Index m, const double* x, const double* v) {
    block.resize(m, 2);
    for (Eigen::Index i = 0; i < m; ++i) {
      block(i, 0) = x[i], block(i, 1) = v[i];
      if (x[i] >= 0 && x[i] <= o.length) vsum += v[i], ++vn;
    }
    truth.write(block);
  };
  JourneyTruth jt;
  jt.journey.totals = run_route(o, veh, route, writer);
  out.commit();
  truth_out.commit();

  const auto frames = static_cast<double>(jt.journey.totals.frames);
  jt.row = {id,
            name,
            forward ? "forward" : "backward",
            split,
            format_number(speed_class),
            vn ? vsum / static_cast<double>(vn) : 0.0,
            frames / o.rate};
  jt.journey.id = id;
  jt.journey.start = route.x_start;
  jt.journey.speed = leg.cruise;
  jt.journey.gnss = route.gnss;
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
  const std::string dir = output_folder(dir_in);
  TempDir tmp(dir);
  make_truth_folder(tmp, dir);

  const World world = make_world(o);
  const Vehicle vehicle = make_vehicle(o);
  const auto split = split_journeys(o.journeys, o.seed);

  std::vector<JourneyTruth> truth(static_cast<std::size_t>(o.journeys));
  std::atomic<bool> failed{false};  // one failed journey fails the set: skip the rest
  parallel_queue(static_cast<std::size_t>(o.journeys),
                 std::clamp(cli::resolve_threads(o.threads), 1, o.journeys),
                 [&](std::size_t j, std::size_t) {
                   if (failed) return;
                   try {
                     truth[j] = run_journey(o, world, vehicle, static_cast<int>(j), split[j],
                                            tmp.path(), command_line);
                   } catch (...) {
                     failed = true;
                     throw;
                   }
                 });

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
  write_defects(tmp.path() + "/truth/defects.csv", world.defect_list);
  std::vector<JourneyRow> journeys;
  std::vector<ManifestRow> manifest;
  for (const auto& t : truth) journeys.push_back(t.journey), manifest.push_back(t.row);
  write_journeys(tmp.path() + "/truth/journeys.csv", "cruise_speed", "drift_period", journeys);
  write_parameters(tmp.path() + "/truth/parameters.csv", o, vehicle,
                   {{"length", o.length, "m"}, {"journeys", static_cast<double>(o.journeys), "-"}},
                   o.length, {{"truth_start", world.grid.x0, "m"}}, trolley_offset);
  write_sensor(tmp.path() + "/sensor.txt", o);
  write_manifest(tmp.path() + "/manifest.csv", manifest);

  publish(tmp, dir);
}

}  // namespace rtw::synth
