// Output-only identification of the quarter car (rtw/qcar/identify.hpp): Hann periodograms of
// the ABA per window of nearly constant speed, the model's spectrum from the state space, the
// sensor and the profile prior, and the Whittle likelihood minimised by NLopt (a global search,
// then BOBYQA; why not Ceres: the likelihood is not a sum of squares, which Levenberg-Marquardt
// needs, and Ceres' general minimisers take no bounds; BOBYQA's quadratic models within the
// bounds suit a smooth likelihood and need no gradients).
#include "rtw/qcar/identify.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <complex>
#include <nlopt.hpp>
#include <numbers>
#include <sstream>

#include "rtw/dsp/fft.hpp"
#include "rtw/error.hpp"
#include "rtw/stream/stream.hpp"

namespace rtw::qcar {

namespace {

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

// |zero-phase 2nd-order Butterworth|^2 applied twice: (r^4 / (1 + r^4))^2 for the high-pass,
// (1 / (1 + r^4))^2 for the low-pass, r = f / corner.
double highpass_power(double f, double corner) {
  if (!(corner > 0)) return 1;
  const double r4 = std::pow(f / corner, 4), g = r4 / (1 + r4);
  return g * g;
}
double lowpass_power(double f, double corner) {
  if (!(corner > 0)) return 1;
  const double g = 1 / (1 + std::pow(f / corner, 4));
  return g * g;
}

// H_qcar(j 2 pi f) at many frequencies: by the modal form D + sum_i r_i / (j w - lambda_i) where
// A is diagonalisable with a well-conditioned eigenvector matrix (one 4x4 eigensolve for all
// bins instead of one complex solve per bin), else by an LU solve per bin.
class Response {
 public:
  explicit Response(const StateSpace& s) : s_(s) {
    Eigen::EigenSolver<Eigen::Matrix4d> es(s.A);
    if (es.info() == Eigen::Success) {
      const Eigen::Matrix4cd V = es.eigenvectors();
      Eigen::FullPivLU<Eigen::Matrix4cd> lu(V);
      if (lu.isInvertible() && lu.rcond() > 1e-10) {
        lambda_ = es.eigenvalues();
        residue_ = (s.C.cast<std::complex<double>>() * V)
                       .transpose()
                       .cwiseProduct(lu.solve(s.B.cast<std::complex<double>>()));
        modal_ = true;
      }
    }
  }
  std::complex<double> at(double f) const {
    const std::complex<double> jw(0, 2 * std::numbers::pi * f);
    if (modal_) {
      std::complex<double> h = s_.D;
      for (int i = 0; i < 4; ++i) h += residue_[i] / (jw - lambda_[i]);
      return h;
    }
    const Eigen::Matrix4cd M =
        jw * Eigen::Matrix4cd::Identity() - s_.A.cast<std::complex<double>>();
    return (s_.C.cast<std::complex<double>>() *
            M.partialPivLu().solve(s_.B.cast<std::complex<double>>()))(0) +
           s_.D;
  }

