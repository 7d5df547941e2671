// Track profiles: German spectrum irregularity, ISO 3095 roughness, discrete defects.
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "rtw/dsp/fft.hpp"
#include "rtw/synth/synth.hpp"

namespace rtw::synth {

namespace {
constexpr double kPi = std::numbers::pi;

std::uint64_t splitmix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
std::uint64_t rotl(std::uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

// Inverse real FFT of a one-sided set of harmonics: z_n = sum_k a_k cos(2 pi k n / N + phi_k),
// given as c_k = a_k e^{i phi_k} for k = 0..N/2.
Eigen::VectorXd synthesize(const std::vector<std::complex<double>>& c, std::size_t nfft,
                           Eigen::Index n) {
  // The whole (Hermitian) spectrum through the complex inverse, as the data sets were drawn, so
  // their bytes stay the same.
  Eigen::VectorXcd spectrum = Eigen::VectorXcd::Zero(static_cast<Eigen::Index>(nfft));
  const double half = 0.5 * static_cast<double>(nfft);  // the inverse divides by N
  for (std::size_t k = 1; k < c.size() && k < nfft / 2; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    spectrum[i] = half * c[k];
    spectrum[static_cast<Eigen::Index>(nfft) - i] = std::conj(spectrum[i]);
  }
  return dsp::ifft(spectrum).real().head(n);
}

std::size_t fft_size(Eigen::Index n) {
  std::size_t m = 1;
  while (m < static_cast<std::size_t>(n)) m <<= 1;
  return m;
}
}  // namespace

Rng::Rng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  std::uint64_t x = seed;
  splitmix(x);
  x ^= stream * 0xd1b54a32d192ed03ULL;
  splitmix(x);
  x ^= index * 0x8cb92ba72f3d8dd7ULL;
  for (auto& s : s_) s = splitmix(x);
}

std::uint64_t Rng::next() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9, t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() {
  return static_cast<double>(next() >> 11) * 0x1.0p-53;
}
double Rng::uniform(double lo, double hi) {
  return lo + (hi - lo) * uniform();
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = 0;
  while (u1 <= 0) u1 = uniform();
  const double u2 = uniform(), r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2 * kPi * u2);
  has_spare_ = true;
  return r * std::cos(2 * kPi * u2);
}

int Rng::poisson_like(double mean) {
  const int base = static_cast<int>(std::lround(mean));
  const double u = uniform();
  const int delta = base >= 2 ? (u < 0.25 ? -1 : (u < 0.75 ? 0 : 1)) : 0;
  return std::max(0, base + delta);
}

double GermanSpectrum::operator()(double w) const {
  return a_v * w_c * w_c / ((w * w + w_r * w_r) * (w * w + w_c * w_c));
}

GermanSpectrum GermanSpectrum::of(TrackClass c) {
  GermanSpectrum s;
  if (c == TrackClass::high) s.a_v = 1.080e-6;
  return s;
}

const std::vector<double>& iso3095_wavelengths() {
  static const std::vector<double> w = {0.4,   0.315, 0.25,   0.2,    0.16,  0.125,  0.1,   0.08,
                                        0.063, 0.05,  0.04,   0.0315, 0.025, 0.02,   0.016, 0.0125,
                                        0.01,  0.008, 0.0063, 0.005,  0.004, 0.00315};
  return w;
}

// ISO 3095:2013 limit, dB re 1 um: 17.1 at 40 cm, about -2 dB a band to 3.15 cm, then -0.6 dB a
// band to -11 dB at 3.15 mm.
const std::vector<double>& iso3095_levels() {
  static const std::vector<double> l = {17.1, 15.0, 13.0, 11.0, 9.0,   7.0,  4.9,  2.9,
                                        0.9,  -1.1, -3.2, -5.0, -5.6,  -6.2, -6.8, -7.4,
                                        -8.0, -8.6, -9.2, -9.8, -10.4, -11.0};
  return l;
}

double interpolate(const Grid& g, const Eigen::VectorXd& v, double x) {
  const double s = (x - g.x0) / g.dx;
  if (!(s > 0)) return v[0];
  if (s >= static_cast<double>(g.n - 1)) return v[g.n - 1];
  const Eigen::Index i = static_cast<Eigen::Index>(s);
  const double t = s - static_cast<double>(i);
  const double p0 = v[std::max<Eigen::Index>(i - 1, 0)], p1 = v[i], p2 = v[i + 1],
               p3 = v[std::min<Eigen::Index>(i + 2, g.n - 1)];
  // Catmull-Rom: C1, exact for cubics on the interior.
  return p1 +
         0.5 * t * (p2 - p0 + t * (2 * p0 - 5 * p1 + 4 * p2 - p3 + t * (3 * (p1 - p2) + p3 - p0)));
}

IrregularityPair irregularity(const Grid& grid, const GermanSpectrum& s, double lambda_min,
                              double lambda_max, double coherence_wavelength, Rng& rng) {
  const std::size_t nfft = fft_size(grid.n);
  const double period = static_cast<double>(nfft) * grid.dx, dw = 2 * kPi / period;
  const double w0 = 2 * kPi / coherence_wavelength;
  std::vector<std::complex<double>> cl(nfft / 2 + 1), cr(nfft / 2 + 1);
  for (std::size_t k = 1; k <= nfft / 2; ++k) {
    const double w = dw * static_cast<double>(k), lambda = 2 * kPi / w;
    // Draw the phases for every bin, used or not, so the stream does not depend on the band.
    const double phi = 2 * kPi * rng.uniform(), dphi = (w / w0) * rng.normal();
    if (lambda < lambda_min || lambda > lambda_max) continue;
    const double a = std::sqrt(2.0 * s(w) * dw);  // variance a^2 / 2 = S(W) dW (one-sided)
    cl[k] = std::polar(a, phi);
    cr[k] = std::polar(a, phi + dphi);
  }
  return {synthesize(cl, nfft, grid.n), synthesize(cr, nfft, grid.n)};
}

