// rtw-synth --line KM: one long journey along a line of many kilometres, with stops, speed
// changes and the trolley reference on a few surveyed segments, generated in memory that does not
// depend on the journey's length (rtw-synth(1), LONG JOURNEYS). The track is made tile by tile,
// the vehicle integrated and the sensor run in blocks with their states carried, and every file
// written block by block through the one StreamWriter.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "rtw/synth/synth.hpp"

namespace rtw::synth {

// The rail profile of a line, both rails, on the truth grid x = i dx (dx = 0.5 mm, i any integer),
// made tile by tile: tile k covers the samples [k S, k S + N) (N = 2^18, 131 m), and consecutive
// tiles overlap by O = 2^16 samples (32.8 m), where they are cross-faded with the
// power-complementary weights cos and sin of a quarter period, so the variance of the
// independent tiles is kept. Each tile is today's random-phase synthesis (irregularity and
// roughness, same spectra, phases from the stream (seed, tile)); the defects of a tile lie in the
// part it does not share, [k S + O, (k + 1) S). Only the few tiles near the last request are held.
class LineProfile {
 public:
  static constexpr Eigen::Index kTile = Eigen::Index{1} << 18;
  static constexpr Eigen::Index kOverlap = Eigen::Index{1} << 16;
  static constexpr Eigen::Index kStride = kTile - kOverlap;
  static constexpr double kLambdaMax =
      100;  // m, longest irregularity wavelength, as in the default

  LineProfile(std::uint64_t seed, TrackClass track, double roughness_db);
  static double dx();
  struct Point {
    double profile[2], irregularity[2], roughness[2], defects[2];  // m, left and right
  };
  Point at(Eigen::Index i);
  double profile(int rail, Eigen::Index i);
  // The defects of tile k (cheap: no synthesis), both rails, by position.
  std::vector<Defect> tile_defects(std::int64_t k) const;
  static std::int64_t tile_of(Eigen::Index i);

 private:
  struct Tile {
    std::int64_t k = 0;
    Eigen::VectorXd irr[2], rough[2], defects[2];
  };
  const Tile& tile(std::int64_t k);
  std::uint64_t seed_;
  TrackClass track_;
  double roughness_db_;
  std::vector<Tile> cache_;
};

// A surveyed segment of the line: the trolley measured [start, start + length] (m).
struct LineSegment {
  int id = 0;
  double start = 0, length = 0;
};
// K = max(1, round(line / 4 km)) segments, segment k (from 1) centred in the k-th of K equal
// parts of the line, 200, 500, 100, 200, ... m long (at most half its part), its start rounded
// to the metre.
std::vector<LineSegment> line_segments(double line_length);

// The journey's plan: it stops at every station (the last is the line's end) and dwells there;
// leg k (from the previous stop to station k) has its own cruise speed.
struct LinePlan {
  std::vector<double> stations;  // m, increasing; the last is the line's end
  std::vector<double> dwell;     // s at each intermediate station
  std::vector<SpeedPlan> legs;
};
LinePlan plan_line(std::uint64_t seed, double line_length);

// The true motion along the plan, one sample at a time: 0.5 s at rest at 0, the legs with
// their stops, 0.5 s at rest at the end. Positions never decrease.
class LineMotion {
 public:
  LineMotion(const LinePlan& plan, double rate);
  // The next sample's true position (m) and speed (m/s); false after the last.
  bool next(double& position, double& speed);

 private:
  const LinePlan& plan_;
  double rate_;
  std::size_t leg_ = 0;
  long rest_ = 0;  // samples left at rest before the next leg (or the end)
  bool moving_ = false, done_ = false;
  double leg_start_ = 0, position_ = 0;
  Driver driver_;
};

// Writes the long-journey data set into dir (rtw-synth(1), LONG JOURNEYS), like write_dataset.
void write_line(const SynthOptions& o, const std::string& dir, const std::string& command_line);

}  // namespace rtw::synth
