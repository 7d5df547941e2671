// Butterworth design and filtering, following SciPy 1.10 step by step (scipy/signal/_filter_
// design.py: buttap, lp2*_zpk, bilinear_zpk, zpk2sos; _signaltools.py: sosfilt_zi, sosfiltfilt)
// so that the numbers agree with a user's SciPy script to rounding.
#include "rtw/dsp/filter.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/dsp/channels.hpp"

#include <sys/mman.h>

#include <cstdlib>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <numeric>

#include "rtw/error.hpp"
#include "rtw/parallel.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

namespace {

using cd = std::complex<double>;
using Zi = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
constexpr double kPi = std::numbers::pi;
constexpr int kMaxSections = 40;
// Samples the constructor may reserve in advance over all channels (512 MB).
constexpr std::size_t kReserveSamples = std::size_t{64} << 20;

struct Zpk {
  std::vector<cd> z, p;
  double k = 1;
};

cd prod(const std::vector<cd>& v, double sign) {
  cd r = 1;
  for (auto x : v) r *= sign * x;
  return r;
}

// scipy.signal.buttap: poles on the unit circle in the left half plane.
Zpk buttap(int n) {
  Zpk f;
  for (int m = -n + 1; m < n; m += 2) f.p.push_back(-std::exp(cd(0, kPi * m / (2.0 * n))));
  return f;
}

Zpk lp2lp(const Zpk& f, double wo) {
  Zpk r;
  for (auto z : f.z) r.z.push_back(wo * z);
  for (auto p : f.p) r.p.push_back(wo * p);
  r.k = f.k * std::pow(wo, static_cast<double>(f.p.size() - f.z.size()));
  return r;
}

Zpk lp2hp(const Zpk& f, double wo) {
  Zpk r;
  for (auto z : f.z) r.z.push_back(wo / z);
  for (auto p : f.p) r.p.push_back(wo / p);
  for (std::size_t i = f.z.size(); i < f.p.size(); ++i) r.z.push_back(0.0);
  r.k = f.k * (prod(f.z, -1) / prod(f.p, -1)).real();
  return r;
}

Zpk lp2bp(const Zpk& f, double wo, double bw) {
  Zpk r;
  auto split = [&](const std::vector<cd>& v, std::vector<cd>& out) {
    std::vector<cd> lp;
    for (auto x : v) lp.push_back(x * bw / 2.0);
    for (auto x : lp) out.push_back(x + std::sqrt(x * x - wo * wo));
    for (auto x : lp) out.push_back(x - std::sqrt(x * x - wo * wo));
  };
  split(f.z, r.z);
  split(f.p, r.p);
  const std::size_t degree = f.p.size() - f.z.size();
  for (std::size_t i = 0; i < degree; ++i) r.z.push_back(0.0);
  r.k = f.k * std::pow(bw, static_cast<double>(degree));
  return r;
}

Zpk lp2bs(const Zpk& f, double wo, double bw) {
  Zpk r;
  auto split = [&](const std::vector<cd>& v, std::vector<cd>& out) {
    std::vector<cd> hp;
    for (auto x : v) hp.push_back((bw / 2.0) / x);
    for (auto x : hp) out.push_back(x + std::sqrt(x * x - wo * wo));
    for (auto x : hp) out.push_back(x - std::sqrt(x * x - wo * wo));
  };
  split(f.z, r.z);
  split(f.p, r.p);
  const std::size_t degree = f.p.size() - f.z.size();
  for (std::size_t i = 0; i < degree; ++i) r.z.push_back(cd(0, wo));
  for (std::size_t i = 0; i < degree; ++i) r.z.push_back(cd(0, -wo));
  r.k = f.k * (prod(f.z, -1) / prod(f.p, -1)).real();
  return r;
}

Zpk bilinear(const Zpk& f, double fs) {
  const double fs2 = 2.0 * fs;
  Zpk r;
  for (auto z : f.z) r.z.push_back((fs2 + z) / (fs2 - z));
  for (auto p : f.p) r.p.push_back((fs2 + p) / (fs2 - p));
  for (std::size_t i = f.z.size(); i < f.p.size(); ++i) r.z.push_back(-1.0);
  cd num = 1, den = 1;
  for (auto z : f.z) num *= fs2 - z;
  for (auto p : f.p) den *= fs2 - p;
  r.k = f.k * (num / den).real();
  return r;
}

// scipy.signal._filter_design._cplxreal: complex values with positive imaginary part (one of
// each conjugate pair, averaged with its partner) followed by the real ones, sorted.
std::vector<cd> cplxreal(std::vector<cd> v) {
  const double tol = 100 * std::numeric_limits<double>::epsilon();
  std::stable_sort(v.begin(), v.end(), [](cd a, cd b) {
    if (a.real() != b.real()) return a.real() < b.real();
    return std::abs(a.imag()) < std::abs(b.imag());
  });
  std::vector<cd> re, zp, zn;
  for (auto x : v) {
    if (std::abs(x.imag()) <= tol * std::abs(x))
      re.push_back(x.real());
    else if (x.imag() > 0)
      zp.push_back(x);
    else
      zn.push_back(x);
  }
  if (zp.size() != zn.size())
    throw DataError("Array contains complex value with no matching conjugate.");
  // Runs of (nearly) equal real part are sorted by |imag|.
  auto sort_runs = [&](std::vector<cd>& w) {
    std::size_t i = 0;
    while (i < w.size()) {
      std::size_t j = i;
      while (j + 1 < w.size() && zp[j + 1].real() - zp[j].real() <= tol * std::abs(zp[j])) ++j;
      std::stable_sort(w.begin() + i, w.begin() + j + 1,
                       [](cd a, cd b) { return std::abs(a.imag()) < std::abs(b.imag()); });
      i = j + 1;
    }
  };
  sort_runs(zp);
  sort_runs(zn);
  std::vector<cd> out;
  for (std::size_t i = 0; i < zp.size(); ++i) out.push_back((zp[i] + std::conj(zn[i])) / 2.0);
  for (auto x : re) out.push_back(x);
  return out;
}

bool is_real(cd x) {
  return x.imag() == 0;
}

std::size_t idx_worst(const std::vector<cd>& p) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (std::abs(1 - std::abs(p[i])) < std::abs(1 - std::abs(p[best]))) best = i;
  return best;
}

