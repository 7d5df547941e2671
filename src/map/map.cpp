// rtw-map's steps (rtw/map/map.hpp): passes onto one grid, registered to the first, fused per
// wavelength band by inverse-variance weights from the passes' mutual differences.
#include "rtw/map/map.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "rtw/align/xcorr.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"

namespace rtw::map {
namespace {

// Fewest grid samples two passes must share for a difference (2 m at the default 2 mm).
constexpr Eigen::Index kMinShared = 1000;
// Order of the band split's low-passes (forwards and backwards: twice that in magnitude). The
// bands sum to the pass, but their error variances add up to less than the pass's: a band's
// share of a crossover is |G|^2 < G. fuse() scales each pass's band variances to its whole
// variance (measured on the whole pass the same way), so that the SD stays the error's.
constexpr int kBandOrder = 4;

// v at fractional index u (linear; u within [0, size - 1]).
double at(const Eigen::VectorXd& v, double u) {
  const auto i =
      std::clamp<Eigen::Index>(static_cast<Eigen::Index>(std::floor(u)), 0, v.size() - 2);
  const double f = u - static_cast<double>(i);
  return v[i] + f * (v[i + 1] - v[i]);
}

// The pass with its invalid samples bridged linearly from the valid ones beside them (held at
// the ends), so that a filter does not ring at a step to zero.
Eigen::VectorXd bridged(const GridPass& p) {
  Eigen::VectorXd z = p.z;
  Eigen::Index last_valid = -1;
  for (Eigen::Index i = 0; i <= z.size(); ++i) {
    if (i < z.size() && p.valid[i] == 0) continue;
    const Eigen::Index gap = i - last_valid - 1;
    if (gap > 0) {
      const double a = last_valid >= 0 ? z[last_valid] : (i < z.size() ? z[i] : 0);
      const double b = i < z.size() ? z[i] : a;
      for (Eigen::Index k = 1; k <= gap; ++k)
        z[last_valid + k] = a + (b - a) * static_cast<double>(k) / static_cast<double>(gap + 1);
    }
    last_valid = i;
  }
  return z;
}

// The pass split into the bands of `edges` (decreasing wavelengths): complementary, so the
// bands sum to the (bridged) pass exactly.
std::vector<Eigen::VectorXd> split(const GridPass& p, const std::vector<double>& edges,
                                   double spacing) {
  const Eigen::VectorXd z = bridged(p);
  std::vector<Eigen::VectorXd> bands;
  Eigen::VectorXd below = Eigen::VectorXd::Zero(z.size());  // the longer wavelengths so far
  for (double edge : edges) {
    const dsp::Sos low =
        dsp::design_butterworth(kBandOrder, dsp::BandType::lowpass, {1.0 / edge}, 1.0 / spacing);
    Eigen::VectorXd longer = dsp::filtfilt(low, z);
    bands.push_back(longer - below);
    below = std::move(longer);
  }
  bands.push_back(z - below);
  return bands;
}

// The independent error variance of each pass in one band, from the mean square differences of
// every pair that shares kMinShared valid samples: d_ab = s_a^2 + s_b^2, solved by least squares
// (minimum norm: two passes share d equally). NaN for a pass that shares with no other.
Eigen::VectorXd band_variances(const std::vector<const GridPass*>& passes,
                               const std::vector<const Eigen::VectorXd*>& band) {
  const auto n = static_cast<Eigen::Index>(passes.size());
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> d;
  std::vector<bool> paired(passes.size(), false);
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = a + 1; b < n; ++b) {
      const GridPass &pa = *passes[a], &pb = *passes[b];
      const Eigen::Index lo = std::max(pa.first, pb.first), hi = std::min(pa.last(), pb.last());
      double sum = 0;
      Eigen::Index count = 0;
      for (Eigen::Index k = lo; k <= hi; ++k) {
        if (pa.valid[k - pa.first] == 0 || pb.valid[k - pb.first] == 0) continue;
        const double e = (*band[a])[k - pa.first] - (*band[b])[k - pb.first];
        sum += e * e, ++count;
      }
      if (count < kMinShared) continue;
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
      row[a] = row[b] = 1;
      rows.push_back(row), d.push_back(sum / static_cast<double>(count));
      paired[a] = paired[b] = true;
    }
  Eigen::VectorXd var = Eigen::VectorXd::Constant(n, std::nan(""));
  if (rows.empty()) return var;
  Eigen::MatrixXd A(static_cast<Eigen::Index>(rows.size()), n);
  for (std::size_t r = 0; r < rows.size(); ++r) A.row(static_cast<Eigen::Index>(r)) = rows[r];
  const Eigen::VectorXd rhs = Eigen::Map<const Eigen::VectorXd>(d.data(), A.rows());
  // Each pair weighted by 1 / d: a mean square has an error in proportion to itself, so the
  // small differences, which alone say how good the best passes are, are fitted as closely.
  const Eigen::VectorXd inv = rhs.cwiseInverse();
  const Eigen::VectorXd s = (inv.asDiagonal() * A)
                                .completeOrthogonalDecomposition()
                                .solve(Eigen::VectorXd::Ones(A.rows()));
  // A variance the solution puts at or below zero (a pass far better than the others) is held
  // at a small fraction of the smallest difference, so that its weight stays finite.
  const double floor = 1e-3 * rhs.minCoeff();
  for (Eigen::Index i = 0; i < n; ++i)
    if (paired[static_cast<std::size_t>(i)]) var[i] = std::max(s[i], floor);
  return var;
}

}  // namespace

