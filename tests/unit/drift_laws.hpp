// The known position-error laws of rtw-align's drift tests (test_align_journey.cpp on one
// segment, test_align_segments.cpp on several) and the bounds within which rtw-align must follow
// each: written once so that both tests hold the method to the same cases.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <vector>

namespace rtw::test {

// The reported position's error (m) at distance s (m) along the surveyed segment.
using DriftLaw = std::function<double(double s)>;

// A random walk of the position error: steps of 1 cm per metre over 200 m, linear between them.
inline DriftLaw random_walk_drift(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 0.01);
  auto nodes = std::make_shared<std::vector<double>>(1, 0.0);
  for (int i = 0; i < 200; ++i) nodes->push_back(nodes->back() + g(rng));
  return [nodes](double s) {
    s = std::clamp(s, 0.0, static_cast<double>(nodes->size() - 1));
    const auto k = std::min<std::size_t>(static_cast<std::size_t>(s), nodes->size() - 2);
    const double f = s - static_cast<double>(k);
    return (1 - f) * (*nodes)[k] + f * (*nodes)[k + 1];
  };
}

struct DriftCase {
  const char* name;
  DriftLaw error;
  double rms_bound, max_bound;  // m: the aligned position's error must stay within these
};

// A 0.5 % scale error, a 0.2 m sine over 50 m, a random walk, and the three together.
inline const std::vector<DriftCase>& drift_cases() {
  static const std::vector<DriftCase> cases = {
      {"scale", [](double s) { return 0.005 * s; }, 0.006, 0.02},
      {"sine", [](double s) { return 0.2 * std::sin(2 * M_PI * s / 50); }, 0.02, 0.05},
      {"walk", random_walk_drift(11), 0.012, 0.06},
      {"mix",
       [walk = random_walk_drift(12)](double s) {
         return 0.005 * s + 0.1 * std::sin(2 * M_PI * s / 60) + walk(s);
       },
       0.015, 0.05},
  };
  return cases;
}

}  // namespace rtw::test
