// Butterworth filtering, following SciPy 1.10 step by step (scipy/signal/_signaltools.py:
// sosfilt_zi, sosfilt, sosfiltfilt) so that the numbers agree with a user's SciPy script to
// rounding; the design is butter.cpp. Also the block-parallel zero-phase filter of streams.
#include "rtw/dsp/filter.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/dsp/channels.hpp"

#include <sys/mman.h>

#include <cstdlib>

#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <numbers>
#include <numeric>
#include <sstream>

#include "rtw/error.hpp"
#include "rtw/parallel.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

namespace {

using Zi = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
constexpr int kMaxSections = 40;
// Samples the constructor may reserve in advance over all channels (512 MB).
constexpr std::size_t kReserveSamples = std::size_t{64} << 20;

Eigen::Index count_zero(const Sos& sos, int col) {
  return (sos.col(col).array() == 0).count();
}

}  // namespace

// The recursion of one pass, prepared from the sections. A section whose poles lie in the
// right half of the z-plane (-a1 > 0: every low and moderate cut-off) runs in delta form: with
// z = 1 + delta, the states are accumulators s += (beta1 x - alpha1 y + s2) with
// alpha1 = 2 + a1, alpha2 = 1 + a1 + a2 (exact in floating point for such a1, a2, so the
// transfer function is SciPy's to the last bit of its coefficients). The transposed direct
// form II that SciPy uses amplifies rounding by ~1 / ((1 - r) theta^2) for poles near z = 1
// (1 Hz at 20 625 Hz): ~1e-11 of the peak in double, enough to make a block and the whole
// signal differ by that much. The delta form keeps rounding at ~1e-14 and block and whole
// signal agree to ~1e-15. Other sections (poles near z = -1) keep direct form II transposed.
struct Recursion {
  int ns = 0;
  double c[kMaxSections][5];  // b0 b1 b2 a1 a2, or beta0 beta1 beta2 alpha1 alpha2
  double u[kMaxSections][2];  // states in the steady state of a unit step (sosfilt_zi)
  bool delta[kMaxSections];
};

