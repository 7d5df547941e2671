// rtw-align's drift mode: windowed correlation against the reference warped by the current
// curve, then a robust penalised piecewise-linear fit (Ceres, Huber loss) through the local
// shifts; windows with a weak or ambiguous peak, or inconsistent with their neighbours, are left
// out, and a journey where too few windows remain is reported as unresolved.
#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "rtw/align/drift.hpp"
#include "rtw/align/xcorr.hpp"
#include "rtw/cli/cli.hpp"
#include "rtw/dsp/fft.hpp"
#include "rtw/error.hpp"
#include "rtw/parallel.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::align {
namespace {

// A local shift s at fraction w between knots k and k + 1, in units of the noise scale.
struct DataResidual {
  double w, s, scale;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = ((1 - w) * a[0] + w * b[0] - s) / scale;
    return true;
  }
};

// The second difference of three knots over the allowed curvature: a smoothness penalty.
struct SmoothResidual {
  double weight;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    r[0] = (a[0] - 2.0 * b[0] + c[0]) * weight;
    return true;
  }
};

// Threads for the windows (the machine this is measured on has two cores).
constexpr std::size_t kThreads = 2;

// The scale of a local shift's error the Huber loss treats as ordinary (m).
constexpr double kShiftNoise = 0.003;

// The knot pair and weight of a window at `distance`.
std::pair<std::size_t, double> locate(const DriftCurve& curve, double distance) {
  const double u = std::clamp((distance - curve.start) / curve.spacing, 0.0,
                              static_cast<double>(curve.values.size() - 1));
  const auto k = std::min(static_cast<std::size_t>(u), curve.values.size() - 2);
  return {k, u - static_cast<double>(k)};
}

// The curvature scale chosen by generalised cross-validation (Craven and Wahba 1979) of the
// linear penalised fit, on every stride-th accepted window so that the local shifts it sees do
// not share samples (overlapping windows have correlated errors, which GCV would follow).
// M = A'A + lambda D'D is banded (A has two entries a row, D three), so the hat matrix's trace
// and H s come from a sparse factorisation: one solve per used window, each O(knots).
double gcv_curvature(const std::vector<DriftWindow>& windows, const DriftCurve& curve,
                     std::size_t stride) {
  std::vector<const DriftWindow*> used;
  for (std::size_t i = 0; i < windows.size(); i += stride)
    if (windows[i].accepted) used.push_back(&windows[i]);
  const auto m = static_cast<Eigen::Index>(used.size());
  const auto K = static_cast<Eigen::Index>(curve.values.size());
  std::vector<Eigen::Triplet<double>> at, dt;
  Eigen::VectorXd s(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    auto [k, w] = locate(curve, used[static_cast<std::size_t>(i)]->distance);
    at.emplace_back(i, static_cast<Eigen::Index>(k), 1 - w);
    at.emplace_back(i, static_cast<Eigen::Index>(k) + 1, w);
    s[i] = used[static_cast<std::size_t>(i)]->shift;
  }
  const double k2 = curve.spacing * curve.spacing;
  for (Eigen::Index k = 0; k + 2 < K; ++k)
    dt.emplace_back(k, k, 1 / k2), dt.emplace_back(k, k + 1, -2 / k2),
        dt.emplace_back(k, k + 2, 1 / k2);
  Eigen::SparseMatrix<double> A(m, K), D(std::max<Eigen::Index>(K - 2, 0), K);
  A.setFromTriplets(at.begin(), at.end());
  D.setFromTriplets(dt.begin(), dt.end());
  const Eigen::SparseMatrix<double> AtA = A.transpose() * A, DtD = D.transpose() * D;
  const Eigen::MatrixXd At = Eigen::MatrixXd(A.transpose());
  double best = 1e-4, best_score = std::numeric_limits<double>::infinity();
  for (double kappa : {1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2}) {
    const double lambda = kShiftNoise * kShiftNoise / (kappa * kappa);
    const Eigen::SparseMatrix<double> M = AtA + lambda * DtD;
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(M);
    if (ldlt.info() != Eigen::Success) continue;
    const Eigen::MatrixXd X = ldlt.solve(At);  // K x m: M^-1 A'
    double trace = 0;                          // trace(A M^-1 A')
    for (int k = 0; k < A.outerSize(); ++k)
      for (Eigen::SparseMatrix<double>::InnerIterator it(A, k); it; ++it)
        trace += it.value() * X(it.col(), it.row());
    const Eigen::VectorXd fit = A * ldlt.solve(Eigen::VectorXd(A.transpose() * s));
    const double dof = static_cast<double>(m) - trace;
    if (!(dof > 1)) continue;
    const double score = static_cast<double>(m) * (s - fit).squaredNorm() / (dof * dof);
    if (score < best_score) best_score = score, best = kappa;
  }
  return best;
}

