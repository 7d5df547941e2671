// rtw-synth --line KM: one long journey along a line, in memory that does not depend on its
// length (rtw-synth(1), LONG JOURNEYS): the track tile by tile, the plan of many legs, and the
// journey of route.cpp (wheels, sensor, files block by block with every state carried), so the
// bytes do not depend on the block size or the number of threads.
#include "rtw/synth/line.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "common.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::synth {

using namespace detail;

namespace {

// Random streams of the line (apart from the segment data set's).
enum LineStream : std::uint64_t {
  kLineIrregularity = 200,  // per tile
  kLineRoughness = 202,     // + rail, per tile
  kLineDefects = 204,       // + rail, per tile
  kLinePlan = 210,
  kLineTrolley = 211,  // per segment
  kLineWhite = 220,    // + rail: the sensor's white noise
  kLineFlicker = 222,  // + rail: the IEPE sensor's 1/f noise
  kLineTone = 224,
  kLineGnss = 225
};

constexpr double kLegLength = 2250;                     // m, mean distance between stops
constexpr double kLegSpeeds[3] = {17, 25, 40};          // km/h, cruise speed classes of the legs
constexpr double kSegmentSpacing = 4000;                // m of line per surveyed segment
constexpr double kSegmentLengths[3] = {200, 500, 100};  // m
constexpr double kPassageMargin = 20;  // m before and after a segment in truth/passage_NN.rtw
constexpr double kTruthMargin = 10;    // m before and after a segment in truth/profile_NN.rtw

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

std::uint64_t tile_stream_index(std::int64_t k) {
  return static_cast<std::uint64_t>(k) ^ (std::uint64_t{1} << 63);
}

}  // namespace

// ---- The track -----------------------------------------------------------------------------

LineProfile::LineProfile(std::uint64_t seed, TrackClass track, double roughness_db)
    : seed_(seed), track_(track), roughness_db_(roughness_db) {}

double LineProfile::dx() {
  return kTruthSpacing;
}

std::int64_t LineProfile::tile_of(Eigen::Index i) {
  return floor_div(i, kStride);
}

std::vector<Defect> LineProfile::tile_defects(std::int64_t k) const {
  std::vector<Defect> all;
  const double lo = static_cast<double>(k * kStride + kOverlap) * kTruthSpacing,
               hi = static_cast<double>((k + 1) * kStride) * kTruthSpacing;
  for (int r = 0; r < 2; ++r) {
    Rng rd(seed_, kLineDefects + static_cast<std::uint64_t>(r), tile_stream_index(k));
    auto list = random_defects(r, lo + 0.3, hi - 0.3, rd);
    all.insert(all.end(), list.begin(), list.end());
  }
  return all;
}

const LineProfile::Tile& LineProfile::tile(std::int64_t k) {
  for (const auto& t : cache_)
    if (t.k == k) return t;
  // Three tiles: the two a cross-fade needs and the next; the one farthest from k goes.
  if (cache_.size() >= 3) {
    auto far = std::max_element(cache_.begin(), cache_.end(), [k](const Tile& a, const Tile& b) {
      return std::abs(a.k - k) < std::abs(b.k - k);
    });
    cache_.erase(far);
  }
  Tile t;
  t.k = k;
  const Grid g{static_cast<double>(k * kStride) * kTruthSpacing, kTruthSpacing, kTile};
  Rng ri(seed_, kLineIrregularity, tile_stream_index(k));
  auto pair = irregularity(g, GermanSpectrum::of(track_), kIrregularityMin, kLambdaMax,
                           kCoherenceWavelength, ri);
  t.irr[0] = std::move(pair.left);
  t.irr[1] = std::move(pair.right);
  const auto defects = tile_defects(k);
  for (int r = 0; r < 2; ++r) {
    Rng rr(seed_, kLineRoughness + static_cast<std::uint64_t>(r), tile_stream_index(k));
    t.rough[r] = roughness(g, roughness_db_, rr);
    std::vector<Defect> mine;
    for (const auto& d : defects)
      if (d.rail == r) mine.push_back(d);
    t.defects[r] = defect_profile(g, mine);
  }
  cache_.push_back(std::move(t));
  return cache_.back();
}