enum class Which { real, complex, any };
std::size_t nearest(const std::vector<cd>& from, cd to, Which which) {
  std::vector<std::size_t> order(from.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::abs(from[a] - to) < std::abs(from[b] - to);
  });
  for (auto i : order) {
    if (which == Which::any) return i;
    if (is_real(from[i]) == (which == Which::real)) return i;
  }
  throw DataError("zpk2sos: no zero to pair");
}

// Coefficients of (x - r1)(x - r2) as numpy.poly gives them (real part).
void poly2(cd r1, cd r2, double* c) {
  c[0] = 1;
  c[1] = (-r1 + -r2).real();
  c[2] = ((-r1) * (-r2)).real();
}

// scipy.signal.zpk2sos(z, p, k, pairing='nearest') for a digital filter.
Sos zpk2sos(Zpk f) {
  auto& z = f.z;
  auto& p = f.p;
  while (p.size() < z.size()) p.push_back(0.0);
  while (z.size() < p.size()) z.push_back(0.0);
  const std::size_t n_sections = (p.size() + 1) / 2;
  if (p.size() % 2 == 1) {
    p.push_back(0.0);
    z.push_back(0.0);
  }
  z = cplxreal(z);
  p = cplxreal(p);
  Sos sos = Sos::Zero(static_cast<Eigen::Index>(n_sections), 6);
  auto count_real = [](const std::vector<cd>& v) {
    return std::count_if(v.begin(), v.end(), is_real);
  };
  auto take = [](std::vector<cd>& v, std::size_t i) {
    cd x = v[i];
    v.erase(v.begin() + static_cast<std::ptrdiff_t>(i));
    return x;
  };
  for (std::ptrdiff_t si = static_cast<std::ptrdiff_t>(n_sections) - 1; si >= 0; --si) {
    double* row = sos.row(si).data();
    cd p1 = take(p, idx_worst(p));
    if (is_real(p1) && count_real(p) == 0) {
      // Special case (1): the last remaining real pole, paired with the nearest real zero.
      cd z1 = take(z, nearest(z, p1, Which::real));
      poly2(z1, 0.0, row);
      poly2(p1, 0.0, row + 3);
    } else if (p.size() + 1 == z.size() && !is_real(p1) && count_real(p) == 1 &&
               count_real(z) == 1) {
      // Special case (2): a complex pole must take a complex zero.
      cd z1 = take(z, nearest(z, p1, Which::complex));
      poly2(z1, std::conj(z1), row);
      poly2(p1, std::conj(p1), row + 3);
    } else {
      cd p2;
      if (is_real(p1)) {
        std::vector<std::size_t> real_idx;
        std::vector<cd> reals;
        for (std::size_t i = 0; i < p.size(); ++i)
          if (is_real(p[i])) real_idx.push_back(i), reals.push_back(p[i]);
        p2 = take(p, real_idx[idx_worst(reals)]);
      } else {
        p2 = std::conj(p1);
      }
      poly2(p1, p2, row + 3);
      if (!z.empty()) {
        cd z1 = take(z, nearest(z, p1, Which::any));
        if (!is_real(z1)) {
          poly2(z1, std::conj(z1), row);
        } else if (!z.empty()) {
          cd z2 = take(z, nearest(z, p1, Which::real));
          poly2(z1, z2, row);
        } else {
          row[0] = 0, row[1] = 1, row[2] = -z1.real();
        }
      } else {
        row[0] = 0, row[1] = 0, row[2] = 1;
      }
    }
  }
  sos.row(0).head<3>() *= f.k;
  return sos;
}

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