namespace {

Recursion make_recursion(const Sos& sos) {
  Recursion k;
  k.ns = static_cast<int>(sos.rows());
  const Zi zi = sosfilt_zi(sos);
  double scale = 1;  // DC gain of the sections before this one
  for (int s = 0; s < k.ns; ++s) {
    const double a0 = sos(s, 3);
    const double b0 = sos(s, 0) / a0, b1 = sos(s, 1) / a0, b2 = sos(s, 2) / a0;
    const double a1 = sos(s, 4) / a0, a2 = sos(s, 5) / a0;
    const double alpha1 = 2 + a1, alpha2 = (1 + a1) + a2;
    k.delta[s] = -a1 > 0 && alpha2 != 0;
    if (k.delta[s]) {
      const double beta0 = b0, beta1 = 2 * b0 + b1, beta2 = (b0 + b1) + b2;
      k.c[s][0] = beta0, k.c[s][1] = beta1, k.c[s][2] = beta2, k.c[s][3] = alpha1,
      k.c[s][4] = alpha2;
      // Steady state for a constant input `scale`: s' = s.
      const double g = beta2 / alpha2, y = g * scale;
      k.u[s][0] = y - beta0 * scale;
      k.u[s][1] = alpha1 * y - beta1 * scale;
    } else {
      k.c[s][0] = b0, k.c[s][1] = b1, k.c[s][2] = b2, k.c[s][3] = a1, k.c[s][4] = a2;
      k.u[s][0] = zi(s, 0), k.u[s][1] = zi(s, 1);
    }
    scale *= (sos(s, 0) + sos(s, 1) + sos(s, 2)) / (sos(s, 3) + sos(s, 4) + sos(s, 5));
  }
  return k;
}

// Lane kernel: W independent signals interleaved (d[i * W + w]), each filtered forwards from
// the steady state of its first sample and backwards from that of its last forward output, as
// sosfiltfilt does on the extended signal. The W independent recursions fill the SIMD lanes
// and hide the latency of the serial dependency of each.
// NS > 0: that many sections, known at compile time, so that the loops unroll and the states
// stay in registers instead of going through memory on every sample.
template <int W, int NS>
void filtfilt_lanes_ns(const Recursion& k, double* d, Eigen::Index n) {
  const int ns = NS > 0 ? NS : k.ns;
  alignas(64) double z0[NS > 0 ? NS : kMaxSections][W], z1[NS > 0 ? NS : kMaxSections][W];
  auto pass = [&](Eigen::Index first, Eigen::Index step) {
    const double* init = d + first * W;
    for (int s = 0; s < ns; ++s)
      for (int w = 0; w < W; ++w) z0[s][w] = k.u[s][0] * init[w], z1[s][w] = k.u[s][1] * init[w];
    double* row = d + first * W;
    for (Eigen::Index i = 0; i < n; ++i, row += step * W) {
      alignas(64) double x[W];
      for (int w = 0; w < W; ++w) x[w] = row[w];
      for (int s = 0; s < ns; ++s) {
        const double b0 = k.c[s][0], b1 = k.c[s][1], b2 = k.c[s][2], a1 = k.c[s][3], a2 = k.c[s][4];
        if (k.delta[s]) {
          for (int w = 0; w < W; ++w) {
            const double y = b0 * x[w] + z0[s][w];
            z0[s][w] += b1 * x[w] - a1 * y + z1[s][w];
            z1[s][w] += b2 * x[w] - a2 * y;
            x[w] = y;
          }
        } else {
          for (int w = 0; w < W; ++w) {
            const double y = b0 * x[w] + z0[s][w];
            z0[s][w] = b1 * x[w] - a1 * y + z1[s][w];
            z1[s][w] = b2 * x[w] - a2 * y;
            x[w] = y;
          }
        }
      }
      for (int w = 0; w < W; ++w) row[w] = x[w];
    }
  };
  pass(0, 1);
  pass(n - 1, -1);
}

template <int W>
void filtfilt_lanes(const Recursion& k, double* d, Eigen::Index n) {
  switch (k.ns) {
    case 1:
      return filtfilt_lanes_ns<W, 1>(k, d, n);
    case 2:
      return filtfilt_lanes_ns<W, 2>(k, d, n);
    case 3:
      return filtfilt_lanes_ns<W, 3>(k, d, n);
    case 4:
      return filtfilt_lanes_ns<W, 4>(k, d, n);
    default:
      return filtfilt_lanes_ns<W, 0>(k, d, n);
  }
}

constexpr int kLanes = 4;

}  // namespace

Zi sosfilt_zi(const Sos& sos) {
  Zi zi(sos.rows(), 2);
  double scale = 1;
  for (Eigen::Index s = 0; s < sos.rows(); ++s) {
    // lfilter_zi for a second-order section: (I - companion(a)^T) zi = b[1:] - a[1:] b0.
    const double a0 = sos(s, 3);
    const double b0 = sos(s, 0) / a0, b1 = sos(s, 1) / a0, b2 = sos(s, 2) / a0;
    const double a1 = sos(s, 4) / a0, a2 = sos(s, 5) / a0;
    const double B0 = b1 - a1 * b0, B1 = b2 - a2 * b0;
    const double z0 = (B0 + B1) / (1 + a1 + a2);
    zi(s, 0) = scale * z0;
    zi(s, 1) = scale * (B1 - a2 * z0);
    scale *= (sos(s, 0) + sos(s, 1) + sos(s, 2)) / (sos(s, 3) + sos(s, 4) + sos(s, 5));
  }
  return zi;
}

void sosfilt_inplace(const Sos& sos, double* x, Eigen::Index n, Zi& state) {
  const Eigen::Index ns = sos.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    double cur = x[i];
    for (Eigen::Index s = 0; s < ns; ++s) {
      const double xn = sos(s, 0) * cur + state(s, 0);
      state(s, 0) = sos(s, 1) * cur - sos(s, 4) * xn + state(s, 1);
      state(s, 1) = sos(s, 2) * cur - sos(s, 5) * xn;
      cur = xn;
    }
    x[i] = cur;
  }
}