GridPass to_grid(const Signal& s, const std::string& source, const MapOptions& o) {
  const condition::TrackProfile t = condition::track_profile(s, o.channel, o.track);
  const double h = o.track.spacing;
  GridPass p;
  p.source = source;
  p.first = static_cast<Eigen::Index>(std::ceil(t.start / h - 1e-9));
  const auto last = static_cast<Eigen::Index>(std::floor(t.end() / h + 1e-9));
  if (t.z.size() < 2 || last - p.first + 1 < 64)
    throw DataError("too short to map: " + format_number(t.end() - t.start) + " m");
  const Eigen::Index n = last - p.first + 1;
  std::optional<condition::TrackProfile> sd;
  if (auto c = stage::sd_column(s.header, s.header.channel_index(o.channel)))
    sd = condition::track_profile(s, s.header.names()[static_cast<std::size_t>(*c)], o.track);
  p.z.resize(n), p.valid.setOnes(n);
  if (sd) p.sd.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double u = std::clamp((static_cast<double>(p.first + i) * h - t.start) / t.spacing, 0.0,
                                static_cast<double>(t.z.size() - 1));
    p.z[i] = at(t.z, u);
    if (t.valid.size()) {
      const auto k = std::min<Eigen::Index>(static_cast<Eigen::Index>(u), t.z.size() - 2);
      p.valid[i] = std::min(t.valid[k], t.valid[k + 1]);
    }
    if (sd) p.sd[i] = std::max(0.0, at(sd->z, u));
  }
  return p;
}

