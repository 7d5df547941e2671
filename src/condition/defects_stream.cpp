// rtw-defects(1)'s one route, in bounded memory: the journey read block by block, its profile
// along the track and the per-template depth series computed in overlapping blocks, the
// whole-journey statistics (medians and MADs) taken exactly by passes over spilled data, then
// the detections by the rules of defects.cpp (include/rtw/condition/defects.hpp,
// find_defects_stream; docs/condition.md). A journey or a profile in memory takes the same route.
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <memory>

#include "defects_detail.hpp"
#include "rtw/condition/defects.hpp"
#include "rtw/dsp/domain.hpp"
#include "rtw/dsp/fft.hpp"
#include "rtw/dsp/filter.hpp"
#include "rtw/dsp/integrate.hpp"
#include "rtw/error.hpp"
#include "rtw/stage/companions.hpp"
#include "rtw/stats/select.hpp"

namespace rtw::condition {
namespace {

using namespace detail;

constexpr Eigen::Index kChunk = 65536;  // grid points read from a spill file at a time
// The zero-phase block filters on one thread: a batch of four blocks (0.9 km of track for the
// 5 m high-passes on the 2 mm grid) instead of four per core, a small part of the run time.
constexpr int kFilterThreads = 1;

// The grid points where a channel's validity companion (NAME_valid) says not valid, as runs
// [first, end) of grid indices in order: as many as the journey has invalid spans, not points.
class InvalidRuns {
 public:
  void add(Eigen::Index i, bool valid) {
    if (valid) return;
    if (!runs_.empty() && runs_.back().second == i)
      ++runs_.back().second;
    else
      runs_.push_back({i, i + 1});
  }
  // Whether any grid index in [lo, hi] is invalid.
  bool touches(Eigen::Index lo, Eigen::Index hi) const {
    auto it = std::lower_bound(runs_.begin(), runs_.end(), lo,
                               [](const auto& r, Eigen::Index v) { return r.second <= v; });
    return it != runs_.end() && it->first <= hi;
  }
  bool empty() const { return runs_.empty(); }