void fit_curve(const std::vector<DriftWindow>& windows, const DriftOptions& o, DriftCurve& curve,
               double curvature) {
  ceres::Problem problem;
  std::vector<double>& v = curve.values;
  for (double& x : v) problem.AddParameterBlock(&x, 1);
  for (const auto& w : windows) {
    if (!w.accepted) continue;
    const double u = std::clamp((w.distance - curve.start) / curve.spacing, 0.0,
                                static_cast<double>(v.size() - 1));
    const auto k = std::min(static_cast<std::size_t>(u), v.size() - 2);
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<DataResidual, 1, 1, 1>(
            new DataResidual{u - static_cast<double>(k), w.shift, kShiftNoise}),
        new ceres::HuberLoss(1.0), &v[k], &v[k + 1]);
  }
  // Penalty (c[k-1] - 2 c[k] + c[k+1]) / K^2 / curvature: one unit where the curve bends by the
  // allowed curvature, as a data residual is one unit at the shift noise.
  (void)o;
  const double weight = 1.0 / (curvature * curve.spacing * curve.spacing);
  for (std::size_t k = 1; k + 1 < v.size(); ++k)
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<SmoothResidual, 1, 1, 1, 1>(new SmoothResidual{weight}),
        nullptr, &v[k - 1], &v[k], &v[k + 1]);
  ceres::Solver::Options so;
  // The normal equations are banded: sparse Cholesky where Ceres has it, dense QR otherwise.
  so.linear_solver_type = ceres::DENSE_QR;
  for (auto lib : {ceres::SUITE_SPARSE, ceres::EIGEN_SPARSE})
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(lib)) {
      so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      so.sparse_linear_algebra_library_type = lib;
      break;
    }
  // SILENT stops the progress lines, not glog's LOG(ERROR) of some terminations ("Number of
  // consecutive invalid steps..."): raised once to FATAL, so a message stays one rtw line.
  static const bool quiet = (FLAGS_minloglevel = google::GLOG_FATAL, true);
  (void)quiet;
  so.logging_type = ceres::SILENT;
  so.max_num_iterations = 50;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
}

// Linear interpolation of r (grid ref0 + i h) at x; NaN outside the grid.
double sample(const Eigen::VectorXd& r, double ref0, double h, double x) {
  const double u = (x - ref0) / h;
  if (!(u >= 0) || u > static_cast<double>(r.size() - 1)) return std::nan("");
  const auto i = std::min(static_cast<Eigen::Index>(u), r.size() - 2);
  const double f = u - static_cast<double>(i);
  return (1 - f) * r[i] + f * r[i + 1];
}