LineProfile::Point LineProfile::at(Eigen::Index i) {
  const std::int64_t k = tile_of(i);
  const Eigen::Index r = i - k * kStride;
  Point p;
  if (r < kOverlap) {
    // The cross-fade from tile k - 1 to tile k: cos^2 + sin^2 = 1 keeps the variance.
    const double theta = 0.5 * std::numbers::pi * (static_cast<double>(r) + 0.5) / kOverlap;
    const double a = std::cos(theta), b = std::sin(theta);
    const Tile& prev = tile(k - 1);
    double ip[2] = {prev.irr[0][r + kStride], prev.irr[1][r + kStride]};
    double rp[2] = {prev.rough[0][r + kStride], prev.rough[1][r + kStride]};
    const Tile& cur = tile(k);
    for (int s = 0; s < 2; ++s) {
      p.irregularity[s] = a * ip[s] + b * cur.irr[s][r];
      p.roughness[s] = a * rp[s] + b * cur.rough[s][r];
      p.defects[s] = cur.defects[s][r];
    }
  } else {
    const Tile& cur = tile(k);
    for (int s = 0; s < 2; ++s) {
      p.irregularity[s] = cur.irr[s][r];
      p.roughness[s] = cur.rough[s][r];
      p.defects[s] = cur.defects[s][r];
    }
  }
  for (int s = 0; s < 2; ++s) p.profile[s] = p.irregularity[s] + p.roughness[s] + p.defects[s];
  return p;
}

double LineProfile::profile(int rail, Eigen::Index i) {
  return at(i).profile[rail];
}

// ---- Segments, plan, motion ----------------------------------------------------------------

std::vector<LineSegment> line_segments(double line) {
  const int n = std::max(1, static_cast<int>(std::lround(line / kSegmentSpacing)));
  const double part = line / n;
  std::vector<LineSegment> out;
  for (int k = 0; k < n; ++k) {
    const double length = std::min(kSegmentLengths[k % 3], std::floor(part / 2));
    const double start = std::round((k + 0.5) * part - length / 2);
    out.push_back({k + 1, start, length});
  }
  return out;
}

LinePlan plan_line(std::uint64_t seed, double line) {
  LinePlan p;
  Rng rng(seed, kLinePlan);
  const int legs = std::max(2, static_cast<int>(std::lround(line / kLegLength)));
  const double leg = line / legs;
  for (int k = 1; k < legs; ++k) {
    p.stations.push_back(k * leg + rng.uniform(-0.2, 0.2) * leg);
    p.dwell.push_back(rng.uniform(20, 60));
  }
  p.stations.push_back(line);
  for (int k = 0; k < legs; ++k) {
    SpeedPlan s;
    const double cls = kLegSpeeds[static_cast<int>(rng.uniform(0, 3)) % 3];
    s.cruise = cls / 3.6 * std::clamp(1 + 0.02 * rng.normal(), 0.95, 1.05);
    s.fluctuation_period = rng.uniform(15, 30);
    s.phase = 2 * std::numbers::pi * rng.uniform();
    p.legs.push_back(s);
  }
  return p;
}

LineMotion::LineMotion(const LinePlan& plan, double rate)
    : plan_(plan),
      rate_(rate),
      rest_(static_cast<long>(std::ceil(SpeedPlan{}.standstill * rate))),
      driver_(plan.legs.at(0), plan.stations.at(0), rate) {}

bool LineMotion::next(double& position, double& speed) {
  if (done_) return false;
  if (!moving_ && rest_ == 0) {
    if (leg_ == plan_.legs.size()) {
      done_ = true;
      return false;
    }
    // Start the next leg from where the last one stopped.
    leg_start_ = position_;
    driver_ = Driver(plan_.legs[leg_], plan_.stations[leg_] - leg_start_, rate_);
    moving_ = true;
  }
  if (moving_) {
    const bool still_moving = driver_.step();
    position_ = leg_start_ + driver_.distance();
    position = position_, speed = driver_.speed();
    if (!still_moving) {
      moving_ = false;
      const bool last = leg_ + 1 == plan_.legs.size();
      const double dwell = last ? SpeedPlan{}.standstill : plan_.dwell[leg_];
      rest_ = static_cast<long>(std::ceil(dwell * rate_));
      ++leg_;
    }
    return true;
  }
  --rest_;
  position = position_, speed = 0;
  return true;
}

// ---- The journey ---------------------------------------------------------------------------

namespace {

// The effective input of both wheels (the profile through the contact-patch filter) on the truth
// grid over [first, first + size), indexed globally so that a value never depends on the block.
struct EffectiveWindow {
  Eigen::Index first = 0;
  std::vector<double> v[2];
  // The running mean's half window in samples, as the segment data set's.
  int half = std::max(1, static_cast<int>(std::lround(kContactLength / kTruthSpacing))) / 2;
  bool ideal = false;