 private:
  StateSpace s_;
  bool modal_ = false;
  Eigen::Vector4cd lambda_, residue_;
};

}  // namespace

Eigen::VectorXd periodogram(const Eigen::Ref<const Eigen::VectorXd>& x, double rate) {
  const Eigen::Index n = x.size();
  if (n < 4) throw DataError("periodogram: fewer than 4 samples");
  // The periodic Hann window: its DFT has three nonzero bins, so leakage falls as f^-3.
  Eigen::VectorXd w(n);
  for (Eigen::Index i = 0; i < n; ++i)
    w[i] = 0.5 * (1 - std::cos(2 * std::numbers::pi * static_cast<double>(i) / n));
  const Eigen::VectorXd y = ((x.array() - x.mean()) * w.array()).matrix();
  const Eigen::VectorXcd X = dsp::rfft(y);
  Eigen::VectorXd I = (2 / (rate * w.squaredNorm())) * X.cwiseAbs2();
  I[0] /= 2;
  if (n % 2 == 0) I[n / 2] /= 2;
  return I;
}

Periodograms periodograms(const Eigen::VectorXd& aba, const Eigen::VectorXd& speed, double rate,
                          const WhittleOptions& opt) {
  if (aba.size() != speed.size()) throw DataError("ABA and speed differ in length");
  if (!(opt.window > 0) || !(opt.overlap >= 0 && opt.overlap < 1))
    throw UsageError("the window must be positive and its overlap in [0, 1)");
  if (!(opt.f_lo > 0 && opt.f_hi > opt.f_lo && opt.f_hi < rate / 2))
    throw UsageError("the likelihood's band needs 0 < LO < HI < rate / 2");
  const Eigen::Index n = dsp::fast_size(std::max<Eigen::Index>(4, std::llround(opt.window * rate)));
  const Eigen::Index step = std::max<Eigen::Index>(1, std::llround(n * (1 - opt.overlap)));
  const double df = rate / static_cast<double>(n);
  const auto k0 = static_cast<Eigen::Index>(std::ceil(opt.f_lo / df)),
             k1 = std::min<Eigen::Index>((n - 1) / 2, std::floor(opt.f_hi / df));
  Periodograms out;
  if (k1 < k0) throw UsageError("the likelihood's band holds no frequency bin of the window");
  out.f = Eigen::VectorXd::LinSpaced(k1 - k0 + 1, k0 * df, k1 * df);
  std::vector<Eigen::VectorXd> cols;
  std::vector<double> speeds;
  for (Eigen::Index s = 0; s + n <= aba.size(); s += step) {
    const auto a = aba.segment(s, n);
    const Eigen::VectorXd v = speed.segment(s, n).cwiseAbs();
    const double mean = v.mean();
    if (!a.allFinite() || !v.allFinite() || !(mean >= opt.min_speed) ||
        !(v.maxCoeff() - v.minCoeff() <= opt.max_speed_change * mean)) {
      ++out.skipped;
      continue;
    }
    cols.push_back(periodogram(a, rate).segment(k0, k1 - k0 + 1));
    speeds.push_back(mean);
  }
  out.I.resize(out.f.size(), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t j = 0; j < cols.size(); ++j) out.I.col(static_cast<Eigen::Index>(j)) = cols[j];
  out.speed = Eigen::Map<const Eigen::VectorXd>(speeds.data(), speeds.size());
  return out;
}

double aba_density(const QuarterCarParams& p, const ProfilePrior& prior,
                   const dsp::SensorResponse& sensor, double noise, double f, double speed,
                   double lowpass, const SupportModel& support) {
  const double gain = std::norm(sensor.at(f) * Response(state_space(p)).at(f));
  return lowpass_power(f, lowpass) *
         (gain * prior_density(prior, f, speed) +
          (noise + support_density(support, f, speed)) * highpass_power(f, prior.band_low));
}

double whittle_nll(const Periodograms& data, const QuarterCarParams& p, const ProfilePrior& prior,
                   const dsp::SensorResponse& sensor, double noise, double lowpass,
                   const SupportModel& support) {
  const Eigen::Index nb = data.f.size();
  const Response h(state_space(p));
  // The speed-independent parts once per bin: the chain's power gain and the noise's floor.
  Eigen::VectorXd gain(nb), hp(nb), lp(nb);
  for (Eigen::Index k = 0; k < nb; ++k) {
    const double f = data.f[k];
    lp[k] = lowpass_power(f, lowpass);
    gain[k] = std::norm(sensor.at(f) * h.at(f));
    hp[k] = highpass_power(f, prior.band_low);
  }
  double nll = 0;
  for (Eigen::Index w = 0; w < data.I.cols(); ++w) {
    const double v = data.speed[w];
    for (Eigen::Index k = 0; k < nb; ++k) {
      const double f = data.f[k];
      const double s = lp[k] * (gain[k] * prior_density(prior, f, v) +
                                (noise + support_density(support, f, v)) * hp[k]);
      nll += std::log(s) + data.I(k, w) / s;
    }
  }
  return nll;
}

std::vector<std::pair<std::string, Bounds>> output_only_bounds() {
  return {{"a_v", {1e-10, 1e-3}},
          {"a_r", {1e-16, 1e-4}},
          {"noise", {1e-14, 1e2}},
          {"support_level", {1e-4, 10}}};
}

namespace {

// The fit's view: log values of the free keys (vehicle keys, a_v, [a_r], noise).
struct Model {
  QuarterCarParams base;
  ProfilePrior prior;
  SupportModel support;
  double noise;
  std::vector<std::string> free;
  const Periodograms* data;
  const dsp::SensorResponse* sensor;
  double lowpass;