void register_pass(const GridPass& reference, GridPass& pass, double h, const MapOptions& o,
                   PassReport& r) {
  r.mode = "rigid";
  const Eigen::Index lo = std::max(reference.first, pass.first),
                     hi = std::min(reference.last(), pass.last());
  const auto max_lag = static_cast<int>(std::ceil(o.max_shift / h));
  if (hi - lo + 1 < 4 * static_cast<Eigen::Index>(max_lag) + kMinShared) {
    r.status = "left out";
    r.reason = "shares " +
               format_number(std::max<double>(0, static_cast<double>(hi - lo + 1)) * h) +
               " m with the first pass, too little to register";
    return;
  }
  const dsp::Sos band = dsp::design_butterworth(
      2, dsp::BandType::bandpass, {1.0 / o.wavelength_max, 1.0 / o.wavelength_min}, 1.0 / h);
  const Eigen::VectorXd rb = dsp::filtfilt(band, bridged(reference)),
                        pb = dsp::filtfilt(band, bridged(pass));
  const Eigen::Index n = hi - lo + 1;
  const align::Shift shift = align::estimate_shift({pb.segment(lo - pass.first, n)},
                                                   {rb.segment(lo - reference.first, n)}, max_lag);
  r.shift_m = shift.lag * h, r.peak = shift.peak, r.confidence = shift.confidence;
  // Two estimates of one rail correlate far better than a window of ABA with a trolley
  // profile: the drift windows' least peak (0.3) is a low bar for a whole pass.
  if (shift.at_limit || shift.confidence < align::kLowConfidence || shift.peak < o.drift.min_peak) {
    r.status = "left out";
    r.reason = shift.at_limit ? "the best shift lies at the --max-shift limit"
                              : "does not correlate clearly with the first pass (peak " +
                                    format_number(shift.peak) + ", confidence " +
                                    format_number(shift.confidence) + ")";
    return;
  }
  align::DriftCurve curve{.start = 0, .spacing = 1, .values = {r.shift_m}};
  const align::DriftResult drift =
      align::estimate_drift({pb}, static_cast<double>(pass.first) * h, {rb},
                            static_cast<double>(reference.first) * h, h, r.shift_m, o.drift);
  if (drift.resolved) curve = drift.curve, r.mode = "drift";
  // The pass at the map's positions y: its own position x solves x - c(x) = y.
  auto own = [&](double y) {
    double x = y + curve(y);
    return y + curve(x);
  };
  const double x0 = static_cast<double>(pass.first) * h, x1 = static_cast<double>(pass.last()) * h;
  const auto first = static_cast<Eigen::Index>(std::ceil((x0 - curve(x0)) / h));
  const auto last = static_cast<Eigen::Index>(std::floor((x1 - curve(x1)) / h));
  GridPass out{.source = pass.source, .first = first};
  const Eigen::Index m = last - first + 1;
  out.z.resize(m), out.valid.resize(m);
  if (pass.sd.size()) out.sd.resize(m);
  double sum = 0, sum2 = 0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const double y = static_cast<double>(first + i) * h, x = own(y);
    const double u = std::clamp(x / h - static_cast<double>(pass.first), 0.0,
                                static_cast<double>(pass.z.size() - 1));
    out.z[i] = at(pass.z, u);
    const auto k = std::min<Eigen::Index>(static_cast<Eigen::Index>(u), pass.z.size() - 2);
    out.valid[i] = std::min(pass.valid[k], pass.valid[k + 1]);
    if (pass.sd.size()) out.sd[i] = at(pass.sd, u);
    sum += x - y, sum2 += (x - y) * (x - y);
  }
  const double mean = sum / static_cast<double>(m);
  r.correction_rms = std::sqrt(std::max(0.0, sum2 / static_cast<double>(m) - mean * mean));
  r.status = "registered";
  pass = std::move(out);
}

