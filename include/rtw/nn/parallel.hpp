// The seeded random generator of the nn concern, whose sequence is fixed by the code, not the
// library. (The parallel loop that shared this header is rtw/parallel.hpp now, for every
// concern; the header keeps its name for the code that includes it.)
#pragma once

#include <cstdint>

namespace rtw::nn {

// splitmix64.
inline std::uint64_t next_random(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Uniform in [0, 1).
inline double uniform01(std::uint64_t& state) {
  return static_cast<double>(next_random(state) >> 11) * 0x1.0p-53;
}

}  // namespace rtw::nn
