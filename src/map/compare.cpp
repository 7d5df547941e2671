// What changed between two maps (rtw/map/map.hpp, compare): the difference, its running means
// at the lengths of the changes looked for, scored against their own robust noise.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rtw/convert/csv.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/map/map.hpp"

namespace rtw::map {
namespace {

// Fewest shared grid points two maps are compared over (2 m at the default 2 mm).
constexpr Eigen::Index kMinCompared = 1000;
// The median absolute deviation of a Gaussian times this is its SD.
constexpr double kMadToSd = 1.482602218505602;

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The centred running mean of d over m points where all m are valid (NaN elsewhere).
Eigen::VectorXd running_mean(const Eigen::VectorXd& d, const Eigen::VectorXd& valid,
                             Eigen::Index m) {
  const Eigen::Index n = d.size();
  Eigen::VectorXd sum(n + 1), count(n + 1);
  sum[0] = count[0] = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    sum[i + 1] = sum[i] + d[i], count[i + 1] = count[i] + valid[i];
  Eigen::VectorXd mean = Eigen::VectorXd::Constant(n, std::nan(""));
  for (Eigen::Index i = 0; i + m <= n; ++i)
    if (count[i + m] - count[i] == static_cast<double>(m))
      mean[i + m / 2] = (sum[i + m] - sum[i]) / static_cast<double>(m);
  return mean;
}

// 1.4826 x the median absolute deviation of the finite values about their median.
double robust_sd(const Eigen::VectorXd& x) {
  std::vector<double> v;
  for (double e : x)
    if (std::isfinite(e)) v.push_back(e);
  if (v.size() < 16) return std::nan("");
  const double mid = median(v);
  for (double& e : v) e = std::abs(e - mid);
  return kMadToSd * median(v);
}

// One change per place, the strongest: a weaker detection is dropped where a stronger one of
// the same sign lies within the longer of their lengths (one change seen at several lengths),
// or one of the opposite sign within that plus half the high-pass wavelength (the high-pass's
// side lobe beside a change).
std::vector<Change> merged(std::vector<Change> found, double highpass) {
  std::sort(found.begin(), found.end(),
            [](const Change& a, const Change& b) { return a.score > b.score; });
  std::vector<Change> kept;
  for (const Change& f : found) {
    const bool covered = std::any_of(kept.begin(), kept.end(), [&](const Change& k) {
      const double reach = std::max(f.length, k.length) +
                           ((f.depth_change > 0) != (k.depth_change > 0) ? highpass / 2 : 0);
      return std::abs(f.position - k.position) <= reach;
    });
    if (!covered) kept.push_back(f);
  }
  std::sort(kept.begin(), kept.end(),
            [](const Change& a, const Change& b) { return a.position < b.position; });
  return kept;
}

}  // namespace

Comparison compare(const GridPass& before, const GridPass& after, double h,
                   const CompareOptions& o) {
  const Eigen::Index lo = std::max(before.first, after.first),
                     hi = std::min(before.last(), after.last());
  if (hi - lo + 1 < kMinCompared)
    throw DataError("the maps share " + format_number(std::max<double>(0, hi - lo + 1) * h) +
                    " m, too little to compare");
  const Eigen::Index n = hi - lo + 1;
  Comparison c{.first = lo};
  c.difference.resize(n), c.sd.resize(n), c.valid.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = lo + i - after.first, b = lo + i - before.first;
    c.valid[i] = std::min(after.valid[a], before.valid[b]);
    c.difference[i] = c.valid[i] != 0 ? after.z[a] - before.z[b] : 0;
    const double sa = after.sd.size() ? after.sd[a] : 0, sb = before.sd.size() ? before.sd[b] : 0;
    c.sd[i] = std::sqrt(sa * sa + sb * sb);
  }
  // Long waves differ between dates by what registration and drift leave, not by the rail.
  const dsp::Sos high =
      dsp::design_butterworth(2, dsp::BandType::highpass, {1.0 / o.highpass}, 1.0 / h);
  c.difference = dsp::filtfilt(high, c.difference);
  // Within one high-pass wavelength of an end or of an invalid point the filter has not
  // settled: those points are not valid (a step there would be a change).
  const auto settle = static_cast<Eigen::Index>(std::ceil(o.highpass / h));
  Eigen::VectorXd settled = c.valid;
  for (Eigen::Index i = 0; i < n; ++i)
    if (c.valid[i] == 0 || i == 0 || i == n - 1)
      settled
          .segment(std::max<Eigen::Index>(0, i - settle),
                   std::min(n, i + settle + 1) - std::max<Eigen::Index>(0, i - settle))
          .setZero();
  c.valid = settled;
  c.difference = c.difference.cwiseProduct(c.valid);
  // The maps' SDs, relative to their median, scale the noise along the track: fewer passes
  // (a map's ends) or a worse estimate make a larger difference that is no change.
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n);
  {
    std::vector<double> sds;
    for (Eigen::Index i = 0; i < n; ++i)
      if (c.valid[i] != 0 && c.sd[i] > 0) sds.push_back(c.sd[i]);
    if (sds.size() > 16) {
      const double mid = median(sds);
      for (Eigen::Index i = 0; i < n; ++i)
        if (c.sd[i] > 0) scale[i] = c.sd[i] / mid;
    }
  }
  Eigen::VectorXd best = Eigen::VectorXd::Zero(n), best_mean = best, finest;
  std::vector<double> best_length(static_cast<std::size_t>(n), 0);
  std::vector<double> lengths = o.lengths;
  std::sort(lengths.begin(), lengths.end());
  for (double length : lengths) {
    const auto m = std::max<Eigen::Index>(1, std::llround(length / h));
    const Eigen::VectorXd mean = running_mean(c.difference, c.valid, m);
    if (!finest.size()) finest = mean;
    const Eigen::VectorXd local = running_mean(scale, c.valid, m);
    const double noise = robust_sd(mean.cwiseQuotient(local));
    c.noise.push_back(noise);
    if (!(noise > 0)) continue;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double score = std::abs(mean[i]) / (noise * local[i]);
      if (std::isfinite(score) && score > best[i])
        best[i] = score, best_mean[i] = mean[i], best_length[static_cast<std::size_t>(i)] = length;
    }
  }
  // Each run of points above the threshold is one change, at its highest score.
  for (Eigen::Index i = 0; i < n;) {
    if (best[i] <= o.threshold) {
      ++i;
      continue;
    }
    Eigen::Index top = i;
    for (; i < n && best[i] > o.threshold; ++i)
      if (best[i] > best[top]) top = i;
    const double length = best_length[static_cast<std::size_t>(top)];
    const auto m = std::max<Eigen::Index>(1, std::llround(length / h));
    const Eigen::Index from = std::max<Eigen::Index>(0, top - m / 2), count = std::min(m, n - from);
    // The depth: the extreme of the finest running mean over the change, of its sign (the
    // mean over the whole length is a shape's mean, half a cusp's depth).
    const double sign = best_mean[top] < 0 ? -1 : 1;
    double peak = best_mean[top];
    for (Eigen::Index k = from; k < from + count; ++k)
      if (std::isfinite(finest[k]) && sign * finest[k] > sign * peak) peak = finest[k];
    c.changes.push_back({.position = static_cast<double>(lo + top) * h,
                         .length = length,
                         .depth_change = -peak,
                         .score = best[top],
                         .sd = c.sd.segment(from, count).mean()});
  }
  c.changes = merged(std::move(c.changes), o.highpass);
  std::erase_if(c.changes, [&](const Change& x) { return std::abs(x.depth_change) < o.min_depth; });
  return c;
}

std::string changes_csv(const std::vector<Change>& changes) {
  std::string out =
      csv_line(std::vector<std::string>{"position", "length", "depth_change", "score", "sd"});
  auto rounded = [](double v, int decimals) {  // as rtw-defects(1) writes its list
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return std::string(buf);
  };
  for (const auto& c : changes)
    out += csv_line(std::vector<std::string>{rounded(c.position, 3), rounded(c.length, 3),
                                             rounded(c.depth_change, 7), rounded(c.score, 1),
                                             rounded(c.sd, 7)});
  return out;
}

}  // namespace rtw::map