  void fill(LineProfile& line, Eigen::Index i0, Eigen::Index i1) {
    const Eigen::Index n = i1 - i0, h = ideal ? 0 : half;
    std::vector<double> p[2];
    for (auto& q : p) q.resize(static_cast<std::size_t>(n + 2 * h));
    for (Eigen::Index i = 0; i < n + 2 * h; ++i) {
      const auto pt = line.at(i0 - h + i);
      p[0][static_cast<std::size_t>(i)] = pt.profile[0];
      p[1][static_cast<std::size_t>(i)] = pt.profile[1];
    }
    const double width = static_cast<double>(2 * h + 1);
    for (int r = 0; r < 2; ++r) {
      v[r].resize(static_cast<std::size_t>(n));
      for (Eigen::Index i = 0; i < n; ++i) {
        double s = 0;
        for (Eigen::Index j = 0; j <= 2 * h; ++j) s += p[r][static_cast<std::size_t>(i + j)];
        v[r][static_cast<std::size_t>(i)] = s / width;
      }
    }
    first = i0;
  }
  double value(int r, Eigen::Index i) const {
    const Eigen::Index k =
        std::clamp<Eigen::Index>(i - first, 0, static_cast<Eigen::Index>(v[r].size()) - 1);
    return v[r][static_cast<std::size_t>(k)];
  }
  // Catmull-Rom between the grid samples, as interpolate().
  double at(int r, double x) const {
    const double s = x / kTruthSpacing, f = std::floor(s), t = s - f;
    const auto i = static_cast<Eigen::Index>(f);
    const double p0 = value(r, i - 1), p1 = value(r, i), p2 = value(r, i + 1), p3 = value(r, i + 2);
    return p1 + 0.5 * t *
                    (p2 - p0 + t * (2 * p0 - 5 * p1 + 4 * p2 - p3 + t * (3 * (p1 - p2) + p3 - p0)));
  }
};

// A stream written while the journey passes a segment: its true position and speed.
struct Passage {
  LineSegment segment;
  std::unique_ptr<Output> out;
  std::unique_ptr<StreamWriter> writer;
  Eigen::Index first = -1, last = -1;
  bool closed = false;
};

struct LineTruth {
  JourneyTotals totals;
  Georeference gnss;
  double mean_speed = 0;
  struct Pass {
    int segment;
    Eigen::Index first, last;  // frames of the journey; -1 if never passed
  };
  std::vector<Pass> passages;
};

LineTruth run_line_journey(const SynthOptions& o, const Vehicle& veh, const LinePlan& plan,
                           const std::vector<LineSegment>& segments, const std::string& tmp,
                           const std::string& command_line) {
  LineTruth lt;
  LineProfile line(o.seed, o.track, o.roughness_db);
  Route route;
  route.plan = &plan;
  // Georeferencing: an offset and a drift that runs with distance (a position fused with the
  // odometer holds still at rest), so the recorded positions never decrease: slope of the drift
  // at most 0.6 * 2 pi / 200 m = 0.019. A speed scale error as in the segment journeys.
  Rng rg(o.seed, kLineGnss);
  route.gnss = draw_georeference(rg, 200, 600, true, o.ideal);
  // The vehicle's random start: wheel angles and the tone's phase.
  Rng rt(o.seed, kLineTone);
  draw_start(route, rt);
  Rng white[2] = {Rng(o.seed, kLineWhite), Rng(o.seed, kLineWhite + 1)};
  Rng flicker[2] = {Rng(o.seed, kLineFlicker), Rng(o.seed, kLineFlicker + 1)};
  for (int r = 0; r < 2; ++r) route.white[r] = &white[r], route.flicker[r] = &flicker[r];
  // The effective profile under every position of a block, with the interpolation's and the
  // filter's neighbours.
  EffectiveWindow eff;
  eff.ideal = o.ideal;
  route.prepare = [&](double lo, double hi) {
    eff.fill(line, static_cast<Eigen::Index>(std::floor(lo / kTruthSpacing)) - 4,
             static_cast<Eigen::Index>(std::floor(hi / kTruthSpacing)) + 6);
  };
  route.track = [&eff](int r, double x) { return eff.at(r, x); };
  route.rail_threads = cli::resolve_threads(o.threads) >= 2;

  std::vector<Passage> passages;
  for (const auto& s : segments) passages.push_back({s, nullptr, nullptr});
  double speed_sum = 0;
  route.truth = [&](Eigen::Index c0, Eigen::Index n, const double* xs, const double* vs) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double x = xs[i], v = vs[i];
      speed_sum += v;
      // The truth of each passage over a segment.
      for (auto& p : passages) {
        if (p.closed) continue;
        const double lo = p.segment.start - kPassageMargin,
                     hi = p.segment.start + p.segment.length + kPassageMargin;
        if (x < lo) continue;
        if (x > hi) {
          if (p.out) p.out->commit();
          p.writer.reset();
          p.out.reset();
          p.closed = true;
          continue;
        }
        if (!p.writer) {
          Header ht = Header::make(2, Domain::time, o.rate, SampleFormat::f64);
          ht.set_channels({"position", "speed"}, {"m", "m/s"});
          ht.set_start(static_cast<double>(c0 + i) / o.rate);
          ht = base_header(ht, o, command_line);
          ht.set("journey", "1");
          ht.set("segment", std::to_string(p.segment.id));
          ht.set("first_frame", std::to_string(c0 + i));
          p.out =
              std::make_unique<Output>(tmp + "/truth/passage_" + two_digits(p.segment.id) + ".rtw");
          p.writer = std::make_unique<StreamWriter>(*p.out, ht);
          p.first = c0 + i;
        }
        Frames one(1, 2);
        one << x, v;
        p.writer->write(one);
        p.last = c0 + i;
      }
    }
  };

  Output out(tmp + "/journey_01.rtw");
  StreamWriter writer(out, journey_header(o, command_line, 1, "forward", "mixed", "test"));
  lt.totals = run_route(o, veh, route, writer);
  for (auto& p : passages) {
    if (p.out) p.out->commit(), p.writer.reset(), p.out.reset();
    lt.passages.push_back({p.segment.id, p.first, p.last});
  }
  out.commit();
  lt.gnss = route.gnss;
  lt.mean_speed = lt.totals.frames ? speed_sum / static_cast<double>(lt.totals.frames) : 0;
  return lt;
}