 private:
  std::vector<std::pair<Eigen::Index, Eigen::Index>> runs_;
};

// One channel's profile along the track on the grid start + i spacing, in a spill file, and
// where its validity companion marks it invalid.
struct SpilledProfile {
  double start = 0, spacing = 0;
  std::unique_ptr<SpillFile> z;
  InvalidRuns invalid;
  Eigen::Index n() const { return static_cast<Eigen::Index>(z->rows()); }
};

// Calls f(first, values, count) for consecutive stretches of a one-column spill file.
template <class F>
void for_each_chunk(const SpillFile& file, F&& f) {
  std::vector<double> buf;
  const auto n = file.rows();
  for (std::size_t at = 0; at < n; at += kChunk) {
    const std::size_t m = std::min<std::size_t>(kChunk, n - at);
    buf.resize(m);
    file.read(at, m, buf.data());
    f(static_cast<Eigen::Index>(at), buf.data(), static_cast<Eigen::Index>(m));
  }
}

// The frames of a journey, a block at a time (false: no more): a StreamReader's, or those
// held in memory.
using ReadBlock = std::function<bool(Frames&)>;

// The high-pass the profile is searched after, refused with the option that set its grid.
void require_search_settles(double spacing, const std::string& grid, const DetectOptions& o) {
  if (!(o.highpass_wavelength > 0)) return;
  require_settles(
      [&](double s) { return search_highpass(s, o); }, spacing, grid,
      "the " + format_number(o.highpass_wavelength) + " m high-pass the profile is searched after");
}

// track_profile() of every channel asked for, as the journey streams (the time domain through
// dsp::SpaceMapper, the ABA's double integration through dsp::Integrator), each into a spill
// file. `frames`, if given, receives every input frame.
std::vector<SpilledProfile> track_profiles(const Header& h, const ReadBlock& read,
                                           const std::vector<int>& channels,
                                           const DefectsOptions& d, SpillFile* frames) {
  const TrackOptions& o = d.track;
  const std::size_t nc = channels.size();
  std::vector<SpilledProfile> out(nc);
  std::vector<bool> aba(nc, false);
  for (std::size_t k = 0; k < nc; ++k) {
    const int c = channels[k];
    const std::string unit = h.units()[static_cast<std::size_t>(c)];
    const std::string name = h.names()[static_cast<std::size_t>(c)];
    if (h.domain() == Domain::space) {
      if (unit != "m")
        throw DataError("channel " + name + " has unit '" + unit + "': a profile needs m");
    } else {
      aba[k] = unit == "m/s^2" || unit == "m/s2";
      if (!aba[k] && unit != "m")
        throw DataError("channel " + name + " has unit '" + unit +
                        "': expected a profile (m) or an ABA (m/s^2)");
    }
    out[k].z = std::make_unique<SpillFile>(1);
  }
  // The validity companions of the channels that have one (column in the stream, channel k).
  std::vector<std::pair<int, std::size_t>> validity;
  for (std::size_t k = 0; k < nc; ++k)
    if (const auto v = stage::valid_column(h, channels[k])) validity.push_back({*v, k});
  Frames block;
  auto keep_frames = [&] {
    if (!frames) return;
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = block;
    frames->append(rows.data(), static_cast<std::size_t>(rows.rows()));
  };
  if (h.domain() == Domain::space) {
    std::vector<double> col;
    Eigen::Index at = 0;
    while (read(block)) {
      keep_frames();
      for (std::size_t k = 0; k < nc; ++k) {
        col.assign(block.rows(), 0.0);
        for (Eigen::Index r = 0; r < block.rows(); ++r) col[r] = block(r, channels[k]);
        out[k].z->append(col.data(), col.size());
      }
      for (const auto& [v, k] : validity)
        for (Eigen::Index r = 0; r < block.rows(); ++r)
          out[k].invalid.add(at + r, stage::is_valid(block(r, v)));
      at += block.rows();
    }
    for (auto& p : out) p.start = h.start(), p.spacing = 1.0 / h.rate();
    return out;
  }
  // The time domain: the frames at or above the minimum speed (as track_profile's
  // moving_frames), mapped onto the grid with the speed as the last column.
  // Columns: the channels, the speed, then the validity companions (carried as validity: a grid
  // point is valid where the samples it is interpolated from are).
  const int nv = static_cast<int>(validity.size()), width = static_cast<int>(nc) + 1 + nv;
  dsp::ToSpaceOptions mo{.spacing = o.spacing, .drop_reversals = true};
  mo.carry.assign(static_cast<std::size_t>(width), dsp::Carry::signal);
  for (int j = 0; j < nv; ++j)
    mo.carry[nc + 1 + static_cast<std::size_t>(j)] = dsp::Carry::validity;
  dsp::SpaceMapper mapper(mo, width);
  std::vector<std::unique_ptr<dsp::Integrator>> integrators(nc);
  dsp::IntegrateOptions io;
  io.times = 2;
  io.cutoff = 1.0 / o.drift_wavelength;
  // The filters' limits checked before the journey is mapped onto a grid they refuse.
  if (std::find(aba.begin(), aba.end(), true) != aba.end())
    require_settles([&](double s) { return dsp::drift_highpass(1.0 / s, Domain::space, io); },
                    o.spacing, "--spacing",
                    "the " + format_number(o.drift_wavelength) +
                        " m high-pass of the ABA's double integration (--drift-wavelength)");
  require_search_settles(o.spacing, "--spacing", d.detect);
  for (std::size_t k = 0; k < nc; ++k)
    if (aba[k])
      integrators[k] =
          std::make_unique<dsp::Integrator>(1.0 / o.spacing, Domain::space, 1, io, kFilterThreads);
  Eigen::Index grid = 0;
  auto spill = [](SpillFile& f, const Eigen::MatrixXd& m) {
    if (m.rows() > 0) f.append(m.data(), static_cast<std::size_t>(m.rows()));
  };
  auto on_grid = [&](const Eigen::MatrixXd& g) {
    if (g.rows() == 0) return;
    for (int j = 0; j < nv; ++j)
      for (Eigen::Index r = 0; r < g.rows(); ++r)
        out[validity[static_cast<std::size_t>(j)].second].invalid.add(
            grid + r, stage::is_valid(g(r, static_cast<Eigen::Index>(nc) + 1 + j)));
    grid += g.rows();
    for (std::size_t k = 0; k < nc; ++k) {
      const auto ck = static_cast<Eigen::Index>(k);
      if (!aba[k]) {
        spill(*out[k].z, g.col(ck));
        continue;
      }
      // a = v^2 z''(x) for a wheel on the rail at a steady speed: the curvature, integrated twice.
      const Eigen::MatrixXd curvature =
          (g.col(ck).array() / g.col(static_cast<Eigen::Index>(nc)).array().square()).matrix();
      spill(*out[k].z, integrators[k]->push(curvature));
    }
  };
  std::vector<double> px;
  std::vector<double> pv;  // row-major: channels, the speed, the validity companions
  auto flush = [&] {
    if (px.empty()) return;
    const auto m = static_cast<Eigen::Index>(px.size());
    const Eigen::Map<const Eigen::VectorXd> x(px.data(), m);
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
        v(pv.data(), m, width);
    on_grid(mapper.push(x, Eigen::MatrixXd(v)));
    px.clear(), pv.clear();
  };
  MovingFrames moving(h, o, [&](double x, const double* frame, double v) {
    px.push_back(x);
    for (std::size_t k = 0; k < nc; ++k) pv.push_back(frame[channels[k]]);
    pv.push_back(v);
    for (const auto& [vc, k] : validity) pv.push_back(frame[vc]);
    if (px.size() >= 4096) flush();
  });
  while (read(block)) {
    keep_frames();
    moving.push(block);
  }
  moving.finish();
  flush();
  on_grid(mapper.finish());
  for (Eigen::MatrixXd g = mapper.drain(); g.rows() > 0; g = mapper.drain()) on_grid(g);
  if (grid < 16) throw DataError("the journey covers less than 16 grid points");
  for (std::size_t k = 0; k < nc; ++k) {
    if (aba[k]) spill(*out[k].z, integrators[k]->finish());
    out[k].start = mapper.start(), out[k].spacing = o.spacing;
  }
  return out;
}

// The correlations of the template bank with the profile in blocks: FFTs of `nfft` points, each
// giving the depth series of every template over an output span of nfft - 2 (half + reach)
// points (reach: what a candidate's judgement looks at beyond its block).
class BlockDepths {
 public:
  BlockDepths(const std::vector<Template>& bank, const SpillFile& z, Eigen::Index nfft,
              Eigen::Index reach)
      : bank_(bank), z_(z), n_(static_cast<Eigen::Index>(z.rows())) {
    half_ = longest_half(bank);
    reach_ = reach;
    nfft_ = 1;
    while (nfft_ < std::max<Eigen::Index>(nfft, 4 * (half_ + reach_))) nfft_ <<= 1;
    span_ = nfft_ - 2 * (half_ + reach_);
    // The templates (symmetric) at 0..2 half: a convolution delayed by `half`.
    for (const auto& m : bank_) kf_.push_back(dsp::rfft(m.t, nfft_));
  }
  Eigen::Index span() const { return span_; }
  Eigen::Index blocks() const { return (n_ + span_ - 1) / span_; }

