// rtw-align's drift mode: windowed correlation against the reference warped by the current
// curve, then a robust penalised piecewise-linear fit (Ceres, Huber loss) through the local
// shifts; windows with a weak or ambiguous peak, or inconsistent with their neighbours, are left
// out, and a journey where too few windows remain is reported as unresolved.
#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>

#include "rtw/align/drift.hpp"
#include "rtw/align/xcorr.hpp"
#include "rtw/error.hpp"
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
double gcv_curvature(const std::vector<DriftWindow>& windows, const DriftCurve& curve,
                     std::size_t stride) {
  std::vector<const DriftWindow*> used;
  for (std::size_t i = 0; i < windows.size(); i += stride)
    if (windows[i].accepted) used.push_back(&windows[i]);
  const auto m = static_cast<Eigen::Index>(used.size());
  const auto K = static_cast<Eigen::Index>(curve.values.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, K),
                  D = Eigen::MatrixXd::Zero(std::max<Eigen::Index>(K - 2, 0), K);
  Eigen::VectorXd s(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    auto [k, w] = locate(curve, used[static_cast<std::size_t>(i)]->distance);
    A(i, static_cast<Eigen::Index>(k)) = 1 - w;
    A(i, static_cast<Eigen::Index>(k) + 1) = w;
    s[i] = used[static_cast<std::size_t>(i)]->shift;
  }
  const double k2 = curve.spacing * curve.spacing;
  for (Eigen::Index k = 0; k + 2 < K; ++k)
    D(k, k) = 1 / k2, D(k, k + 1) = -2 / k2, D(k, k + 2) = 1 / k2;
  double best = 1e-4, best_score = std::numeric_limits<double>::infinity();
  for (double kappa : {1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2}) {
    const double lambda = kShiftNoise * kShiftNoise / (kappa * kappa);
    const Eigen::MatrixXd M = A.transpose() * A + lambda * D.transpose() * D;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(M);
    const Eigen::MatrixXd H = A * ldlt.solve(A.transpose());
    const double dof = static_cast<double>(m) - H.trace();
    if (!(dof > 1)) continue;
    const double score = static_cast<double>(m) * (s - H * s).squaredNorm() / (dof * dof);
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
  const std::size_t threads = std::clamp<std::size_t>(starts.size() / 64, 1, kThreads);
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t)
    pool.emplace_back(work, starts.size() * t / threads, starts.size() * (t + 1) / threads);
  work(0, starts.size() / threads);
  for (auto& t : pool) t.join();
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

}  // namespace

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
  check(o.hop > 0 && o.hop <= o.window, "--drift-hop must lie in (0, window] m");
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