  void apply(const double* z, QuarterCarParams& p, ProfilePrior& q, SupportModel& l,
             double& s) const {
    p = base, q = prior, l = support, s = noise;
    for (std::size_t j = 0; j < free.size(); ++j) {
      const double v = std::exp(z[j]);
      if (free[j] == "a_v")
        q.a_v = v;
      else if (free[j] == "a_r")
        q.a_r = v;
      else if (free[j] == "noise")
        s = v;
      else if (free[j] == "support_level")
        l.level = v;
      else
        param(p, free[j]) = v;
    }
  }
  double nll(const double* z) const {
    QuarterCarParams p;
    ProfilePrior q;
    SupportModel l;
    double s = 0;
    apply(z, p, q, l, s);
    const double f = whittle_nll(*data, p, q, *sensor, s, lowpass, l);
    return std::isfinite(f) ? f : HUGE_VAL;
  }
};

struct Objective {
  const Model* m;
  const OutputOnlyOptions* opt;
  const char* stage;
  int evals = 0;
  double best = HUGE_VAL;
};

double objective(unsigned, const double* x, double*, void* d) {
  auto* o = static_cast<Objective*>(d);
  const double f = o->m->nll(x);
  o->best = std::min(o->best, f);
  if (o->opt->progress && ++o->evals % 100 == 0)
    o->opt->progress(std::string(o->stage) + ": " + std::to_string(o->evals) +
                     " evaluations, -log L " + format_number(o->best));
  return f;
}

// Runs `algorithm` from z (updated) and returns its best value; NLopt's roundoff stop keeps the
// best point so far.
double minimise(nlopt::algorithm algorithm, const Model& m, const OutputOnlyOptions& opt,
                const std::vector<double>& lo, const std::vector<double>& hi, int evals,
                std::vector<double>& z, const char* stage) {
  const auto nf = static_cast<unsigned>(z.size());
  nlopt::opt o(algorithm, nf);
  if (algorithm == nlopt::GN_CRS2_LM) o.set_population(std::max(10 * (nf + 1), 40u));
  o.set_lower_bounds(lo);
  o.set_upper_bounds(hi);
  o.set_maxeval(evals);
  if (algorithm == nlopt::LN_BOBYQA) {
    o.set_xtol_abs(1e-7);  // log units: a relative 1e-7 in every parameter
    o.set_ftol_abs(1e-9);
    // BOBYQA moves a start closer than its first step to a bound inward (without evaluating
    // the start): the step is kept within the distance to the nearer bound where it can be.
    std::vector<double> step(nf);
    for (unsigned j = 0; j < nf; ++j)
      step[j] = std::clamp(std::min(z[j] - lo[j], hi[j] - z[j]), 1e-3, 0.5);
    o.set_initial_step(step);
  }
  Objective data{&m, &opt, stage};
  o.set_min_objective(objective, &data);
  double f = HUGE_VAL;
  try {
    o.optimize(z, f);
  } catch (const nlopt::roundoff_limited&) {
  } catch (const std::exception& e) {
    throw DataError(std::string(stage) + " failed: " + e.what());
  }
  return f;
}

}  // namespace

OutputOnlyResult fit_output_only(const Eigen::VectorXd& aba, const Eigen::VectorXd& speed,
                                 double rate, const QuarterCarParams& start,
                                 const ProfilePrior& start_prior, const dsp::SensorResponse& sensor,
                                 const OutputOnlyOptions& opt) {
  return fit_output_only(std::vector<AbaRecord>{{aba, speed}}, rate, start, start_prior, sensor,
                         opt);
}

OutputOnlyResult fit_output_only(const std::vector<AbaRecord>& records, double rate,
                                 const QuarterCarParams& start, const ProfilePrior& start_prior,
                                 const dsp::SensorResponse& sensor, const OutputOnlyOptions& opt) {
  if (!start.linear())
    throw DataError("the output-only fit estimates the LTI model: c_h, f_c and k_3 must be 0");
  for (const auto& k : lti_keys())
    if (!(param(start, k) > 0))
      throw DataError("the fit needs positive start values; " + k + " is " + fmt(param(start, k)));
  if (!(start_prior.a_v > 0)) throw DataError("the prior's start a_v must be positive");
  if (records.empty()) throw UsageError("the output-only fit needs a record");
  Periodograms data;
  for (const auto& rec : records) {
    const Periodograms d = periodograms(rec.aba, rec.speed, rate, opt.whittle);
    if (data.f.size() == 0) data.f = d.f, data.I.resize(d.f.size(), 0);
    data.I.conservativeResize(Eigen::NoChange, data.I.cols() + d.I.cols());
    data.I.rightCols(d.I.cols()) = d.I;
    data.speed.conservativeResize(data.speed.size() + d.speed.size());
    data.speed.tail(d.speed.size()) = d.speed;
    data.skipped += d.skipped;
  }
  if (data.I.cols() == 0)
    throw DataError("no window of " + fmt(opt.whittle.window) + " s with a steady speed above " +
                    fmt(opt.whittle.min_speed) + " m/s (" + std::to_string(data.skipped) +
                    " skipped)");

  std::vector<std::string> fixed = opt.free_scale ? std::vector<std::string>{"m_us"} : opt.fixed;
  for (const auto& f : fixed) param(start, f);  // UsageError on an unknown key
  ProfilePrior prior = start_prior;
  if (opt.fit_roughness && !(prior.a_r > 0)) prior.a_r = 1e-10;
  double noise = opt.noise;
  if (!(noise > 0)) noise = std::max(1e-14, data.I.rowwise().mean().minCoeff());
  SupportModel support = opt.support;
  if (opt.fit_support && !(support.level > 0)) support.level = 0.1;
  Model m{start, prior, support, noise, {}, &data, &sensor, opt.whittle.lowpass};
  for (const auto& k : lti_keys())
    if (std::find(fixed.begin(), fixed.end(), k) == fixed.end()) m.free.push_back(k);
  m.free.push_back("a_v");
  if (opt.fit_roughness) m.free.push_back("a_r");
  m.free.push_back("noise");
  if (opt.fit_support) m.free.push_back("support_level");
  const int nf = static_cast<int>(m.free.size());

  auto bounds = default_bounds();
  for (const auto& b : output_only_bounds()) bounds.push_back(b);
  for (const auto& [key, b] : opt.bounds) {
    bool found = false;
    for (auto& [k, d] : bounds)
      if (k == key) d = b, found = true;
    if (!found) throw UsageError("--bounds: unknown parameter '" + key + "'");
    if (!(b.lo > 0 && b.hi > b.lo)) throw UsageError("--bounds " + key + ": need 0 < LO < HI");
  }
  auto value = [&](const std::string& k) {
    return k == "a_v"             ? prior.a_v
           : k == "a_r"           ? prior.a_r
           : k == "noise"         ? noise
           : k == "support_level" ? support.level
                                  : param(start, k);
  };
  std::vector<double> lo(nf), hi(nf), z(nf);
  for (int j = 0; j < nf; ++j) {
    for (const auto& [k, b] : bounds)
      if (k == m.free[j]) lo[j] = std::log(b.lo), hi[j] = std::log(b.hi);
    z[j] = std::clamp(std::log(value(m.free[j])), lo[j], hi[j]);
  }
  const std::vector<double> z_start = z;

  OutputOnlyResult r;
  if (opt.global_evals > 0) {
    nlopt::srand(opt.seed);  // the same data give the same fit
    r.global_nll =
        minimise(nlopt::GN_CRS2_LM, m, opt, lo, hi, opt.global_evals, z, "global search");
  }
  // Local refinement from the global optimum and from the start; the best point of the three
  // is kept (BOBYQA may have moved its start off a bound and ended in another valley).
  const std::vector<double> z_global = z;
  double f = minimise(nlopt::LN_BOBYQA, m, opt, lo, hi, opt.local_evals, z, "local search");
  if (opt.global_evals > 0 && z_global != z_start) {
    std::vector<double> z2 = z_start;
    const double f2 = minimise(nlopt::LN_BOBYQA, m, opt, lo, hi, opt.local_evals, z2,
                               "local search from the start");
    if (f2 < f) f = f2, z = z2;
  }
  if (opt.global_evals > 0 && r.global_nll < f) f = r.global_nll, z = z_global;
  if (!std::isfinite(f)) throw DataError("the likelihood is not finite anywhere the search went");

  m.apply(z.data(), r.params, r.prior, r.support, r.noise);
  r.free = m.free;
  r.nll = f;
  r.windows = static_cast<int>(data.I.cols());
  r.skipped = data.skipped;
  r.bins = static_cast<int>(data.f.size());
  r.ratios = ratios(r.params);
  // Output-only, the suspension's mode (about 3 Hz) hardly shapes the ABA, whose spectrum the
  // wheel on the track dominates: what it determines is the impedance the suspension puts on
  // the wheel, c and k_s relative to m_us.
  r.ratios.emplace_back("c/m_us", r.params.c / r.params.m_us);
  r.ratios.emplace_back("k_s/m_us", r.params.k_s / r.params.m_us);
  for (int j = 0; j < nf; ++j) {
    const double tol = 1e-6 * (hi[j] - lo[j]);
    const double v = std::exp(z[j]);
    if (z[j] <= lo[j] + tol)
      r.warnings.push_back(m.free[j] + " = " + fmt(v) + " is at its lower bound " +
                           fmt(std::exp(lo[j])));
    else if (z[j] >= hi[j] - tol)
      r.warnings.push_back(m.free[j] + " = " + fmt(v) + " is at its upper bound " +
                           fmt(std::exp(hi[j])));
  }

  // The observed information: the Hessian of -log L in the log parameters by central
  // differences (a step of 1e-3 in log units: truncation ~1e-6 relative, rounding of a sum of
  // ~1e5 terms ~1e-5 of an entry).
  const double h = 1e-3;
  Eigen::MatrixXd H(nf, nf);
  std::vector<double> x = z;
  auto at = [&](int i, double di, int j, double dj) {
    x = z;
    x[i] += di;
    x[j] += dj;
    return m.nll(x.data());
  };
  for (int i = 0; i < nf; ++i) {
    H(i, i) = (at(i, h, i, 0) - 2 * f + at(i, -h, i, 0)) / (h * h);
    for (int j = 0; j < i; ++j)
      H(i, j) = H(j, i) =
          (at(i, h, j, h) - at(i, h, j, -h) - at(i, -h, j, h) + at(i, -h, j, -h)) / (4 * h * h);
  }
  Eigen::MatrixXd S = Eigen::MatrixXd::Constant(nf, nf, std::nan(""));
  bool singular = !H.allFinite();
  if (!singular) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
    const Eigen::VectorXd ev = es.eigenvalues();
    singular = !(ev.minCoeff() > 1e-12 * ev.cwiseAbs().maxCoeff());
    if (!singular)
      S = es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  }
  if (singular)
    r.warnings.push_back(
        "the Hessian of the likelihood is singular or not positive definite: the data do not "
        "determine the parameters (the +- are meaningless)");
  auto index = [&](const std::string& k) {
    for (int j = 0; j < nf; ++j)
      if (m.free[j] == k) return j;
    return -1;
  };
  for (int j = 0; j < nf; ++j) r.sigma.emplace_back(m.free[j], std::exp(z[j]) * std::sqrt(S(j, j)));
  const std::vector<std::pair<std::string, std::string>> parts = {
      {"k_s", "m_s"},  {"c", "m_s"},  {"k_us", "m_us"},
      {"m_s", "m_us"}, {"c", "m_us"}, {"k_s", "m_us"}};
  for (std::size_t i = 0; i < parts.size(); ++i) {
    Eigen::VectorXd a = Eigen::VectorXd::Zero(nf);
    if (int j = index(parts[i].first); j >= 0) a[j] += 1;
    if (int j = index(parts[i].second); j >= 0) a[j] -= 1;
    const double v = r.ratios[i].second;
    r.ratio_sigma.emplace_back(r.ratios[i].first, v * std::sqrt(a.dot(S * a)));
  }
  return r;
}

std::string OutputOnlyResult::report() const {
  std::string s = "output-only: -log L " + fmt(nll);
  if (global_nll != 0) s += " (after the global search: " + fmt(global_nll) + ")";
  s += "; " + std::to_string(windows) + " windows (" + std::to_string(skipped) + " skipped), " +
       std::to_string(bins) + " bins each\n";
  for (const auto& w : warnings) s += "warning: " + w + "\n";
  for (const auto& [k, v] : sigma) {
    const double x = k == "a_v"             ? prior.a_v
                     : k == "a_r"           ? prior.a_r
                     : k == "noise"         ? noise
                     : k == "support_level" ? support.level
                                            : param(params, k);
    s += "  " + k + " = " + fmt(x) + " +- " + fmt(v) + " (" + fmt(100 * v / x) + "%)\n";
  }
  for (std::size_t i = 0; i < ratios.size(); ++i) {
    const double x = ratios[i].second, v = ratio_sigma[i].second;
    s += "  " + ratios[i].first + " = " + fmt(x) + " +- " + fmt(v) + " (" + fmt(100 * v / x) +
         "%)\n";
  }
  return s;
}

}  // namespace rtw::qcar