  // Block b: outputs [a, e) = [b span, min(n, (b + 1) span)); the depths are computed over
  // [lo, hi) = [a, e) widened by `reach` (within the profile), the profile held over
  // [zlo, zhi) = that widened by the longest half. depth(k)[i - lo], NaN where the template
  // leaves the profile.
  struct Block {
    Eigen::Index a, e, lo, hi, zlo, zhi;
  };
  Block load(Eigen::Index b, bool with_reach) {
    Block B;
    B.a = b * span_, B.e = std::min(n_, B.a + span_);
    const Eigen::Index r = with_reach ? reach_ : 0;
    B.lo = std::max<Eigen::Index>(0, B.a - r), B.hi = std::min(n_, B.e + r);
    B.zlo = std::max<Eigen::Index>(0, B.lo - half_), B.zhi = std::min(n_, B.hi + half_);
    const Eigen::Index len = B.zhi - B.zlo;
    zbuf_.assign(static_cast<std::size_t>(nfft_), 0.0);
    z_.read(static_cast<std::size_t>(B.zlo), static_cast<std::size_t>(len), zbuf_.data());
    zf_ = dsp::rfft(Eigen::Map<const Eigen::VectorXd>(zbuf_.data(), nfft_), nfft_);
    const Eigen::Index m = B.hi - B.lo;
    depth_.resize(bank_.size());
    for (std::size_t k = 0; k < bank_.size(); ++k) {
      const Template& t = bank_[k];
      prod_.resize(zf_.size());
      for (Eigen::Index i = 0; i < zf_.size(); ++i) prod_[i] = kf_[k][i] * zf_[i];
      out_ = dsp::irfft(prod_, nfft_);
      Eigen::VectorXd& d = depth_[k];
      d.resize(m);
      for (Eigen::Index i = B.lo; i < B.hi; ++i)
        d[i - B.lo] = i >= t.half && i + t.half < n_ ? -out_[i - B.zlo + t.half] / t.norm2
                                                     : std::numeric_limits<double>::quiet_NaN();
    }
    zseg_ = Eigen::Map<const Eigen::VectorXd>(zbuf_.data(), len);
    return B;
  }
  const Eigen::VectorXd& depth(std::size_t k) const { return depth_[k]; }
  const Eigen::VectorXd& z() const { return zseg_; }