// truth/profile_NN.rtw (the components every 0.5 mm over the segment and 10 m either side) and
// reference_NN.rtw (the trolley), both from a LineProfile of their own.
double write_segment(const SynthOptions& o, const LineSegment& s, const std::string& tmp,
                     const std::string& command_line) {
  LineProfile line(o.seed, o.track, o.roughness_db);
  const double dx = kTruthSpacing;
  {
    const auto i0 = static_cast<Eigen::Index>(std::floor((s.start - kTruthMargin) / dx));
    const auto i1 = static_cast<Eigen::Index>(std::ceil((s.start + s.length + kTruthMargin) / dx));
    Header h = Header::make(8, Domain::space, 1 / dx, SampleFormat::f64);
    h.set_start(static_cast<double>(i0) * dx);
    h.set_channels({"profile_left", "profile_right", "irregularity_left", "irregularity_right",
                    "roughness_left", "roughness_right", "defects_left", "defects_right"},
                   std::vector<std::string>(8, "m"));
    h = base_header(h, o, command_line);
    h.set("segment", std::to_string(s.id));
    Output out(tmp + "/truth/profile_" + two_digits(s.id) + ".rtw");
    StreamWriter w(out, h);
    Frames block;
    for (Eigen::Index a = i0; a <= i1; a += kBlockFrames) {
      const Eigen::Index m = std::min(kBlockFrames, i1 + 1 - a);
      block.resize(m, 8);
      for (Eigen::Index i = 0; i < m; ++i) {
        const auto p = line.at(a + i);
        block.row(i) << p.profile[0], p.profile[1], p.irregularity[0], p.irregularity[1],
            p.roughness[0], p.roughness[1], p.defects[0], p.defects[1];
      }
      w.write(block);
    }
    out.commit();
  }
  // The trolley: the profile over the segment and 1 m either side, in memory (at most 16 MB).
  const auto j0 = static_cast<Eigen::Index>(std::floor((s.start - 1) / dx));
  const auto j1 = static_cast<Eigen::Index>(std::ceil((s.start + s.length + 1) / dx));
  const Grid g{static_cast<double>(j0) * dx, dx, j1 - j0 + 1};
  Eigen::VectorXd prof[2] = {Eigen::VectorXd(g.n), Eigen::VectorXd(g.n)};
  for (Eigen::Index i = 0; i < g.n; ++i) {
    const auto p = line.at(j0 + i);
    prof[0][i] = p.profile[0], prof[1][i] = p.profile[1];
  }
  Rng rng(o.seed, kLineTrolley, static_cast<std::uint64_t>(s.id));
  const Trolley t = trolley(g, prof, s.start, s.length, o.ideal, rng);
  Header h = Header::make(2, Domain::space, 1 / kTrolleySpacing, SampleFormat::f64);
  h.set_start(s.start);
  h.set_channels({"profile_left", "profile_right"}, {"m", "m"});
  h = base_header(h, o, command_line);
  h.set("segment", std::to_string(s.id));
  write_frames(tmp + "/reference_" + two_digits(s.id) + ".rtw", h, {&t.profile[0], &t.profile[1]});
  return t.offset;
}

}  // namespace

