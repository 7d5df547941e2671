// Exact medians by histogram refinement over repeated passes (include/rtw/stats/select.hpp).
#include "rtw/stats/select.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace rtw::stats {
namespace {

thread_local int last_passes = 0;

constexpr int kBinBits = 16;
constexpr std::size_t kBins = std::size_t{1} << kBinBits;
constexpr std::uint64_t kSign = std::uint64_t{1} << 63;

// Doubles to unsigned keys in the same order (IEEE 754: flip all bits of a negative number, the
// sign bit of a positive one). -0 sorts just below +0; they compare equal as doubles.
std::uint64_t key_of(double v) {
  const auto b = std::bit_cast<std::uint64_t>(v);
  return (b & kSign) ? ~b : b | kSign;
}
double value_of(std::uint64_t k) {
  return std::bit_cast<double>((k & kSign) ? k & ~kSign : ~k);
}

struct Series {
  bool done = false;
  double result = std::numeric_limits<double>::quiet_NaN();
  int bits = 0;              // key bits fixed so far (the prefix)
  std::uint64_t prefix = 0;  // those bits
  std::uint64_t rank = 0;    // rank wanted among the values with the prefix
  std::uint64_t inside = 0;  // values with the prefix
  std::vector<std::uint64_t> hist;
  std::vector<double> gathered;
  bool gathering = false;
};

bool has_prefix(std::uint64_t key, const Series& s) {
  return s.bits == 0 || (key >> (64 - s.bits)) == s.prefix;
}

}  // namespace

int exact_medians_passes() {
  return last_passes;
}

std::vector<double> exact_medians(std::size_t series, const SelectPass& pass, std::size_t collect) {
  std::vector<Series> st(series);
  for (auto& s : st) s.hist.assign(kBins, 0);
  last_passes = 0;
  bool first = true;
  for (;;) {
    // Each series still open either counts the next 16 bits of its prefix's values or gathers
    // them.
    bool open = false;
    for (auto& s : st) {
      if (s.done) continue;
      open = true;
      s.gathering = !first && s.inside <= collect;
      if (s.gathering) {
        s.hist = {};
        s.gathered.clear();
        s.gathered.reserve(static_cast<std::size_t>(s.inside));
      } else {
        s.hist.assign(kBins, 0);
      }
    }
    if (!open) break;
    ++last_passes;
    pass([&](std::size_t k, const double* v, std::size_t n) {
      Series& s = st[k];
      if (s.done) return;
      if (s.gathering) {
        for (std::size_t i = 0; i < n; ++i)
          if (std::isfinite(v[i]) && has_prefix(key_of(v[i]), s)) s.gathered.push_back(v[i]);
        return;
      }
      const int down = 64 - s.bits - kBinBits;
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(v[i])) continue;
        const std::uint64_t key = key_of(v[i]);
        if (has_prefix(key, s)) ++s.hist[(key >> down) & (kBins - 1)];
      }
    });
    for (auto& s : st) {
      if (s.done) continue;
      if (s.gathering) {
        auto mid = s.gathered.begin() + static_cast<std::ptrdiff_t>(s.rank);
        std::nth_element(s.gathered.begin(), mid, s.gathered.end());
        s.result = *mid;
        s.done = true;
        s.gathered = {};
        continue;
      }
      if (first) {
        std::uint64_t total = 0;
        for (auto c : s.hist) total += c;
        if (total == 0) {
          s.done = true;
          s.hist = {};
          continue;
        }
        s.rank = total / 2;
      }
      std::size_t bin = 0;
      std::uint64_t below = 0;
      while (below + s.hist[bin] <= s.rank) below += s.hist[bin++];
      s.prefix = (s.prefix << kBinBits) | bin;
      s.bits += kBinBits;
      s.rank -= below;
      s.inside = s.hist[bin];
      if (s.bits == 64) {  // one key: every value in the bin is this one
        s.result = value_of(s.prefix);
        s.done = true;
        s.hist = {};
      }
    }
    first = false;
  }
  std::vector<double> out;
  for (const auto& s : st) out.push_back(s.result);
  return out;
}

}  // namespace rtw::stats