Eigen::VectorXd sosfilt(const Sos& sos, Eigen::Ref<const Eigen::VectorXd> x) {
  Eigen::VectorXd y = x;
  Zi state = Zi::Zero(sos.rows(), 2);
  sosfilt_inplace(sos, y.data(), y.size(), state);
  return y;
}

int default_padlen(const Sos& sos) {
  const Eigen::Index ntaps = 2 * sos.rows() + 1 - std::min(count_zero(sos, 2), count_zero(sos, 5));
  return static_cast<int>(3 * ntaps);
}

int effective_padlen(const Sos& sos, const PadOptions& pad) {
  if (pad.type == PadType::none) return 0;
  return pad.padlen < 0 ? default_padlen(sos) : pad.padlen;
}

namespace {

// The extension of sosfiltfilt (odd_ext, even_ext, const_ext) of the value at distance k
// (1..padlen) before the first sample (left) or after the last (right).
double pad_value(PadType t, double edge, double mirror) {
  switch (t) {
    case PadType::odd:
      return 2 * edge - mirror;
    case PadType::even:
      return mirror;
    default:
      return edge;
  }
}

void check_length(Eigen::Index n, Eigen::Index padlen) {
  if (n <= padlen)
    throw DataError("the signal has " + std::to_string(n) +
                    " samples; zero-phase filtering needs more than the pad length " +
                    std::to_string(padlen));
}

}  // namespace

Eigen::VectorXd filtfilt(const Sos& sos, Eigen::Ref<const Eigen::VectorXd> x, PadOptions pad) {
  const Eigen::Index edge = effective_padlen(sos, pad), n = x.size();
  check_length(n, edge);
  Eigen::VectorXd ext(n + 2 * edge);
  for (Eigen::Index k = 1; k <= edge; ++k) {
    ext(edge - k) = pad_value(pad.type, x(0), x(k));
    ext(edge + n - 1 + k) = pad_value(pad.type, x(n - 1), x(n - 1 - k));
  }
  ext.segment(edge, n) = x;
  const Recursion k = make_recursion(sos);
  filtfilt_lanes<1>(k, ext.data(), ext.size());
  return ext.segment(edge, n);
}

Eigen::Index settle_length(const Sos& sos, double tolerance) {
  double r = 0;
  for (Eigen::Index s = 0; s < sos.rows(); ++s) {
    const double a1 = sos(s, 4) / sos(s, 3), a2 = sos(s, 5) / sos(s, 3);
    const std::complex<double> d = std::sqrt(std::complex<double>(a1 * a1 - 4 * a2, 0));
    r = std::max({r, std::abs((-a1 + d) / 2.0), std::abs((-a1 - d) / 2.0)});
  }
  if (!(r < 1)) throw DataError("the filter is unstable (pole radius " + format_number(r) + ")");
  if (r < 1e-3) return 16;
  // k r^k < tolerance: near-repeated poles have a response envelope growing like k.
  const double lr = std::log(r);
  const double l0 = std::log(tolerance) / lr;
  const double l1 = (std::log(tolerance) - std::log(l0)) / lr;
  return static_cast<Eigen::Index>(std::ceil(l1)) + 16;
}

// ---- ZeroPhaseFilter ----

namespace detail {

void* big_alloc(std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  void* p;
  if (bytes >= 2 * kHuge) {
    p = std::aligned_alloc(kHuge, (bytes + kHuge - 1) / kHuge * kHuge);
#ifdef MADV_HUGEPAGE
    if (p) madvise(p, bytes, MADV_HUGEPAGE);  // advice only: failure is harmless
#endif
  } else {
    p = std::malloc(bytes ? bytes : 1);
  }
  if (!p) throw std::bad_alloc();
  return p;
}

void big_free(void* p) noexcept {
  std::free(p);
}

}  // namespace detail

