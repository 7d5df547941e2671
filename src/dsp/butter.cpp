// Butterworth design, following SciPy 1.10 step by step (scipy/signal/_filter_design.py:
// buttap, lp2*_zpk, bilinear_zpk, zpk2sos) so that the sections agree with a user's SciPy script
// to rounding (rtw/dsp/filter.hpp). Running the sections is filter.cpp.
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <numeric>

#include "rtw/dsp/filter.hpp"
#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::dsp {

namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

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

}  // namespace rtw::dsp