Eigen::VectorXd roughness(const Grid& grid, double offset_db, Rng& rng) {
  const std::size_t nfft = fft_size(grid.n);
  const double period = static_cast<double>(nfft) * grid.dx;
  const auto& levels = iso3095_levels();
  std::vector<std::complex<double>> c(nfft / 2 + 1);
  for (std::size_t b = 0; b < levels.size(); ++b) {
    // Exact base-10 third-octave bands (IEC 61260): centre wavelength 10^(-(4 + b)/10) m (the
    // nominal 40 cm .. 3.15 mm), edges at 10^(+-1/20) of it, so adjacent bands share their edges.
    const double centre = std::pow(10.0, -(4.0 + static_cast<double>(b)) / 10.0);
    const double f_lo = std::pow(10.0, -0.05) / centre, f_hi = std::pow(10.0, 0.05) / centre;
    const auto k_lo = static_cast<std::size_t>(std::ceil(f_lo * period));
    const auto k_hi = std::min(static_cast<std::size_t>(std::ceil(f_hi * period)), nfft / 2);
    if (k_hi <= k_lo) continue;
    const double rms = 1e-6 * std::pow(10.0, (levels[b] + offset_db) / 20.0);
    const double a = rms * std::sqrt(2.0 / static_cast<double>(k_hi - k_lo));
    for (std::size_t k = k_lo; k < k_hi; ++k) c[k] = std::polar(a, 2 * kPi * rng.uniform());
  }
  return synthesize(c, nfft, grid.n);
}

std::string to_string(DefectKind k) {
  switch (k) {
    case DefectKind::weld:
      return "weld";
    case DefectKind::dipped_joint:
      return "dipped_joint";
    case DefectKind::squat:
      return "squat";
    case DefectKind::corrugation:
      return "corrugation";
  }
  return "?";
}

double Defect::height(double x) const {
  const double xi = (x - position) / length;  // -0.5 .. 0.5 inside
  if (std::abs(xi) >= 0.5) return 0.0;
  switch (kind) {
    case DefectKind::weld:
    case DefectKind::squat:
      return -depth * 0.5 * (1 + std::cos(2 * kPi * xi));  // raised cosine
    case DefectKind::dipped_joint: {
      const double r = 1 - 2 * std::abs(xi);  // a cusp at the joint: the dip angle 4 depth / length
      return -depth * r * r;
    }
    case DefectKind::corrugation: {
      const double ramp = std::min(0.25, 0.25 * length), d = (0.5 - std::abs(xi)) * length;
      const double taper = d >= ramp ? 1.0 : 0.5 * (1 - std::cos(kPi * d / ramp));
      return depth * taper * std::sin(2 * kPi * (x - position) / wavelength);
    }
  }
  return 0.0;
}

std::vector<Defect> random_defects(int rail, double lo, double hi, Rng& rng) {
  const double span = hi - lo;
  std::vector<Defect> out;
  auto place = [&](Defect d) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      d.position = rng.uniform(lo + d.length / 2, hi - d.length / 2);
      const bool clear = std::none_of(out.begin(), out.end(), [&](const Defect& e) {
        return std::abs(e.position - d.position) < 0.5 * (e.length + d.length) + 0.2;
      });
      if (clear) {
        out.push_back(d);
        return;
      }
    }
  };
  if (span < 3) return out;
  const int welds = std::max(1, rng.poisson_like(span / 20));
  const int joints = std::max(1, rng.poisson_like(span / 100));
  const int squats = std::max(1, rng.poisson_like(span / 25));
  for (int i = 0; i < joints; ++i) {
    Defect d{rail, DefectKind::dipped_joint};
    d.length = rng.uniform(0.8, 1.2);
    d.depth = rng.uniform(1e-3, 3e-3);
    place(d);
  }
  if (span >= 10) {
    Defect d{rail, DefectKind::corrugation};
    d.length = rng.uniform(2.0, std::min(5.0, span / 5));
    d.wavelength = rng.uniform(0.03, 0.08);
    d.depth = rng.uniform(10e-6, 50e-6);
    place(d);
  }
  for (int i = 0; i < welds; ++i) {
    Defect d{rail, DefectKind::weld};
    d.length = rng.uniform(0.2, 1.0);
    d.depth = rng.uniform(0.1e-3, 0.5e-3) * (rng.uniform() < 0.5 ? 1 : -1);
    place(d);
  }
  for (int i = 0; i < squats; ++i) {
    Defect d{rail, DefectKind::squat};
    d.length = rng.uniform(0.02, 0.04);
    d.depth = rng.uniform(0.1e-3, 0.3e-3);
    place(d);
  }
  std::sort(out.begin(), out.end(),
            [](const Defect& a, const Defect& b) { return a.position < b.position; });
  return out;
}

Eigen::VectorXd defect_profile(const Grid& grid, const std::vector<Defect>& defects) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(grid.n);
  for (const auto& d : defects) {
    const auto i0 = std::max<Eigen::Index>(
        0, static_cast<Eigen::Index>(std::floor((d.position - d.length / 2 - grid.x0) / grid.dx)));
    const auto i1 = std::min<Eigen::Index>(
        grid.n - 1,
        static_cast<Eigen::Index>(std::ceil((d.position + d.length / 2 - grid.x0) / grid.dx)));
    for (Eigen::Index i = i0; i <= i1; ++i) z[i] += d.height(grid.x(i));
  }
  return z;
}

}  // namespace rtw::synth