ZeroPhaseFilter::ZeroPhaseFilter(Sos sos, int channels, Options o)
    : sos_(std::move(sos)), channels_(channels), pad_type_(o.pad.type) {
  if (sos_.rows() > kMaxSections) throw UsageError("too many filter sections");
  recursion_ = std::make_shared<Recursion>(make_recursion(sos_));
  padlen_ = effective_padlen(sos_, o.pad);
  if (padlen_ > kMaxFilterSpan)
    throw UsageError("--padlen must be 0.." + std::to_string(kMaxFilterSpan) + ", not " +
                     std::to_string(padlen_));
  overlap_ = o.overlap > 0 ? o.overlap : settle_length(sos_);
  // Checked before anything is allocated: a cut-off far below the rate needs a long overlap.
  if (overlap_ > kMaxFilterSpan)
    throw UsageError("the cut-off is too low for the sample rate: the filter settles in " +
                     std::to_string(overlap_) + " samples, more than " +
                     std::to_string(kMaxFilterSpan) + " (raise the cut-off)");
  block_ = o.block > 0 ? o.block : std::max<Eigen::Index>(4 * overlap_, 65536);
  threads_ = cli::resolve_threads(o.threads);
  work_ = o.workspace ? o.workspace : std::make_shared<Workspace>();
  // The left pad is made when the signal is known to be longer than it (fill_left_pad), so a
  // long --padlen on a short signal allocates nothing.
  buf_.assign(channels_, {});
  out_.assign(channels_, {});
  // Reserve what one batch needs, so that growing never copies or overshoots (every page
  // touched is a page the kernel must clear), unless that is more than a few blocks of the
  // whole stream: with many channels the buffers grow with the data actually held.
  const Eigen::Index batch =
      std::max(1, (kLanes * threads_ + channels_ - 1) / std::max(1, channels_));
  const auto per_channel =
      static_cast<std::size_t>((batch + 1) * block_ + 2 * overlap_ + 2 * kBlockFrames);
  if (per_channel * static_cast<std::size_t>(channels_) <= kReserveSamples) {
    for (auto& b : buf_) b.reserve(per_channel);
    for (auto& o : out_) o.reserve(static_cast<std::size_t>(batch * block_));
  }
}

Eigen::MatrixXd ZeroPhaseFilter::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  append(x);
  return drain_columns(out_);
}

Eigen::MatrixXd ZeroPhaseFilter::finish() {
  end();
  return drain_columns(out_);
}

void ZeroPhaseFilter::append(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (finished_) throw DataError("ZeroPhaseFilter: push after finish");
  if (x.cols() != channels_) throw DataError("ZeroPhaseFilter: wrong number of channels");
  // In slices of at most one default block of frames, each followed by the blocks it
  // completes: a large push (another filter's batch of blocks) then never grows the input
  // buffers past what one batch needs, and memory stays what the constructor reserved.
  for (Eigen::Index at = 0; at < x.rows(); at += kBlockFrames) {
    const Eigen::Index n = std::min(kBlockFrames, x.rows() - at);
    for (int c = 0; c < channels_; ++c) {
      auto& b = buf_[c];
      const double* src = x.col(c).data() + at;
      b.insert(b.end(), src, src + n);
    }
    n_in_ += n;
    if (!left_done_ && n_in_ > padlen_) fill_left_pad();
    if (left_done_) run(false);
  }
}

void ZeroPhaseFilter::fill_left_pad() {
  for (int c = 0; c < channels_; ++c) {
    auto& b = buf_[c];
    b.insert(b.begin(), static_cast<std::size_t>(padlen_), 0.0);
    const double* x = b.data() + padlen_;  // input sample 0 (base_ is 0 here)
    for (Eigen::Index k = 1; k <= padlen_; ++k) b[padlen_ - k] = pad_value(pad_type_, x[0], x[k]);
  }
  left_done_ = true;
}

