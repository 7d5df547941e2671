// Parameter fit of the quarter car: an NLopt global search over physically bounded ranges (the
// paper notes several nonphysical minima, section 2.1), then Ceres Levenberg-Marquardt on the
// residual simulated-minus-measured acceleration, in log space so that parameters stay positive.
#include <ceres/ceres.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlopt.hpp>
#include <sstream>

#include "rtw/error.hpp"
#include "rtw/qcar/qcar.hpp"
#include "rtw/qcar/smoother.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar {

namespace {

// A key the fit estimates beside the vehicle's (fit_smoother: the prior's level and the noise).
struct Extra {
  std::string key;
  double start;
  Bounds bounds;
};

// The fit's view of the parameters: log values of the free vehicle keys, then of the extra
// keys, the rest held; the residual of an objective over its first n samples (of `samples`),
// in `unit`.
struct Model {
  QuarterCarParams base;
  std::vector<std::string> free;
  std::vector<Extra> extra;
  std::function<Eigen::VectorXd(const QuarterCarParams&, const std::vector<double>& extra,
                                Eigen::Index n)>
      residual_of;
  Eigen::Index samples = 0;
  Eigen::Index edge = 0;  // samples at each end the residual leaves out
  std::string unit;
  double step = 1e-6;        // of the central differences, in log space
  double tolerance = 1e-14;  // Levenberg-Marquardt's relative change of the cost at the end

  Eigen::Index residuals(Eigen::Index n) const { return n - 2 * edge; }
  int size() const { return static_cast<int>(free.size() + extra.size()); }
  const std::string& key(int j) const {
    const auto nv = static_cast<int>(free.size());
    return j < nv ? free[static_cast<std::size_t>(j)] : extra[static_cast<std::size_t>(j - nv)].key;
  }
  double start(int j) const {
    const auto nv = static_cast<int>(free.size());
    return j < nv ? param(base, free[static_cast<std::size_t>(j)])
                  : extra[static_cast<std::size_t>(j - nv)].start;
  }
  std::vector<double> extras(const double* z) const {
    std::vector<double> e(extra.size());
    for (std::size_t j = 0; j < e.size(); ++j) e[j] = std::exp(z[free.size() + j]);
    return e;
  }