// The local shifts of one pass: each window of the signals against the references warped by
// `curve` (sampled at x - curve(x)), searched +-L samples about it.
std::vector<DriftWindow> local_shifts(const std::vector<Eigen::VectorXd>& signals, double x0,
                                      const std::vector<Eigen::VectorXd>& references, double ref0,
                                      double h, const DriftCurve& curve, double search,
                                      const DriftOptions& o) {
  const Eigen::Index n = signals[0].size();
  const auto L = static_cast<Eigen::Index>(std::ceil(search / h));
  const auto N = static_cast<Eigen::Index>(std::llround(o.window / h));
  const auto hop = std::max<Eigen::Index>(1, std::llround(o.hop / h));
  // Warped references for grid indices -L .. n + L - 1 (storage index j + L).
  std::vector<Eigen::VectorXd> warped;
  for (const auto& r : references) {
    Eigen::VectorXd u(n + 2 * L);
    for (Eigen::Index j = 0; j < u.size(); ++j) {
      const double x = x0 + static_cast<double>(j - L) * h;
      u[j] = sample(r, ref0, h, x - curve(x));
    }
    warped.push_back(std::move(u));
  }
  // The windows are independent: split them over up to kThreads threads, each its own range.
  std::vector<Eigen::Index> starts;
  for (Eigen::Index j0 = 0; j0 + N <= n; j0 += hop) starts.push_back(j0);
  std::vector<std::optional<DriftWindow>> found(starts.size());
  auto work = [&](std::size_t lo, std::size_t hi) {
    for (std::size_t k = lo; k < hi; ++k) {
      const Eigen::Index j0 = starts[k];
      bool inside = true;
      for (const auto& u : warped) inside = inside && u.segment(j0, N + 2 * L).allFinite();
      if (!inside) continue;  // the reference does not cover this window
      Eigen::VectorXd c = Eigen::VectorXd::Zero(2 * L + 1);
      for (std::size_t p = 0; p < signals.size(); ++p)
        c += local_correlation(warped[p].segment(j0, N + 2 * L), signals[p].segment(j0, N),
                               static_cast<int>(L));
      c /= static_cast<double>(signals.size());
      const Shift s = find_peak(c, static_cast<int>(L));
      DriftWindow w;
      w.distance = x0 + (static_cast<double>(j0) + 0.5 * static_cast<double>(N - 1)) * h;
      w.shift = curve(w.distance) - s.lag * h;
      w.peak = s.peak;
      w.confidence = s.confidence;
      w.reason = s.at_limit                      ? "at limit"
                 : s.peak < o.min_peak           ? "low peak"
                 : s.confidence < kLowConfidence ? "low confidence"
                                                 : "";
      w.accepted = w.reason.empty();
      found[k] = w;
    }
  };
  parallel_ranges(starts.size(),
                  static_cast<int>(std::clamp<std::size_t>(starts.size() / 64, 1, kThreads)), work);
  std::vector<DriftWindow> out;
  for (auto& w : found)
    if (w) out.push_back(std::move(*w));
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Marks accepted windows far from the curve as inconsistent; returns how many.
int reject_inconsistent(std::vector<DriftWindow>& windows, const DriftCurve& curve,
                        const DriftOptions& o) {
  std::vector<double> residuals;
  for (const auto& w : windows)
    if (w.accepted) residuals.push_back(std::abs(w.shift - curve(w.distance)));
  const double limit = std::max(o.tolerance, 4 * 1.4826 * median(residuals));
  int count = 0;
  for (auto& w : windows)
    if (w.accepted && std::abs(w.shift - curve(w.distance)) > limit) {
      w.accepted = false;
      w.reason = "inconsistent";
      ++count;
    }
  return count;
}

// x zero-padded by at least `pad` samples, its spectrum multiplied by g(f) (f the bin's
// frequency, 0 .. rate / 2, in the units of `rate`), transformed back: a real DFT in OpenCV's
// packed format, where the bins at 0 and rate / 2 are real (g's real part is used there).
template <class G>
Eigen::VectorXd filter_spectrum(const Eigen::VectorXd& x, double rate, Eigen::Index pad, G g) {
  const int size = dsp::cv_fast_size(static_cast<int>(x.size() + pad));
  Eigen::VectorXd m = dsp::cv_packed_rfft(x, size);
  double* s = m.data();
  const double df = rate / size;
  s[0] *= g(0.0).real();
  for (int k = 1; 2 * k < size; ++k) {
    const std::complex<double> c = std::complex<double>(s[2 * k - 1], s[2 * k]) * g(k * df);
    s[2 * k - 1] = c.real();
    s[2 * k] = c.imag();
  }
  if (size % 2 == 0) s[size - 1] *= g(0.5 * rate).real();
  return dsp::cv_packed_irfft(m).head(x.size());
}

}  // namespace