void ZeroPhaseFilter::end() {
  if (finished_) return;
  check_length(n_in_, padlen_);
  finished_ = true;
  if (!left_done_) fill_left_pad();
  const Eigen::Index end = padlen_ + n_in_;  // extended index one past the last input sample
  for (int c = 0; c < channels_; ++c) {
    auto& b = buf_[c];
    const Eigen::Index last = end - 1 - base_;
    for (Eigen::Index k = 1; k <= padlen_; ++k)
      b.push_back(pad_value(pad_type_, b[last], b[last - k]));
  }
  total_ = end + padlen_;
  run(true);
}

void ZeroPhaseFilter::run(bool final) {
  const Eigen::Index avail = base_ + static_cast<Eigen::Index>(buf_.empty() ? 0 : buf_[0].size());
  std::vector<Job> jobs;
  Eigen::Index k = next_block_;
  // Every job filters the same span length (block + 2 overlap, or the whole signal if shorter)
  // so that jobs fill the lanes together: the first starts at 0 (exactly SciPy's start), the
  // last ends at the end (SciPy's end), the others have an overlap on both sides.
  const Eigen::Index span = block_ + 2 * overlap_;
  for (;; ++k) {
    const Eigen::Index a = k * block_;
    if (final) {
      if (a >= total_) break;
      const Eigen::Index len = std::min(span, total_);
      // (Not before the samples still held: then this job's span is shorter, ending at the end.)
      const Eigen::Index s =
          std::max(std::clamp<Eigen::Index>(a - overlap_, 0, total_ - len), base_);
      jobs.push_back({0, s, std::min(s + len, total_), a, std::min(a + block_, total_)});
    } else {
      const Eigen::Index s = std::max<Eigen::Index>(0, a - overlap_);
      if (s + span > avail) break;
      jobs.push_back({0, s, s + span, a, a + block_});
    }
  }
  // Wait for a full batch (every lane of every thread busy) unless this is the end.
  if (jobs.empty() || (!final && static_cast<int>(jobs.size()) * channels_ < kLanes * threads_))
    return;
  std::vector<Job> all;
  for (int c = 0; c < channels_; ++c)
    for (Job j : jobs) j.channel = c, all.push_back(j);
  run_jobs(all);
  next_block_ = k;
  const Eigen::Index keep_from = std::max<Eigen::Index>(0, next_block_ * block_ - overlap_);
  if (keep_from > base_) {
    for (auto& b : buf_) {
      const Eigen::Index drop = std::min<Eigen::Index>(keep_from - base_, b.size());
      b.erase(b.begin(), b.begin() + drop);
    }
    base_ = keep_from;
  }
}

void ZeroPhaseFilter::run_jobs(const std::vector<Job>& jobs) {
  // Output slots: the kept part of each job inside the real signal [padlen, padlen + n).
  const Eigen::Index lo = padlen_, hi = padlen_ + n_in_;
  std::vector<std::size_t> dest(jobs.size());
  for (int c = 0; c < channels_; ++c) {
    std::size_t size = out_[c].size();
    for (std::size_t j = 0; j < jobs.size(); ++j) {
      if (jobs[j].channel != c) continue;
      dest[j] = size;
      size += std::max<Eigen::Index>(0, std::min(jobs[j].b, hi) - std::max(jobs[j].a, lo));
    }
    out_[c].resize(size);
  }
  // Tasks: up to kLanes consecutive jobs of one channel and equal span share the SIMD lanes.
  struct Task {
    std::size_t first, count;
  };
  std::vector<Task> tasks;
  for (std::size_t j = 0; j < jobs.size();) {
    std::size_t m = 1;
    while (m < kLanes && j + m < jobs.size() && jobs[j + m].channel == jobs[j].channel &&
           jobs[j + m].e - jobs[j + m].s == jobs[j].e - jobs[j].s)
      ++m;
    tasks.push_back({j, m});  // lanes beyond m repeat the first job, their output unused
    j += m;
  }
  auto do_task = [&](const Task& t, detail::BigVector& work) {
    const Job& j0 = jobs[t.first];
    const Eigen::Index len = j0.e - j0.s;
    const int lanes = t.count == 1 ? 1 : kLanes;  // a lone job: no lanes to fill
    work.resize(static_cast<std::size_t>(len * lanes));
    for (int l = 0; l < lanes; ++l) {
      const Job& j = jobs[t.first + (l < static_cast<int>(t.count) ? l : 0)];
      const double* src = buf_[j.channel].data() + (j.s - base_);
      for (Eigen::Index i = 0; i < len; ++i) work[i * lanes + l] = src[i];
    }
    if (lanes == kLanes)
      filtfilt_lanes<kLanes>(*recursion_, work.data(), len);
    else
      filtfilt_lanes<1>(*recursion_, work.data(), len);
    const int w = lanes;
    for (int l = 0; l < static_cast<int>(t.count); ++l) {
      const Job& j = jobs[t.first + l];
      const Eigen::Index from = std::max(j.a, lo), to = std::min(j.b, hi);
      double* dst = out_[j.channel].data() + dest[t.first + l];
      for (Eigen::Index i = from; i < to; ++i) *dst++ = work[(i - j.s) * w + l];
    }
  };
  const int nthreads = std::min<int>(threads_, static_cast<int>(tasks.size()));
  auto& work = *work_;
  if (work.size() < static_cast<std::size_t>(std::max(1, nthreads)))
    work.resize(std::max(1, nthreads));  // kept between batches: no fresh pages each time
  parallel_queue(tasks.size(), nthreads,
                 [&](std::size_t i, std::size_t worker) { do_task(tasks[i], work[worker]); });
}