 private:
  const std::vector<Template>& bank_;
  const SpillFile& z_;
  Eigen::Index n_, half_ = 0, reach_ = 0, nfft_ = 0, span_ = 0;
  std::vector<Eigen::VectorXcd> kf_;
  Eigen::VectorXcd zf_, prod_;
  std::vector<double> zbuf_;
  Eigen::VectorXd out_;
  std::vector<Eigen::VectorXd> depth_;
  Eigen::VectorXd zseg_;
};

// The isolated defects of one rail's high-passed profile: the medians of the templates' depths,
// then their MADs, exactly by passes over the blocks, then the candidates block by block.
std::vector<Detection> isolated_stream(const SpillFile& z, double start, double spacing, int rail,
                                       const DetectOptions& o, const DefectsStreamOptions& so) {
  const Eigen::Index n = static_cast<Eigen::Index>(z.rows());
  const std::vector<Template> bank = template_bank(spacing, n, o);
  if (bank.empty()) return {};
  const std::size_t nk = bank.size();
  BlockDepths blocks(bank, z, so.block, candidate_reach(bank, spacing));
  const std::vector<double> medians = stats::exact_medians(
      nk,
      [&](const stats::SelectVisit& visit) {
        for (Eigen::Index b = 0; b < blocks.blocks(); ++b) {
          const auto B = blocks.load(b, false);
          for (std::size_t k = 0; k < nk; ++k)
            visit(k, blocks.depth(k).data(), static_cast<std::size_t>(B.e - B.a));
        }
      },
      so.collect);
  std::vector<double> dev;
  const std::vector<double> mads = stats::exact_medians(
      nk,
      [&](const stats::SelectVisit& visit) {
        for (Eigen::Index b = 0; b < blocks.blocks(); ++b) {
          blocks.load(b, false);
          for (std::size_t k = 0; k < nk; ++k) {
            const Eigen::VectorXd& d = blocks.depth(k);
            dev.resize(static_cast<std::size_t>(d.size()));
            for (Eigen::Index i = 0; i < d.size(); ++i) dev[i] = std::abs(d[i] - medians[k]);
            visit(k, dev.data(), dev.size());
          }
        }
      },
      so.collect);
  std::vector<double> sigma(nk);
  for (std::size_t k = 0; k < nk; ++k) sigma[k] = std::max(1.4826 * mads[k], 1e-15);
  std::vector<Candidate> cand;
  std::vector<Eigen::VectorXd> snr(nk);
  Eigen::VectorXd score;
  for (Eigen::Index b = 0; b < blocks.blocks(); ++b) {
    const auto B = blocks.load(b, true);
    const Eigen::Index m = B.hi - B.lo;
    score = Eigen::VectorXd::Zero(m);
    for (std::size_t k = 0; k < nk; ++k) {
      snr[k] = blocks.depth(k) / sigma[k];
      for (Eigen::Index i = 0; i < m; ++i) {
        const double s = std::abs(snr[k][i]);
        if (std::isfinite(s) && std::abs(blocks.depth(k)[i]) >= o.min_depth && s > score[i])
          score[i] = s;
      }
    }
    ResponseView v{n,     B.lo,  B.hi,  {},     {}, score.data(), blocks.z().data(),
                   B.zlo, B.zhi, start, spacing};
    for (std::size_t k = 0; k < nk; ++k)
      v.depth.push_back(blocks.depth(k).data()), v.snr.push_back(snr[k].data());
    for (Eigen::Index i = B.a; i < B.e; ++i)
      if (is_candidate(v, i, o)) cand.push_back(judge(bank, v, i, rail, o));
  }
  return place(std::move(cand));
}

// Calls f(i, rms_i, b_i) for every grid point in order: the corrugation band b and its moving
// RMS over the window (0 within half a window of the ends), from a running sum of squares
// (the whole-profile cumulative sum, held over a window).
template <class F>
void for_each_rms(const SpillFile& band, Eigen::Index w, F&& f) {
  const Eigen::Index n = static_cast<Eigen::Index>(band.rows()), h = w / 2, ring = 2 * h + 2;
  std::vector<double> cum(static_cast<std::size_t>(ring), 0.0), bs(static_cast<std::size_t>(ring));
  double sum = 0;  // cum[t + 1] after b[t]
  auto at = [&](Eigen::Index i) -> std::size_t { return static_cast<std::size_t>(i % ring); };
  cum[0] = 0;
  for_each_chunk(band, [&](Eigen::Index first, const double* b, Eigen::Index m) {
    for (Eigen::Index u = 0; u < m; ++u) {
      const Eigen::Index t = first + u;
      sum = sum + b[u] * b[u];
      cum[at(t + 1)] = sum;
      bs[at(t)] = b[u];
      const Eigen::Index i = t - h;  // its window's last point has come
      if (i < 0) continue;
      const double r =
          i >= h ? std::sqrt((cum[at(i + h + 1)] - cum[at(i - h)]) / static_cast<double>(2 * h + 1))
                 : 0.0;
      f(i, r, bs[at(i)]);
    }
  });
  for (Eigen::Index i = std::max<Eigen::Index>(0, n - h); i < n; ++i) f(i, 0.0, bs[at(i)]);
}

std::vector<Detection> corrugation_stream(const SpillFile& band, double start, double spacing,
                                          int rail, const DetectOptions& o,
                                          const DefectsStreamOptions& so) {
  const Eigen::Index n = static_cast<Eigen::Index>(band.rows());
  const Eigen::Index w = corrugation_window(spacing, o), h = w / 2;
  std::vector<double> chunk;
  const double base = stats::exact_medians(
      1,
      [&](const stats::SelectVisit& visit) {
        chunk.clear();
        for_each_rms(band, w, [&](Eigen::Index i, double r, double) {
          if (i < h || i + h >= n) return;
          chunk.push_back(r);
          if (chunk.size() == static_cast<std::size_t>(kChunk))
            visit(0, chunk.data(), kChunk), chunk.clear();
        });
        visit(0, chunk.data(), chunk.size());
      },
      so.collect)[0];
  const double level = std::max(o.corrugation_ratio * base, o.corrugation_min_rms);
  const Eigen::Index min_run = std::lround(o.corrugation_min_length / spacing);
  std::vector<Detection> out;
  bool in_run = false;
  Eigen::Index first = 0;
  std::vector<double> run;
  int crossings = 0;
  double prev_b = 0;
  auto close = [&](Eigen::Index j) {
    if (j - first >= min_run)
      out.push_back(corrugation_patch(rail, start + spacing * static_cast<double>(first),
                                      start + spacing * static_cast<double>(j - 1), run, crossings,
                                      base, o));
    in_run = false;
    run.clear();
  };
  for_each_rms(band, w, [&](Eigen::Index i, double r, double b) {
    if (r > level) {
      if (!in_run) {
        in_run = true, first = i, crossings = 0;
      } else {
        crossings += (prev_b < 0) != (b < 0);
      }
      run.push_back(r);
    } else if (in_run) {
      close(i);
    }
    prev_b = b;
  });
  if (in_run) close(n);
  return out;
}

// The defects of a spilled profile (options validated).
std::vector<Detection> detect_stream(const SpilledProfile& p, int rail, const DetectOptions& o,
                                     const DefectsStreamOptions& so) {
  const Eigen::Index n = p.n();
  const auto hp = search_highpass(p.spacing, o);
  const bool filtered = hp.rows() > 0 && n > dsp::effective_padlen(hp, {});
  if (filtered) require_search_settles(p.spacing, "the profile's grid", o);
  const auto bp = corrugation_bandpass(p.spacing, o);
  const Eigen::Index w = corrugation_window(p.spacing, o);
  const bool corrugated = bp.rows() > 0 && n > 2 * w && n > dsp::effective_padlen(bp, {});
  // One pass: the high-pass (into its own file) and the band-pass of what it gives.
  std::unique_ptr<SpillFile> zhp, band;
  std::unique_ptr<dsp::ZeroPhaseFilter> fhp, fbp;
  dsp::ZeroPhaseFilter::Options zo;
  zo.threads = kFilterThreads;
  if (filtered)
    zhp = std::make_unique<SpillFile>(1), fhp = std::make_unique<dsp::ZeroPhaseFilter>(hp, 1, zo);
  if (corrugated)
    band = std::make_unique<SpillFile>(1), fbp = std::make_unique<dsp::ZeroPhaseFilter>(bp, 1, zo);
  auto to_band = [&](const Eigen::MatrixXd& m) {
    if (m.rows() > 0) band->append(m.data(), static_cast<std::size_t>(m.rows()));
  };
  auto on_z = [&](const Eigen::MatrixXd& m) {
    if (m.rows() == 0) return;
    if (zhp) zhp->append(m.data(), static_cast<std::size_t>(m.rows()));
    if (fbp) to_band(fbp->push(m));
  };
  if (filtered || corrugated) {
    for_each_chunk(*p.z, [&](Eigen::Index, const double* v, Eigen::Index m) {
      const Eigen::MatrixXd x = Eigen::Map<const Eigen::VectorXd>(v, m);
      on_z(fhp ? fhp->push(x) : x);
    });
    if (fhp) on_z(fhp->finish());
    if (fbp) to_band(fbp->finish());
  }
  const SpillFile& z = zhp ? *zhp : *p.z;
  std::vector<Detection> corr;
  if (corrugated) corr = corrugation_stream(*band, p.start, p.spacing, rail, o, so);
  band.reset();
  return assemble(std::move(corr), isolated_stream(z, p.start, p.spacing, rail, o, so), o);
}

// The defects of the journey of header h whose frames read() gives.
JourneyDefects journey_defects(const Header& h, const ReadBlock& read, const DefectsOptions& o,
                               const DefectsStreamOptions& so, SpillFile* frames) {
  o.validate();
  std::vector<int> index, rails;
  for (const auto& [name, rail] : defect_channels(h, o.channels)) {
    index.push_back(h.channel_index(name));
    rails.push_back(rail);
  }
  auto profiles = track_profiles(h, read, index, o, frames);
  JourneyDefects j;
  for (std::size_t k = 0; k < profiles.size(); ++k) {
    const auto& p = profiles[k];
    auto found = detect_stream(p, rails[k], o.detect, so);
    // A defect whose extent (its template's window, a corrugation patch's length) touches a grid
    // point the channel's companion marks invalid is not reported: there the profile searched
    // is the estimator's start-up, a stop or a gap, not the rail.
    std::erase_if(found, [&](const Detection& d) {
      if (p.invalid.empty()) return false;
      const double lo = (d.position - 0.5 * d.length - p.start) / p.spacing,
                   hi = (d.position + 0.5 * d.length - p.start) / p.spacing;
      return p.invalid.touches(static_cast<Eigen::Index>(std::floor(lo)),
                               static_cast<Eigen::Index>(std::ceil(hi)));
    });
    j.defects.insert(j.defects.end(), found.begin(), found.end());
    j.lo[rails[k]] = p.start, j.hi[rails[k]] = p.start + p.spacing * static_cast<double>(p.n() - 1);
    profiles[k].z.reset();
  }
  return j;
}

}  // namespace

JourneyDefects find_defects_stream(StreamReader& reader, const DefectsOptions& o,
                                   const DefectsStreamOptions& so, SpillFile* frames) {
  return journey_defects(
      reader.header(), [&](Frames& block) { return reader.read(block); }, o, so, frames);
}

JourneyDefects find_defects(const Signal& journey, const DefectsOptions& o) {
  bool given = false;  // the frames as one block
  return journey_defects(
      journey.header,
      [&](Frames& block) {
        if (given) return false;
        block = journey.frames, given = true;
        return true;
      },
      o, {}, nullptr);
}

std::vector<Detection> detect(const TrackProfile& profile, int rail, const DetectOptions& o) {
  o.validate();
  SpilledProfile p{profile.start, profile.spacing, std::make_unique<SpillFile>(1)};
  p.z->append(profile.z.data(), static_cast<std::size_t>(profile.z.size()));
  return detect_stream(p, rail, o, {});
}

}  // namespace rtw::condition