double PhaseDelay::operator()(double f) const {
  if (frequency.empty()) return 0;
  if (!(f > frequency.front())) return delay.front();
  if (f >= frequency.back()) return delay.back();
  const auto k = static_cast<std::size_t>(std::upper_bound(frequency.begin(), frequency.end(), f) -
                                          frequency.begin() - 1);
  const double w = (f - frequency[k]) / (frequency[k + 1] - frequency[k]);
  return (1 - w) * delay[k] + w * delay[k + 1];
}

PhaseDelay parse_phase_delay(const std::string& text) {
  PhaseDelay d;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto colon = item.find(':');
    if (colon == std::string::npos)
      throw UsageError("--phase-delay takes F:S pairs (Hz, s) separated by commas, not '" + item +
                       "'");
    const double f = cli::to_double("--phase-delay", item.substr(0, colon));
    const double s = cli::to_double("--phase-delay", item.substr(colon + 1));
    if (!(f > 0) || (!d.frequency.empty() && !(f > d.frequency.back())))
      throw UsageError("--phase-delay: the frequencies must be positive and increasing");
    if (!(std::abs(s) <= 1)) throw UsageError("--phase-delay: a delay must lie in [-1, 1] s");
    d.frequency.push_back(f);
    d.delay.push_back(s);
  }
  if (d.empty()) throw UsageError("--phase-delay needs at least one F:S pair");
  return d;
}

Eigen::VectorXd advance(const Eigen::VectorXd& x, double rate, const PhaseDelay& tau) {
  double most = 0;
  for (double s : tau.delay) most = std::max(most, std::abs(s));
  // Room for the largest advance at both ends, so nothing wraps around onto the signal.
  const auto pad = static_cast<Eigen::Index>(std::ceil(2 * most * rate)) + 16;
  return filter_spectrum(
      x, rate, pad, [&](double f) { return std::polar(1.0, 2 * std::numbers::pi * f * tau(f)); });
}

Eigen::VectorXd remove_sleeper_lines(const Eigen::VectorXd& x, double rate, double spacing,
                                     double k_max) {
  const double first = 1 / spacing;
  const int lines = static_cast<int>(std::floor(k_max * (1 + kSleeperNotch) / first));
  if (lines < 1) return x;
  // The notch's impulse response lasts about 1 / (its width): pad by a few of those.
  const auto pad = static_cast<Eigen::Index>(std::ceil(4 * rate / (kSleeperNotch * first)));
  return filter_spectrum(x, rate, pad, [&](double k) {
    double gain = 1;
    for (int h = 1; h <= lines; ++h) {
      const double u = std::abs(k - h * first) / (kSleeperNotch * h * first);
      if (u < 1) gain *= 0.5 - 0.5 * std::cos(std::numbers::pi * u);
    }
    return std::complex<double>(gain, 0);
  });
}

double DriftCurve::operator()(double x) const {
  if (values.empty()) return 0;
  const double u = (x - start) / spacing;
  if (!(u > 0)) return values.front();
  if (u >= static_cast<double>(values.size() - 1)) return values.back();
  const auto k = static_cast<std::size_t>(u);
  const double f = u - static_cast<double>(k);
  return (1 - f) * values[k] + f * values[k + 1];
}