// ---- RecordLengthCheck ----

Eigen::Index min_record_frames(double low_edge, double rate, Eigen::Index padlen) {
  Eigen::Index n = padlen + 1;
  // rate / low_edge to a relative 1e-12: a record of exactly one period passes.
  if (low_edge > 0)
    n = std::max(n, static_cast<Eigen::Index>(std::ceil(rate / low_edge * (1 - 1e-12))));
  return n;
}

RecordLengthCheck::RecordLengthCheck(std::unique_ptr<stage::Kernel> k, Rule rule)
    : k_(std::move(k)), rule_(std::move(rule)) {}

Eigen::MatrixXd RecordLengthCheck::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  frames_ += x.rows();
  return k_->push(x);
}

Eigen::MatrixXd RecordLengthCheck::finish() {
  // Only where the period is wanted: a record that holds it but not the padding gets the
  // wrapped filter's own error, which says how to shorten the padding.
  const Eigen::Index need = min_record_frames(rule_.low_edge, rule_.rate, rule_.padlen);
  if (rule_.low_edge > 0 && frames_ < min_record_frames(rule_.low_edge, rule_.rate, 0)) {
    const std::string u = rule_.axis_unit, f = u == "s" ? " Hz" : " cycles/m";
    auto length = [&](Eigen::Index n) {  // 4 digits: the samples give the rest
      std::ostringstream o;
      o << std::setprecision(4) << static_cast<double>(n) / rule_.rate;
      return o.str() + " " + u + " (" + std::to_string(n) + " samples)";
    };
    throw DataError(
        "the record, " + length(frames_) + ", is shorter than the " + length(need) +
        " it needs: one period of the " + rule_.what + " at " + format_number(rule_.low_edge) + f +
        (need > rule_.padlen + 1
             ? ""
             : " and more samples than the zero-phase padding of " + std::to_string(rule_.padlen)));
  }
  return k_->finish();
}

// ---- CausalFilter ----

CausalFilter::CausalFilter(Sos sos, int channels)
    : sos_(std::move(sos)), state_(channels, Zi::Zero(sos_.rows(), 2)) {}

Eigen::MatrixXd CausalFilter::push(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  Eigen::MatrixXd y = x;
  process(y);
  return y;
}

void CausalFilter::process(Eigen::Ref<Eigen::MatrixXd> x) {
  if (x.cols() != static_cast<Eigen::Index>(state_.size()))
    throw DataError("CausalFilter: wrong number of channels");
  for (Eigen::Index c = 0; c < x.cols(); ++c)
    sosfilt_inplace(sos_, x.col(c).data(), x.rows(), state_[c]);
}

}  // namespace rtw::dsp