void write_line(const SynthOptions& o, const std::string& dir_in, const std::string& command_line) {
  validate(o);
  const std::string dir = output_folder(dir_in);
  TempDir tmp(dir);
  make_truth_folder(tmp, dir);

  const double length = *o.line * 1000;
  const Vehicle vehicle = make_vehicle(o);
  const LinePlan plan = plan_line(o.seed, length);
  const auto segments = line_segments(length);

  std::vector<double> trolley_offset;
  for (const auto& s : segments)
    trolley_offset.push_back(write_segment(o, s, tmp.path(), command_line));
  const LineTruth lt = run_line_journey(o, vehicle, plan, segments, tmp.path(), command_line);
  const double duration = static_cast<double>(lt.totals.frames) / o.rate;

  {
    Output out(tmp.path() + "/segments.csv");
    csv_row(out, {"segment", "file", "start", "end", "length", "trolley_offset"});
    for (std::size_t k = 0; k < segments.size(); ++k) {
      const auto& s = segments[k];
      csv_row(out, {two_digits(s.id), "reference_" + two_digits(s.id) + ".rtw",
                    format_number(s.start), format_number(s.start + s.length),
                    format_number(s.length), format_number(trolley_offset[k])});
    }
    out.commit();
  }
  {
    // The stops: where the journey stood still and for how long (the plan's dwell).
    Output out(tmp.path() + "/truth/stations.csv");
    csv_row(out, {"station", "target_position", "dwell", "cruise_speed_before"});
    for (std::size_t k = 0; k < plan.stations.size(); ++k)
      csv_row(out, {std::to_string(k + 1), format_number(plan.stations[k]),
                    format_number(k < plan.dwell.size() ? plan.dwell[k] : SpeedPlan{}.standstill),
                    format_number(plan.legs[k].cruise)});
    out.commit();
  }
  {
    LineProfile line(o.seed, o.track, o.roughness_db);
    const std::int64_t k1 = LineProfile::tile_of(
        static_cast<Eigen::Index>(std::ceil(lt.totals.end / kTruthSpacing)) + 1);
    std::vector<Defect> defects;
    for (std::int64_t k = 0; k <= k1; ++k)
      for (const auto& d : line.tile_defects(k)) defects.push_back(d);
    write_defects(tmp.path() + "/truth/defects.csv", defects);
  }
  const JourneyRow journey{1, 0, lt.mean_speed, lt.gnss, lt.totals};
  write_journeys(tmp.path() + "/truth/journeys.csv", "mean_speed", "drift_wavelength", {journey});
  {
    Output out(tmp.path() + "/truth/passages.csv");
    csv_row(out, {"segment", "file", "first_frame", "last_frame", "start_time", "end_time"});
    for (const auto& p : lt.passages) {
      if (p.first < 0) continue;
      csv_row(out, {two_digits(p.segment), "truth/passage_" + two_digits(p.segment) + ".rtw",
                    std::to_string(p.first), std::to_string(p.last),
                    format_number(static_cast<double>(p.first) / o.rate),
                    format_number(static_cast<double>(p.last) / o.rate)});
    }
    out.commit();
  }
  write_parameters(
      tmp.path() + "/truth/parameters.csv", o, vehicle, {{"line", length, "m"}},
      LineProfile::kLambdaMax,
      {{"tile_length", static_cast<double>(LineProfile::kTile) * kTruthSpacing, "m"},
       {"tile_overlap", static_cast<double>(LineProfile::kOverlap) * kTruthSpacing, "m"}},
      std::nullopt);
  write_sensor(tmp.path() + "/sensor.txt", o);
  write_manifest(tmp.path() + "/manifest.csv",
                 {{1, "journey_01.rtw", "forward", "test", "mixed", lt.mean_speed, duration}});
  publish(tmp, dir);
}

}  // namespace rtw::synth