  QuarterCarParams params(const double* z) const {
    QuarterCarParams p = base;
    for (std::size_t j = 0; j < free.size(); ++j) param(p, free[j]) = std::exp(z[j]);
    return p;
  }
  Eigen::VectorXd residual(const double* z, Eigen::Index n) const {
    return residual_of(params(z), extras(z), n);
  }
};

class ResidualCost : public ceres::CostFunction {
 public:
  explicit ResidualCost(const Model& m) : m_(m) {
    set_num_residuals(static_cast<int>(m.residuals(m.samples)));
    mutable_parameter_block_sizes()->push_back(m.size());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Index n = m_.residuals(m_.samples);
    const int k = m_.size();
    // A model the objective cannot evaluate (an unstable or singular system) is a step Ceres
    // rejects.
    try {
      Eigen::Map<Eigen::VectorXd>(residuals, n) = m_.residual(parameters[0], m_.samples);
    } catch (const DataError&) {
      return false;
    }
    if (jacobians && jacobians[0]) {
      // Central differences in log space: the simulation is smooth in the parameters and a
      // relative step of 1e-6 leaves an error of order 1e-12 relative (Model::step).
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(
          jacobians[0], n, k);
      std::vector<double> z(parameters[0], parameters[0] + k);
      const double h = m_.step;
      for (int j = 0; j < k; ++j) {
        const double z0 = z[j];
        z[j] = z0 + h;
        Eigen::VectorXd rp, rm;
        try {
          rp = m_.residual(z.data(), m_.samples);
          z[j] = z0 - h;
          rm = m_.residual(z.data(), m_.samples);
        } catch (const DataError&) {
          return false;
        }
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
  Progress(const FitOptions& o, double n, std::string unit)
      : o_(o), n_(n), unit_(std::move(unit)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (o_.progress)
      o_.progress("Levenberg-Marquardt iteration " + std::to_string(s.iteration) + ": RMSE " +
                  format_number(std::sqrt(2 * s.cost / n_)) + " " + unit_);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const FitOptions& o_;
  double n_;
  std::string unit_;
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

// Stage 1 of fit_model: NLopt's controlled random search with local mutation (its population
// includes the start z) on the first opt.global_samples samples; z becomes its optimum. Returns
// the optimum's RMSE.
double global_search(const Model& m, const FitOptions& opt, const std::vector<double>& lo,
                     const std::vector<double>& hi, std::vector<double>& z) {
  const Eigen::Index ng = std::min<Eigen::Index>(
      m.samples, std::max<Eigen::Index>(16 + 2 * m.edge, opt.global_samples));
  nlopt::srand(opt.seed);  // reproducible: the same data give the same fit
  nlopt::opt global(nlopt::GN_CRS2_LM, static_cast<unsigned>(m.size()));
  global.set_population(static_cast<unsigned>(std::max(10 * (m.size() + 1), 40)));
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
        double f = HUGE_VAL;
        try {
          f = s->m->residual(x, s->n).squaredNorm() / static_cast<double>(s->m->residuals(s->n));
        } catch (const DataError&) {
        }
        if (!std::isfinite(f)) f = HUGE_VAL;
        s->best = std::min(s->best, f);
        if (s->opt->progress && ++s->evals % 100 == 0)
          s->opt->progress("global search: " + std::to_string(s->evals) + " evaluations, RMSE " +
                           format_number(std::sqrt(s->best)) + " " + s->m->unit);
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
  return std::sqrt(f);
}

// The 1-sigma uncertainties of a fit: the covariance of the log parameters, (J^T J)^-1 scaled
// by the residual variance at zb, the optimum of `best`; a warning where it means nothing.
void uncertainty(FitResult& result, const Model& m, ceres::Problem& best, const double* zb,
                 bool free_scale) {
  const int nf = m.size();
  const double n = static_cast<double>(m.residuals(m.samples));
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{zb, zb}};
  Eigen::MatrixXd S = Eigen::MatrixXd::Constant(nf, nf, std::nan(""));
  if (cov.Compute(blocks, &best)) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(nf, nf);
    cov.GetCovarianceBlock(zb, zb, c.data());
    S = c * (2 * result.cost / std::max(1.0, n - nf));
  }
  // (J^T J)^-1 is meaningful only if J has full rank: its smallest singular value, relative to
  // the largest, above sqrt(machine epsilon) (the pseudo-inverse of a singular one gives
  // uncertainties that look tiny and mean nothing).
  if (singular_jacobian(best) || !S.allFinite())
    result.warnings.push_back(
        "the covariance is singular: the data do not determine the parameters (the +- are "
        "meaningless)");
  if (!free_scale)
    for (int j = 0; j < nf; ++j)
      result.sigma.emplace_back(m.key(j), std::exp(zb[j]) * std::sqrt(S(j, j)));
  auto index = [&](const std::string& k) {
    for (std::size_t j = 0; j < m.free.size(); ++j)
      if (m.free[j] == k) return static_cast<int>(j);
    return -1;
  };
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
}

// The fit of m's free keys from their start values: the global search on the first
// opt.global_samples samples, then Levenberg-Marquardt on all of them. zero_rmse: the objective's
// RMSE with a zero estimate, the baseline the fit must beat.
FitResult fit_model(Model& m, const FitOptions& opt, double zero_rmse) {
  const int nf = m.size();
  auto bounds = default_bounds();
  for (const auto& e : m.extra) bounds.push_back({e.key, e.bounds});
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
      if (k == m.key(j)) lo[j] = std::log(b.lo), hi[j] = std::log(b.hi);
    z[j] = std::clamp(std::log(m.start(j)), lo[j], hi[j]);
  }

  // Stage 1: global search on the first samples, in log space over the bounds.
  FitResult result;
  if (opt.global_evals > 0) result.global_rmse = global_search(m, opt, lo, hi, z);

  // Stage 2: Levenberg-Marquardt on all samples, from the global optimum and from the start
  // (the better of the two is kept: the shallow valleys of the suspension mode can hold either).
  std::vector<double> z_start(nf);
  for (int j = 0; j < nf; ++j) z_start[j] = std::clamp(std::log(m.start(j)), lo[j], hi[j]);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = m.tolerance;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  // SILENT stops the progress lines, not glog's LOG(ERROR) of some terminations ("Number of
  // consecutive invalid steps..."): raised once to FATAL, so a message stays one rtw line.
  static const bool quiet = (FLAGS_minloglevel = google::GLOG_FATAL, true);
  (void)quiet;
  so.logging_type = ceres::SILENT;
  Progress progress(opt, static_cast<double>(m.residuals(m.samples)), m.unit);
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

  const double n = static_cast<double>(m.residuals(m.samples));
  result.params = m.params(z.data());
  result.free = m.free;
  const std::vector<double> extra = m.extras(z.data());
  for (std::size_t j = 0; j < extra.size(); ++j)
    result.extra.emplace_back(m.extra[j].key, extra[j]);
  result.unit = m.unit;
  result.cost = summary.final_cost;
  result.rmse = std::sqrt(2 * summary.final_cost / n);
  result.ratios = ratios(result.params);
  result.inverse = check_inverse(result.params);
  result.zero_rmse = zero_rmse;
  if (!(result.rmse < result.zero_rmse))
    result.warnings.push_back("the fit (RMSE " + fmt(result.rmse) + " " + m.unit +
                              ") is no better than predicting zero (RMSE " + fmt(result.zero_rmse) +
                              " " + m.unit + ")");
  for (int j = 0; j < nf; ++j) {
    const double tol = 1e-6 * (hi[j] - lo[j]);
    const double v = std::exp(z[j]);
    if (z[j] <= lo[j] + tol)
      result.warnings.push_back(m.key(j) + " = " + fmt(v) + " is at its lower bound " +
                                fmt(std::exp(lo[j])));
    else if (z[j] >= hi[j] - tol)
      result.warnings.push_back(m.key(j) + " = " + fmt(v) + " is at its upper bound " +
                                fmt(std::exp(hi[j])));
  }

  uncertainty(result, m, best, from_start ? z_start.data() : z.data(), opt.free_scale);
  return result;
}

// The free keys of `start` (all LTI keys but the fixed), each checked positive; a model of them.
Model model_of(const QuarterCarParams& start, const FitOptions& opt, Eigen::Index samples) {
  if (!start.linear())
    throw DataError("fit estimates the LTI model: c_h, f_c and k_3 of the start must be 0");
  if (samples < 16) throw DataError("too few samples to fit (" + std::to_string(samples) + ")");
  for (const auto& k : lti_keys())
    if (!(param(start, k) > 0))
      throw DataError("fit needs positive start values; " + k + " is " + fmt(param(start, k)));
  const std::vector<std::string> fixed =
      opt.free_scale ? std::vector<std::string>{"m_us"} : opt.fixed;
  for (const auto& f : fixed) param(start, f);  // throws UsageError on an unknown key
  Model m;
  m.base = start;
  m.samples = samples;
  for (const auto& k : lti_keys())
    if (std::find(fixed.begin(), fixed.end(), k) == fixed.end()) m.free.push_back(k);
  if (m.free.empty()) throw UsageError("every parameter is fixed: nothing to fit");
  return m;
}

// The posterior SD made the error's on the fitted pair: every noise intensity of the model
// (the prior's, the support's, the measurement's) scaled by one alpha leaves the Kalman gain, and
// so the estimate, unchanged and scales the posterior variance by alpha; alpha is the ratio of
// the squared error to the posterior variance. r.extra gets the scaled a_v and the other keys.
void calibrate_sd(FitResult& r, SmootherModel m, const Eigen::VectorXd& profile,
                  const Eigen::VectorXd& aba, const Eigen::VectorXd& speed, double rate,
                  Eigen::Index edge, const SmootherOptions& so) {
  m.vehicle = r.params;
  m.prior.a_v = r.extra[0].second;
  const Smoothed s = smooth(m, aba, speed, rate, so);
  const Eigen::Index n = aba.size() - 2 * edge;
  const double alpha =
      (s.profile - profile).segment(edge, n).squaredNorm() / s.sd.segment(edge, n).squaredNorm();
  if (!(alpha > 0) || !std::isfinite(alpha))
    throw DataError("the smoother's SD is zero or not finite");
  r.sd_scale = std::sqrt(alpha);
  const SmootherModel c = scale_intensities(m, alpha);
  r.extra = {{"a_v", c.prior.a_v},
             {"a_r", c.prior.a_r},
             {"support_level", c.support.level},
             {"noise_density", c.noise_density}};
  for (auto& [k, v] : r.sigma)
    if (k == "a_v") v *= alpha;
}

}  // namespace

FitResult fit(const Eigen::VectorXd& profile, const Eigen::VectorXd& aba, double rate,
              const QuarterCarParams& start, const FitOptions& opt) {
  if (profile.size() != aba.size()) throw DataError("profile and acceleration differ in length");
  Model m = model_of(start, opt, aba.size());
  m.unit = "m/s^2";
  m.residual_of = [&](const QuarterCarParams& p, const std::vector<double>&, Eigen::Index n) {
    IntegratorOptions o;
    o.method = Method::exact;
    Eigen::VectorXd y = simulate(p, profile.head(n), rate, o).aba;
    if (!opt.sensor.ideal()) y = dsp::SensorFilter::run(opt.sensor, rate, y);
    return Eigen::VectorXd(y - aba.head(n));
  };
  // The strongest simple baseline: predicting zero acceleration, RMSE = RMS of the measurement.
  return fit_model(m, opt, std::sqrt(aba.squaredNorm() / static_cast<double>(aba.size())));
}

FitResult fit_smoother(const Eigen::VectorXd& profile, const Eigen::VectorXd& aba,
                       const Eigen::VectorXd& speed, double rate, const SmootherModel& start,
                       const FitOptions& opt, const SmootherOptions& so) {
  if (profile.size() != aba.size() || speed.size() != aba.size())
    throw DataError("profile, acceleration and speed differ in length");
  Model m = model_of(start.vehicle, opt, aba.size());
  m.unit = "m";
  // The smoother switches from its exact to its steady-state recursion where the gain settles
  // (to 0.1 %): a step of 1e-4 keeps that switch's jitter out of the differences, and a change
  // of the cost below 1e-6 (of the RMSE 5e-7) is far below what separates two vehicles.
  m.step = 1e-4;
  m.tolerance = 1e-6;
  // The smoother's first and last second settle on the record's ends: left out of the fit.
  m.edge = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::ceil(rate)), aba.size() / 4);
  // The prior's level is fitted with the vehicle; the measurement noise is the sensor's (its
  // datasheet): fitted too, it runs to zero, the trolley's own errors taken for the ABA's.
  m.extra = {{"a_v", start.prior.a_v, {1e-9, 1e-4}}};
  m.residual_of = [&, start](const QuarterCarParams& p, const std::vector<double>& extra,
                             Eigen::Index n) {
    SmootherModel sm = start;
    sm.vehicle = p;
    sm.prior.a_v = extra[0];
    const Eigen::VectorXd u = smooth(sm, aba.head(n), speed.head(n), rate, so).profile;
    const Eigen::Index e = m.edge;
    return Eigen::VectorXd(u.segment(e, n - 2 * e) - profile.segment(e, n - 2 * e));
  };
  const Eigen::Index inner = m.residuals(aba.size());
  const double zero =
      std::sqrt(profile.segment(m.edge, inner).squaredNorm() / static_cast<double>(inner));
  FitResult r = fit_model(m, opt, zero);
  calibrate_sd(r, start, profile, aba, speed, rate, m.edge, so);
  return r;
}

std::string FitResult::report() const {
  std::string s;
  s += "final cost " + fmt(cost) + " (" + unit + ")^2, RMSE " + fmt(rmse) + " " + unit;
  if (global_rmse > 0) s += " (after the global search: " + fmt(global_rmse) + ")";
  s += "; predicting zero: RMSE " + fmt(zero_rmse) + " " + unit + "\n";
  for (const auto& w : warnings) s += "warning: " + w + "\n";
  for (const auto& [k, v] : sigma) {
    double x = 0;
    for (const auto& [key, value] : extra)
      if (key == k) x = value;
    if (x == 0) x = param(params, k);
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
