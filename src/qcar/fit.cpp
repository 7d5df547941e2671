// Parameter fit of the quarter car: an NLopt global search over physically bounded ranges (the
// paper notes several nonphysical minima, section 2.1), then Ceres Levenberg-Marquardt on the
// residual simulated-minus-measured acceleration, in log space so that parameters stay positive.
#include <ceres/ceres.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <sstream>

#include "rtw/error.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar {

namespace {

// The fit's view of the parameters: log values of the free keys, the rest held.
struct Model {
  QuarterCarParams base;
  std::vector<std::string> free;
  const Eigen::VectorXd* profile;
  const Eigen::VectorXd* aba;
  double rate;
  const dsp::SensorResponse* sensor = nullptr;

  QuarterCarParams params(const double* z) const {
    QuarterCarParams p = base;
    for (std::size_t j = 0; j < free.size(); ++j) param(p, free[j]) = std::exp(z[j]);
    return p;
  }
  // Simulated minus measured acceleration over the first n samples.
  Eigen::VectorXd residual(const double* z, Eigen::Index n) const {
    IntegratorOptions o;
    o.method = Method::exact;
    Eigen::VectorXd y = simulate(params(z), profile->head(n), rate, o).aba;
    if (sensor && !sensor->ideal()) y = dsp::SensorFilter::run(*sensor, rate, y);
    return y - aba->head(n);
  }
};

class ResidualCost : public ceres::CostFunction {
 public:
  explicit ResidualCost(const Model& m) : m_(m) {
    set_num_residuals(static_cast<int>(m.aba->size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(m.free.size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Index n = m_.aba->size();
    const int k = static_cast<int>(m_.free.size());
    Eigen::Map<Eigen::VectorXd>(residuals, n) = m_.residual(parameters[0], n);
    if (jacobians && jacobians[0]) {
      // Central differences in log space: the simulation is smooth in the parameters and a
      // relative step of 1e-6 leaves an error of order 1e-12 relative.
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(
          jacobians[0], n, k);
      std::vector<double> z(parameters[0], parameters[0] + k);
      const double h = 1e-6;
      for (int j = 0; j < k; ++j) {
        const double z0 = z[j];
        z[j] = z0 + h;
        Eigen::VectorXd rp = m_.residual(z.data(), n);
        z[j] = z0 - h;
        Eigen::VectorXd rm = m_.residual(z.data(), n);
        z[j] = z0;
        J.col(j) = (rp - rm) / (2 * h);
      }
    }
    return true;
  }

 private:
  const Model& m_;
};

class Progress : public ceres::IterationCallback {
 public:
  Progress(const FitOptions& o, double n) : o_(o), n_(n) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (o_.progress)
      o_.progress("Levenberg-Marquardt iteration " + std::to_string(s.iteration) + ": RMSE " +
                  format_number(std::sqrt(2 * s.cost / n_)) + " m/s^2");
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const FitOptions& o_;
  double n_;
};

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

}  // namespace

std::vector<std::pair<std::string, Bounds>> default_bounds() {
  return {{"m_s", {50, 5e4}},
          {"m_us", {50, 5e3}},
          {"k_s", {1e4, 1e8}},
          {"c", {1e2, 1e6}},
          {"k_us", {1e7, 1e11}}};
}

std::vector<std::pair<std::string, double>> ratios(const QuarterCarParams& p) {
  return {{"k_s/m_s", p.k_s / p.m_s},
          {"c/m_s", p.c / p.m_s},
          {"k_us/m_us", p.k_us / p.m_us},
          {"m_s/m_us", p.m_s / p.m_us}};
}

namespace {

// Whether the Jacobian of `problem` at its parameters is rank deficient (condition > 1e8).
bool singular_jacobian(ceres::Problem& problem) {
  ceres::CRSMatrix crs;
  double cost = 0;
  if (!problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &crs))
    return true;
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];
  if (!j.allFinite()) return true;
  // The singular values of J from the small Gram matrix J^T J (nf x nf).
  const Eigen::VectorXd ev =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(j.transpose() * j).eigenvalues();
  const double top = ev.maxCoeff(), bottom = std::max(0.0, ev.minCoeff());
  return !(top > 0) || std::sqrt(bottom / top) < 1e-8;
}

}  // namespace

FitResult fit(const Eigen::VectorXd& profile, const Eigen::VectorXd& aba, double rate,
              const QuarterCarParams& start, const FitOptions& opt) {
  if (!start.linear())
    throw DataError("fit estimates the LTI model: c_h, f_c and k_3 of the start must be 0");
  if (profile.size() != aba.size()) throw DataError("profile and acceleration differ in length");
  if (profile.size() < 16)
    throw DataError("too few samples to fit (" + std::to_string(profile.size()) + ")");
  for (const auto& k : lti_keys())
    if (!(param(start, k) > 0))
      throw DataError("fit needs positive start values; " + k + " is " + fmt(param(start, k)));
  std::vector<std::string> fixed = opt.free_scale ? std::vector<std::string>{"m_us"} : opt.fixed;
  for (const auto& f : fixed) param(start, f);  // throws UsageError on an unknown key
  Model m{start, {}, &profile, &aba, rate, &opt.sensor};
  for (const auto& k : lti_keys())
    if (std::find(fixed.begin(), fixed.end(), k) == fixed.end()) m.free.push_back(k);
  if (m.free.empty()) throw UsageError("every parameter is fixed: nothing to fit");
  const int nf = static_cast<int>(m.free.size());

  auto bounds = default_bounds();
  for (const auto& [key, b] : opt.bounds) {
    bool found = false;
    for (auto& [k, d] : bounds)
      if (k == key) d = b, found = true;
    if (!found) throw UsageError("--bounds: unknown or non-LTI parameter '" + key + "'");
    if (!(b.lo > 0 && b.hi > b.lo)) throw UsageError("--bounds " + key + ": need 0 < LO < HI");
  }
  std::vector<double> lo(nf), hi(nf), z(nf);
  for (int j = 0; j < nf; ++j) {
    for (const auto& [k, b] : bounds)
      if (k == m.free[j]) lo[j] = std::log(b.lo), hi[j] = std::log(b.hi);
    z[j] = std::clamp(std::log(param(start, m.free[j])), lo[j], hi[j]);
  }

  // Stage 1: global search on the first samples, in log space over the bounds.
  FitResult result;
  const Eigen::Index ng =
      std::min<Eigen::Index>(aba.size(), std::max<Eigen::Index>(16, opt.global_samples));
  if (opt.global_evals > 0) {
    nlopt::srand(opt.seed);  // reproducible: the same data give the same fit
    // Controlled random search with local mutation: its population includes the start.
    nlopt::opt global(nlopt::GN_CRS2_LM, nf);
    global.set_population(static_cast<unsigned>(std::max(10 * (nf + 1), 40)));
    global.set_lower_bounds(lo);
    global.set_upper_bounds(hi);
    global.set_maxeval(opt.global_evals);
    struct Data {
      const Model* m;
      Eigen::Index n;
      const FitOptions* opt;
      int evals;
      double best;
    } data{&m, ng, &opt, 0, HUGE_VAL};
    global.set_min_objective(
        [](unsigned, const double* x, double*, void* d) {
          auto* s = static_cast<Data*>(d);
          double f = s->m->residual(x, s->n).squaredNorm() / static_cast<double>(s->n);
          if (!std::isfinite(f)) f = HUGE_VAL;
          s->best = std::min(s->best, f);
          if (s->opt->progress && ++s->evals % 100 == 0)
            s->opt->progress("global search: " + std::to_string(s->evals) + " evaluations, RMSE " +
                             format_number(std::sqrt(s->best)) + " m/s^2");
          return f;
        },
        &data);
    double f = 0;
    try {
      global.optimize(z, f);
    } catch (const nlopt::roundoff_limited&) {
    } catch (const std::exception& e) {
      throw DataError(std::string("global search failed: ") + e.what());
    }
    result.global_rmse = std::sqrt(f);
  }

  // Stage 2: Levenberg-Marquardt on all samples, from the global optimum and from the start
  // (the better of the two is kept: the shallow valleys of the suspension mode can hold either).
  std::vector<double> z_start(nf);
  for (int j = 0; j < nf; ++j)
    z_start[j] = std::clamp(std::log(param(start, m.free[j])), lo[j], hi[j]);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  // SILENT stops the progress lines, not glog's LOG(ERROR) of some terminations ("Number of
  // consecutive invalid steps..."): raised once to FATAL, so a message stays one rtw line.
  static const bool quiet = (FLAGS_minloglevel = google::GLOG_FATAL, true);
  (void)quiet;
  so.logging_type = ceres::SILENT;
  Progress progress(opt, static_cast<double>(aba.size()));
  so.callbacks.push_back(&progress);
  auto solve = [&](std::vector<double>& x, ceres::Problem& problem, ceres::Solver::Summary& s) {
    problem.AddResidualBlock(new ResidualCost(m), nullptr, x.data());
    for (int j = 0; j < nf; ++j) {
      problem.SetParameterLowerBound(x.data(), j, lo[j]);
      problem.SetParameterUpperBound(x.data(), j, hi[j]);
    }
    ceres::Solve(so, &problem, &s);
  };
  ceres::Problem problem, problem_start;
  ceres::Solver::Summary summary, summary_start;
  solve(z, problem, summary);
  bool from_start = false;
  if (opt.global_evals > 0 && z_start != z) {
    solve(z_start, problem_start, summary_start);
    from_start = summary_start.IsSolutionUsable() &&
                 (!summary.IsSolutionUsable() || summary_start.final_cost < summary.final_cost);
  }
  if (from_start) {
    z = z_start;
    summary = summary_start;
  }
  ceres::Problem& best = from_start ? problem_start : problem;
  if (!summary.IsSolutionUsable())
    throw DataError("Levenberg-Marquardt failed: " + summary.message);

  const double n = static_cast<double>(aba.size());
  result.params = m.params(z.data());
  result.free = m.free;
  result.cost = summary.final_cost;
  result.rmse = std::sqrt(2 * summary.final_cost / n);
  result.ratios = ratios(result.params);
  result.inverse = check_inverse(result.params);
  // The strongest simple baseline: predicting zero acceleration, RMSE = RMS of the measurement.
  result.zero_rmse = std::sqrt(aba.squaredNorm() / n);
  if (!(result.rmse < result.zero_rmse))
    result.warnings.push_back("the fit (RMSE " + fmt(result.rmse) +
                              " m/s^2) is no better than predicting zero (RMSE " +
                              fmt(result.zero_rmse) + " m/s^2)");
  for (int j = 0; j < nf; ++j) {
    const double tol = 1e-6 * (hi[j] - lo[j]);
    const double v = param(result.params, m.free[j]);
    if (z[j] <= lo[j] + tol)
      result.warnings.push_back(m.free[j] + " = " + fmt(v) + " is at its lower bound " +
                                fmt(std::exp(lo[j])));
    else if (z[j] >= hi[j] - tol)
      result.warnings.push_back(m.free[j] + " = " + fmt(v) + " is at its upper bound " +
                                fmt(std::exp(hi[j])));
  }

  // Uncertainty: covariance of the log parameters, (J^T J)^-1 scaled by the residual variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance cov(co);
  const double* zb = from_start ? z_start.data() : z.data();
  std::vector<std::pair<const double*, const double*>> blocks = {{zb, zb}};
  Eigen::MatrixXd S = Eigen::MatrixXd::Constant(nf, nf, std::nan(""));
  if (cov.Compute(blocks, &best)) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(nf, nf);
    cov.GetCovarianceBlock(zb, zb, c.data());
    S = c * (2 * summary.final_cost / std::max(1.0, n - nf));
  }
  // (J^T J)^-1 is meaningful only if J has full rank: its smallest singular value, relative to
  // the largest, above sqrt(machine epsilon) (the pseudo-inverse of a singular one gives
  // uncertainties that look tiny and mean nothing).
  if (singular_jacobian(best) || !S.allFinite())
    result.warnings.push_back(
        "the covariance is singular: the data do not determine the parameters (the +- are "
        "meaningless)");
  auto index = [&](const std::string& k) {
    for (int j = 0; j < nf; ++j)
      if (m.free[j] == k) return j;
    return -1;
  };
  if (!opt.free_scale) {
    for (int j = 0; j < nf; ++j)
      result.sigma.emplace_back(m.free[j], param(result.params, m.free[j]) * std::sqrt(S(j, j)));
  }
  // log(ratio) = log(num) - log(den): its variance from the covariance of the free logs.
  auto ratio_sigma = [&](const std::string& num, const std::string& den, double value) {
    Eigen::VectorXd a = Eigen::VectorXd::Zero(nf);
    if (int j = index(num); j >= 0) a[j] += 1;
    if (int j = index(den); j >= 0) a[j] -= 1;
    return value * std::sqrt(a.dot(S * a));
  };
  const std::vector<std::pair<std::string, std::string>> parts = {
      {"k_s", "m_s"}, {"c", "m_s"}, {"k_us", "m_us"}, {"m_s", "m_us"}};
  for (std::size_t i = 0; i < parts.size(); ++i)
    result.ratio_sigma.emplace_back(
        result.ratios[i].first,
        ratio_sigma(parts[i].first, parts[i].second, result.ratios[i].second));
  return result;
}

std::string FitResult::report() const {
  std::string s;
  s += "final cost " + fmt(cost) + " (m/s^2)^2, RMSE " + fmt(rmse) + " m/s^2";
  if (global_rmse > 0) s += " (after the global search: " + fmt(global_rmse) + ")";
  s += "; predicting zero: RMSE " + fmt(zero_rmse) + " m/s^2\n";
  for (const auto& w : warnings) s += "warning: " + w + "\n";
  for (const auto& [k, v] : sigma) {
    const double x = param(params, k);
    s += "  " + k + " = " + fmt(x) + " +- " + fmt(v) + " (" + fmt(100 * v / x) + "%)\n";
  }
  for (std::size_t i = 0; i < ratios.size(); ++i) {
    const double x = ratios[i].second, v = ratio_sigma[i].second;
    s += "  " + ratios[i].first + " = " + fmt(x) + " +- " + fmt(v) + " (" + fmt(100 * v / x) +
         "%)\n";
  }
  s += "inverse: " + inverse.describe() + "\n";
  return s;
}

}  // namespace rtw::qcar