Map fuse(const std::vector<GridPass>& passes, const MapOptions& o, MapReport& report) {
  report.bands = o.bands;
  std::vector<const GridPass*> used;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < passes.size(); ++i)
    if (report.passes[i].status != "left out") used.push_back(&passes[i]), index.push_back(i);
  if (used.empty()) throw DataError("no pass to map");
  const std::size_t nb = o.bands.size() + 1;
  std::vector<std::vector<Eigen::VectorXd>> bands;  // [pass][band]
  for (const GridPass* p : used) bands.push_back(split(*p, o.bands, o.track.spacing));
  Eigen::MatrixXd var(static_cast<Eigen::Index>(used.size()), static_cast<Eigen::Index>(nb));
  for (std::size_t b = 0; b < nb; ++b) {
    std::vector<const Eigen::VectorXd*> band;
    for (const auto& p : bands) band.push_back(&p[b]);
    var.col(static_cast<Eigen::Index>(b)) = band_variances(used, band);
  }
  // The crossovers' share (kBandOrder): each pass's band variances scaled to its whole one.
  {
    std::vector<Eigen::VectorXd> whole;
    for (const GridPass* p : used) whole.push_back(bridged(*p));
    std::vector<const Eigen::VectorXd*> all;
    for (const auto& z : whole) all.push_back(&z);
    const Eigen::VectorXd total = band_variances(used, all);
    for (Eigen::Index i = 0; i < var.rows(); ++i) {
      const double sum = var.row(i).sum();
      if (std::isfinite(total[i]) && sum > 0) var.row(i) *= total[i] / sum;
    }
  }
  // A pass without a pair (alone, or sharing too little) weighs as the mean of the others; alone,
  // every weight is 1.
  for (Eigen::Index b = 0; b < var.cols(); ++b) {
    double mean = 0;
    int count = 0;
    for (Eigen::Index i = 0; i < var.rows(); ++i)
      if (std::isfinite(var(i, b))) mean += var(i, b), ++count;
    for (Eigen::Index i = 0; i < var.rows(); ++i)
      if (!std::isfinite(var(i, b))) var(i, b) = count ? mean / count : 1;
  }
  // Equal weights: every pass's variance in a band the mean of theirs, so that the weights are
  // equal and the fused variance is the plain mean's, sum v / n^2.
  if (o.weights == "equal")
    for (Eigen::Index b = 0; b < var.cols(); ++b) var.col(b).setConstant(var.col(b).mean());
  const Eigen::MatrixXd w = var.cwiseInverse();
  for (std::size_t u = 0; u < used.size(); ++u) {
    PassReport& r = report.passes[index[u]];
    r.band_sd.clear(), r.weight.clear();
    for (std::size_t b = 0; b < nb; ++b) {
      const auto ui = static_cast<Eigen::Index>(u), bi = static_cast<Eigen::Index>(b);
      r.band_sd.push_back(used.size() > 1 ? std::sqrt(var(ui, bi)) : std::nan(""));
      r.weight.push_back(w(ui, bi) / w.col(bi).sum());
    }
    r.samples = static_cast<Eigen::Index>(used[u]->valid.sum());
  }
  Eigen::Index first = used[0]->first, last = used[0]->last();
  for (const GridPass* p : used)
    first = std::min(first, p->first), last = std::max(last, p->last());
  Map map{.first = first};
  const Eigen::Index n = last - first + 1;
  map.profile.setZero(n), map.sd.setZero(n), map.passes.setZero(n);
  const bool all_sd =
      std::all_of(used.begin(), used.end(), [](const GridPass* p) { return p->sd.size(); });
  report.sd_model = all_sd ? "bands + shared" : "bands";
  const Eigen::VectorXd independent = var.rowwise().sum();  // each pass's, over the bands
  auto covers = [](const GridPass& p, Eigen::Index k) {
    return k >= p.first && k <= p.last() && p.valid[k - p.first] != 0;
  };
  for (Eigen::Index k = first; k <= last; ++k) {
    // The weights' sum per band over the passes valid here, and their shared error variance.
    Eigen::VectorXd sw = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(nb));
    double shared = 0;
    int covering = 0;
    for (std::size_t u = 0; u < used.size(); ++u) {
      const GridPass& p = *used[u];
      if (!covers(p, k)) continue;
      const auto ui = static_cast<Eigen::Index>(u);
      sw += w.row(ui).transpose();
      if (all_sd) shared += std::max(0.0, p.sd[k - p.first] * p.sd[k - p.first] - independent[ui]);
      ++covering;
    }
    const Eigen::Index i = k - first;
    map.passes[i] = covering;
    if (!covering) continue;
    double value = 0;
    for (std::size_t u = 0; u < used.size(); ++u) {
      const GridPass& p = *used[u];
      if (!covers(p, k)) continue;
      for (std::size_t b = 0; b < nb; ++b) {
        const auto bi = static_cast<Eigen::Index>(b);
        value += w(static_cast<Eigen::Index>(u), bi) / sw[bi] * bands[u][b][k - p.first];
      }
    }
    map.profile[i] = value;
    map.sd[i] = std::sqrt(sw.cwiseInverse().sum() + shared / covering);
  }
  return map;
}

}  // namespace rtw::map