BandType parse_band_type(const std::string& name) {
  if (name == "lowpass") return BandType::lowpass;
  if (name == "highpass") return BandType::highpass;
  if (name == "bandpass") return BandType::bandpass;
  if (name == "bandstop") return BandType::bandstop;
  throw UsageError("band type must be lowpass, highpass, bandpass or bandstop, not '" + name + "'");
}

PadType parse_pad_type(const std::string& name) {
  if (name == "odd") return PadType::odd;
  if (name == "even") return PadType::even;
  if (name == "constant") return PadType::constant;
  if (name == "none") return PadType::none;
  throw UsageError("--pad must be odd, even, constant or none, not '" + name + "'");
}

Sos design_butterworth(int order, BandType type, const std::vector<double>& cutoffs, double rate) {
  if (order < 1 || order > 20)
    throw UsageError("filter order must be 1..20, not " + std::to_string(order));
  if (!(rate > 0) || !std::isfinite(rate)) throw UsageError("the sample rate must be positive");
  const bool band = type == BandType::bandpass || type == BandType::bandstop;
  if (cutoffs.size() != (band ? 2u : 1u))
    throw UsageError(band ? "a band filter needs two cut-offs LO HI" : "give one cut-off");
  const double nyq = rate / 2;
  for (double f : cutoffs)
    if (!(f > 0) || !(f < nyq))
      throw UsageError("cut-off " + format_number(f) + " must be above 0 and below the Nyquist " +
                       "frequency " + format_number(nyq) + " (rate " + format_number(rate) + ")");
  if (band && !(cutoffs[0] < cutoffs[1]))
    throw UsageError("band edges must satisfy LO < HI, not " + format_number(cutoffs[0]) +
                     " >= " + format_number(cutoffs[1]));
  // iirfilter: normalise to Nyquist, prewarp with fs = 2, transform, bilinear with fs = 2.
  std::vector<double> warped;
  for (double f : cutoffs) {
    const double wn = 2 * f / rate;
    warped.push_back(2 * 2.0 * std::tan(kPi * wn / 2.0));
  }
  Zpk f = buttap(order);
  switch (type) {
    case BandType::lowpass:
      f = lp2lp(f, warped[0]);
      break;
    case BandType::highpass:
      f = lp2hp(f, warped[0]);
      break;
    case BandType::bandpass:
      f = lp2bp(f, std::sqrt(warped[0] * warped[1]), warped[1] - warped[0]);
      break;
    case BandType::bandstop:
      f = lp2bs(f, std::sqrt(warped[0] * warped[1]), warped[1] - warped[0]);
      break;
  }
  return zpk2sos(bilinear(f, 2.0));
}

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
    const cd d = std::sqrt(cd(a1 * a1 - 4 * a2, 0));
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