void validate(const DriftOptions& o) {
  auto check = [](bool ok, const char* what) {
    if (!ok) throw UsageError(what);
  };
  check(o.window >= 0.5 && o.window <= 1000, "--drift-window must lie in [0.5, 1000] m");
  // (At least 1 cm: the windows are length / hop, and a hop of 1e-300 m would never end.)
  check(o.hop >= 0.01 && o.hop <= o.window, "--drift-hop must lie in [0.01, window] m");
  check(o.search > 0 && o.search <= 5, "--drift-search must lie in (0, 5] m");
  check(o.refine > 0 && o.refine <= o.search, "--drift-refine must lie in (0, search] m");
  check(o.knots >= 0.1 && o.knots <= 1000, "--drift-knots must lie in [0.1, 1000] m");
  check(o.curvature >= 0 && o.curvature <= 10,
        "--drift-curvature must lie in [0, 10] 1/m (0: chosen by cross-validation)");
}

DriftResult estimate_drift(const std::vector<Eigen::VectorXd>& signals, double x0,
                           const std::vector<Eigen::VectorXd>& references, double ref0, double h,
                           double rigid_shift, const DriftOptions& o) {
  validate(o);
  DriftResult result;
  const double length = static_cast<double>(signals.at(0).size() - 1) * h;
  DriftCurve curve;
  curve.start = x0;
  const auto knots = static_cast<std::size_t>(std::ceil(length / o.knots)) + 1;
  curve.spacing = knots > 1 ? length / static_cast<double>(knots - 1) : 1.0;
  curve.values.assign(std::max<std::size_t>(knots, 2), rigid_shift);
  for (int pass = 0; pass < o.passes; ++pass) {
    std::vector<DriftWindow> windows =
        local_shifts(signals, x0, references, ref0, h, curve, pass == 0 ? o.search : o.refine, o);
    const auto accepted = [&] {
      return std::count_if(windows.begin(), windows.end(),
                           [](const DriftWindow& w) { return w.accepted; });
    };
    result.windows = windows;
    result.rejected = static_cast<int>(windows.size()) - static_cast<int>(accepted());
    if (windows.size() < 4) {
      result.reason = "the journey is too short for " + std::to_string(4) + " windows of " +
                      format_number(o.window) + " m";
      return result;
    }
    if (static_cast<double>(accepted()) < o.min_accepted * static_cast<double>(windows.size())) {
      result.reason = "only " + std::to_string(accepted()) + " of " +
                      std::to_string(windows.size()) + " windows correlate clearly";
      return result;
    }
    DriftCurve fitted = curve;
    const auto stride = static_cast<std::size_t>(std::max(1.0, std::round(o.window / o.hop)));
    result.curvature = o.curvature > 0 ? o.curvature : gcv_curvature(windows, curve, stride);
    fit_curve(windows, o, fitted, result.curvature);
    if (reject_inconsistent(windows, fitted, o) > 0) {
      if (!(o.curvature > 0)) result.curvature = gcv_curvature(windows, curve, stride);
      fit_curve(windows, o, fitted, result.curvature);
    }
    result.windows = windows;
    result.rejected = static_cast<int>(windows.size()) - static_cast<int>(accepted());
    if (static_cast<double>(accepted()) < o.min_accepted * static_cast<double>(windows.size())) {
      result.reason = "only " + std::to_string(accepted()) + " of " +
                      std::to_string(windows.size()) + " windows agree on one smooth drift";
      return result;
    }
    curve = fitted;
  }
  double sum = 0;
  int accepted = 0;
  for (auto& w : result.windows) {
    w.fitted = curve(w.distance);
    if (w.accepted) {
      sum += (w.shift - w.fitted) * (w.shift - w.fitted);
      ++accepted;
    }
  }
  result.residual_rms = std::sqrt(sum / std::max(1, accepted));
  result.curve = curve;
  result.resolved = true;
  return result;
}

}  // namespace rtw::align
