// Small deterministic helpers of the nn concern: a static-partition parallel loop over a
// persistent pool of std::threads (persistent, so per-thread scratch buffers survive between
// batches) and a seeded random generator whose sequence is fixed by the code, not the library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

namespace rtw::nn {

// Runs fn(i) for i in [0, n) on up to `threads` threads: thread t takes i = t, t + threads, ...
// Results must go to slot i, so the outcome does not depend on scheduling. The first exception
// is rethrown. Not reentrant: fn must not call parallel_for.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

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
