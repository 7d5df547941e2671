// The Kalman/RTS smoother of the quarter car against what it must equal: the model's spectra
// against the prior's and the quarter car's exact transfer functions, the smoothed profile and
// its SD against the exact conditional moments of a dense Gaussian solve, and the SD against the
// error's spread over many draws from the model.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <complex>
#include <numbers>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "rtw/qcar/smoother.hpp"

namespace {

using namespace rtw::qcar;
constexpr double kPi = std::numbers::pi;

SmootherModel model() {
  SmootherModel m;
  m.vehicle = example();
  m.prior.a_r = 2e-9;
  m.prior.w_b = 3;
  m.sensor.highpass = {0.318, 0.1};
  return m;
}

std::complex<double> response(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::RowVectorXd& C, double f, int col) {
  const std::complex<double> s(0, 2 * kPi * f);
  const Eigen::MatrixXcd M =
      s * Eigen::MatrixXcd::Identity(A.rows(), A.cols()) - A.cast<std::complex<double>>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(B.col(col).cast<std::complex<double>>());
  return C.cast<std::complex<double>>() * x;
}

// The profile's one-sided density from the state space equals prior_density; the ABA's transfer
// from the profile equals the quarter car's times the sensor's.
TEST(QcarSmoother, ModelSpectraAreThePriorsAndTheCarsTransferFunctions) {
  const SmootherModel m = model();
  for (double v : {5.0, 30.0}) {
    const AugmentedSystem s = augmented_system(m, v);
    for (double f : {0.7, 2.0, 11.0, 150.0}) {
      double density = 0;  // one-sided in Hz: 2 x the two-sided intensity x |G|^2
      for (int c = 0; c < s.L.cols(); ++c)
        density += 2 * s.intensity[c] * std::norm(response(s.A, s.L, s.profile, f, c));
      EXPECT_NEAR(density / prior_density(m.prior, f, v), 1, 1e-9) << v << " m/s, " << f << " Hz";
      // y / u: the ratio of the two responses to the same noise input.
      const auto ratio = response(s.A, s.L, s.H, f, 0) / response(s.A, s.L, s.profile, f, 0);
      const StateSpace car = state_space(m.vehicle);
      Eigen::MatrixXd B = car.B;
      const auto h_car = response(car.A, B, car.C, f, 0) + car.D;
      std::complex<double> h_sensor = 1;
      for (double c : m.sensor.highpass)
        h_sensor *= std::complex<double>(0, f) / std::complex<double>(c, f);
      EXPECT_LT(std::abs(ratio / (h_car * h_sensor) - 1.0), 1e-9) << f;
    }
  }
}

// The discrete model of a speed profile, computed here independently (Van Loan, unscaled).
struct Discrete {
  std::vector<Eigen::MatrixXd> Phi, Q;  // from k to k + 1
  Eigen::MatrixXd P0;
  Eigen::RowVectorXd H, u;
  double R;
};

Discrete discrete(const SmootherModel& m, const Eigen::VectorXd& speed, double rate) {
  Discrete d;
  for (Eigen::Index k = 0; k < speed.size(); ++k) {
    const AugmentedSystem s = augmented_system(m, speed[k]);
    const Eigen::Index n = s.A.rows();
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2 * n, 2 * n);
    M.topLeftCorner(n, n) = -s.A / rate;
    M.topRightCorner(n, n) = s.L * s.intensity.asDiagonal() * s.L.transpose() / rate;
    M.bottomRightCorner(n, n) = s.A.transpose() / rate;
    const Eigen::MatrixXd E = M.exp();
    d.Phi.push_back(E.bottomRightCorner(n, n).transpose());
    d.Q.push_back(d.Phi.back() * E.topRightCorner(n, n));
    if (k == 0) {
      d.H = s.H, d.u = s.profile;
      // The stationary covariance: the discrete Lyapunov equation by Kronecker product.
      const Eigen::MatrixXd& F = d.Phi[0];
      Eigen::MatrixXd Qs = 0.5 * (d.Q[0] + d.Q[0].transpose());
      Eigen::VectorXd q = Eigen::Map<Eigen::VectorXd>(Qs.data(), n * n);
      // vec(F P F') = (F kron F) vec(P); column-major vec.
      Eigen::MatrixXd KK = Eigen::MatrixXd::Identity(n * n, n * n);
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < n; ++j) KK.block(i * n, j * n, n, n) -= F(i, j) * F;
      Eigen::VectorXd p = KK.partialPivLu().solve(q);
      d.P0 = Eigen::Map<Eigen::MatrixXd>(p.data(), n, n);
    }
  }
  d.R = m.noise_density * rate / 2;
  return d;
}

// The exact conditional mean and SD of the profile given all of y: the joint Gaussian solved
// densely.
void exact(const Discrete& d, const Eigen::VectorXd& y, Eigen::VectorXd& mean,
           Eigen::VectorXd& sd) {
  const Eigen::Index N = y.size();
  std::vector<Eigen::MatrixXd> P(N);  // Cov x_k
  P[0] = d.P0;
  for (Eigen::Index k = 1; k < N; ++k)
    P[k] = d.Phi[k - 1] * P[k - 1] * d.Phi[k - 1].transpose() + d.Q[k - 1];
  Eigen::MatrixXd Syy(N, N), Suy(N, N);
  Eigen::VectorXd Suu(N);
  for (Eigen::Index k = 0; k < N; ++k) {
    // Cov(x_j, x_k) = Phi_{j-1} ... Phi_k P_k for j >= k.
    Eigen::MatrixXd C = P[k];
    for (Eigen::Index j = k; j < N; ++j) {
      if (j > k) C = d.Phi[j - 1] * C;
      Syy(j, k) = Syy(k, j) = d.H * C * d.H.transpose();
      Suy(j, k) = d.u * C * d.H.transpose();
      Suy(k, j) = d.H * C * d.u.transpose();
    }
    Suu[k] = d.u * P[k] * d.u.transpose();
    Syy(k, k) += d.R;
  }
  const Eigen::LDLT<Eigen::MatrixXd> L(Syy);
  mean = Suy * L.solve(y);
  const Eigen::MatrixXd W = L.solve(Suy.transpose());
  sd.resize(N);
  for (Eigen::Index k = 0; k < N; ++k) sd[k] = std::sqrt(Suu[k] - Suy.row(k).dot(W.col(k)));
}

Eigen::VectorXd draw(const Discrete& d, Eigen::VectorXd* profile, std::mt19937_64& rng) {
  const Eigen::Index N = static_cast<Eigen::Index>(d.Phi.size()), n = d.P0.rows();
  std::normal_distribution<double> g;
  auto normal = [&](const Eigen::MatrixXd& C) {
    Eigen::VectorXd z(n);
    for (auto& v : z) v = g(rng);
    const Eigen::LDLT<Eigen::MatrixXd> l(C);
    // x = P^T L sqrt(D) z has covariance C.
    Eigen::VectorXd w = l.vectorD().cwiseMax(0).cwiseSqrt().asDiagonal() * z;
    w = l.matrixL() * w;
    return Eigen::VectorXd(l.transpositionsP().transpose() * w);
  };
  Eigen::VectorXd x = normal(d.P0), y(N);
  profile->resize(N);
  for (Eigen::Index k = 0; k < N; ++k) {
    (*profile)[k] = d.u.dot(x);
    y[k] = d.H.dot(x) + std::sqrt(d.R) * g(rng);
    x = (d.Phi[k] * x + normal(d.Q[k])).eval();
  }
  return y;
}

Eigen::VectorXd ramp(Eigen::Index n, double from, double to) {
  return Eigen::VectorXd::LinSpaced(n, from, to);
}

void expect_exact(double rate, const Eigen::VectorXd& speed) {
  const SmootherModel m = model();
  const Discrete d = discrete(m, speed, rate);
  std::mt19937_64 rng(3);
  Eigen::VectorXd truth;
  const Eigen::VectorXd y = draw(d, &truth, rng);
  Eigen::VectorXd mean, sd;
  exact(d, y, mean, sd);
  // A record shorter than lag + block is smoothed exactly; the model at every sample's own speed.
  SmootherOptions o;
  o.speed_step = 1e-12;
  o.exact = true;
  const Smoothed s = smooth(m, y, speed, rate, o);
  const double rms = std::sqrt(mean.squaredNorm() / mean.size());
  EXPECT_LT((s.profile - mean).cwiseAbs().maxCoeff(), 1e-6 * rms) << rate;
  EXPECT_LT(((s.sd - sd).array() / sd.array()).abs().maxCoeff(), 1e-6) << rate;
}

TEST(QcarSmoother, EqualsTheExactConditionalMeanAt2667Hz) {
  expect_exact(2667, ramp(400, 20, 22));
}

TEST(QcarSmoother, EqualsTheExactConditionalMeanAt20625Hz) {
  expect_exact(20625, ramp(400, 30, 30.2));
}

// Over many draws from the model, the error's SD is the smoother's SD (within 5 %).
TEST(QcarSmoother, SdIsTheErrorsSpreadOverDraws) {
  const SmootherModel m = model();
  const double rate = 1000;
  const Eigen::Index N = 300;
  const Eigen::VectorXd speed = ramp(N, 15, 16);
  const Discrete d = discrete(m, speed, rate);
  std::mt19937_64 rng(7);
  Eigen::VectorXd sum2 = Eigen::VectorXd::Zero(N), sd;
  const int draws = 400;
  for (int r = 0; r < draws; ++r) {
    Eigen::VectorXd truth;
    const Eigen::VectorXd y = draw(d, &truth, rng);
    SmootherOptions o;
    o.exact = true;
    const Smoothed s = smooth(m, y, speed, rate, o);
    sum2 += (s.profile - truth).cwiseAbs2();
    sd = s.sd;
  }
  const double spread = std::sqrt(sum2.sum() / (N * draws)),
               predicted = std::sqrt(sd.squaredNorm() / N);
  EXPECT_NEAR(spread / predicted, 1, 0.05);
}

// Streamed (lag and block far shorter than the record), the smoother is the whole-record one to
// 1 % of the SD, and its likelihood the same.
TEST(QcarSmoother, StreamedBlocksMatchTheWholeRecordWhereTheLagSuffices) {
  const SmootherModel m = model();
  const double rate = 1000;
  const Eigen::Index N = 8000;
  const Eigen::VectorXd speed = ramp(N, 15, 18);
  const Discrete d = discrete(m, speed, rate);
  std::mt19937_64 rng(11);
  Eigen::VectorXd truth;
  const Eigen::VectorXd y = draw(d, &truth, rng);
  SmootherOptions whole;
  whole.lag = 10;
  whole.exact = true;
  const Smoothed ref = smooth(m, y, speed, rate, whole);
  SmootherOptions streamed;
  streamed.exact = true;
  streamed.lag = 3.0;
  streamed.block = 0.7;
  KalmanSmoother k(m, rate, streamed);
  Eigen::MatrixXd out(0, 2);
  for (Eigen::Index at = 0; at < N; at += 777) {
    const Eigen::Index len = std::min<Eigen::Index>(777, N - at);
    const Eigen::MatrixXd part = k.push(y.segment(at, len), speed.segment(at, len));
    out.conservativeResize(out.rows() + part.rows(), 2);
    out.bottomRows(part.rows()) = part;
  }
  const Eigen::MatrixXd tail = k.finish();
  out.conservativeResize(out.rows() + tail.rows(), 2);
  out.bottomRows(tail.rows()) = tail;
  ASSERT_EQ(out.rows(), N);
  const double sd = ref.sd.mean();
  EXPECT_LT((out.col(0) - ref.profile).cwiseAbs().maxCoeff(), 0.01 * sd);
  EXPECT_LT((out.col(1) - ref.sd).cwiseAbs().maxCoeff(), 0.01 * sd);
  EXPECT_NEAR(k.log_likelihood(), ref.log_likelihood, 1e-9 * std::abs(ref.log_likelihood));
}

// The steady-state smoother (the default) equals the exact one away from the record's ends: at
// constant speed to 0.5 % of the SD (3 s from the start the exact filter's slowest states have
// not settled), on a speed ramp of 20 % in 8 s to 5 % of it (3.4 % measured: the gains step at each
// 1 % of speed); the SDs to 1e-6 and 5 %.
TEST(QcarSmoother, SteadyStateEqualsExactAwayFromTheEnds) {
  SmootherModel m = model();
  m.support.level = 0.1;
  const double rate = 1000;
  const Eigen::Index N = 8000;
  for (const double end : {15.0, 18.0}) {
    const Eigen::VectorXd speed = ramp(N, 15, end);
    const Discrete d = discrete(m, speed, rate);
    std::mt19937_64 rng(5);
    Eigen::VectorXd truth;
    const Eigen::VectorXd y = draw(d, &truth, rng);
    SmootherOptions exact;
    exact.exact = true;
    const Smoothed e = smooth(m, y, speed, rate, exact), s = smooth(m, y, speed, rate);
    const Eigen::Index from = 3000, len = 2000;  // 3 s from either end
    const double sd = e.sd.segment(from, len).mean(), ramp_tol = 5e-2;
    EXPECT_LT((s.profile - e.profile).segment(from, len).cwiseAbs().maxCoeff(),
              (end == 15 ? 5e-3 : ramp_tol) * sd)
        << end;
    EXPECT_LT((s.sd - e.sd).segment(from, len).cwiseAbs().maxCoeff(),
              (end == 15 ? 1e-6 : ramp_tol) * sd)
        << end;
  }
}

// The support's lines in the ABA, from the state space (the response of H to the resonators'
// noise inputs, the last columns of L), equal support_density: the density the output-only fit
// (rtw/qcar/identify.hpp) puts in its likelihood is the smoother's.
TEST(QcarSmoother, SupportLinesInTheStateSpaceAreSupportDensity) {
  SmootherModel m = model();
  m.support.level = 0.1;
  m.support.harmonics = 3;
  for (double v : {4.0, 20.0}) {
    const AugmentedSystem s = augmented_system(m, v);
    const auto first = s.L.cols() - m.support.harmonics;
    for (double f : {1.0, v / 0.6, 1.7 * v / 0.6, 2 * v / 0.6, 90.0}) {
      double density = 0;
      for (auto c = first; c < s.L.cols(); ++c)
        density += 2 * s.intensity[c] * std::norm(response(s.A, s.L, s.H, f, static_cast<int>(c)));
      EXPECT_NEAR(density / support_density(m.support, f, v), 1, 1e-9)
          << v << " m/s, " << f << " Hz";
    }
  }
}

// The prior's variance is the stationary variance of the model's profile state (the discrete
// Lyapunov equation, solved above independently of prior_variance's quadrature).
TEST(QcarSmoother, PriorVarianceIsTheStationaryVarianceOfTheProfile) {
  for (double v : {3.0, 15.0}) {
    const Discrete d = discrete(model(), Eigen::VectorXd::Constant(1, v), 400);
    const double want = d.u * d.P0 * d.u.transpose();
    EXPECT_NEAR(prior_variance(model().prior, v) / want, 1, 1e-4) << v << " m/s";
  }
}

// The method of moments on records drawn from the model: the true model's scale is 1 (to the
// scatter of five 20 s records' mean square), a model whose every intensity is 4 times too large
// gets exactly a quarter of it, and scaling by it makes the SD cover the errors.
TEST(QcarSmoother, MomentScaleRecoversTheIntensitiesScale) {
  const SmootherModel truth = model();
  const double rate = 400;
  const Eigen::Index N = 8000;
  const Eigen::VectorXd speed = Eigen::VectorXd::Constant(N, 15);
  const Discrete d = discrete(truth, speed, rate);
  std::mt19937_64 rng(5);
  std::vector<AbaRecord> records;
  std::vector<Eigen::VectorXd> profiles(5);
  for (auto& u : profiles) records.push_back({draw(d, &u, rng), speed});
  const auto edge = static_cast<Eigen::Index>(rate);
  const double alpha = moment_scale(truth, records, rate, edge);
  std::cerr << "moment scale of the true model: " << alpha << "\n";
  EXPECT_NEAR(alpha, 1, 0.1);  // seeds 1-7: 0.93-1.04
  const SmootherModel wrong = scale_intensities(truth, 4);
  const double a4 = moment_scale(wrong, records, rate, edge);
  EXPECT_NEAR(a4 * 4 / alpha, 1, 1e-6);
  // The calibrated wrong model is the true one scaled by 4 a4 = alpha: its +-1.645 SD covers
  // about 90 % of the errors.
  const SmootherModel calibrated = scale_intensities(wrong, a4);
  double covered = 0, count = 0;
  for (std::size_t r = 0; r < records.size(); ++r) {
    const Smoothed s = smooth(calibrated, records[r].aba, speed, rate);
    const Eigen::ArrayXd e = (s.profile - profiles[r]).segment(edge, N - 2 * edge).array().abs();
    covered += (e < 1.645 * s.sd.segment(edge, N - 2 * edge).array()).cast<double>().sum();
    count += static_cast<double>(N - 2 * edge);
  }
  EXPECT_NEAR(covered / count, 0.90, 0.05);
}

// fit_smoother on data drawn from a known model. The smoother's profile error is smallest, in
// expectation, at the model that made the data (its posterior mean is the least-squares
// estimate); on one record the optimum scatters about it (a_v by tens of per cent on 40 s), so
// what is asserted is what a user gets: from a start far off, the fitted smoother is as good as
// the true model's on the record it was fitted on and on an independent one.
TEST(QcarSmootherFit, FittedSmootherIsAsGoodAsTheTrueModels) {
  SmootherModel truth_model = model();
  truth_model.sensor.highpass.clear();
  truth_model.prior.a_r = 0;
  const double rate = 400;
  const Eigen::Index N = 8000;
  const Eigen::VectorXd speed = Eigen::VectorXd::Constant(N, 15);
  const Discrete d = discrete(truth_model, speed, rate);
  std::mt19937_64 rng(11);
  Eigen::VectorXd profile, other_profile;
  const Eigen::VectorXd y = draw(d, &profile, rng), other_y = draw(d, &other_profile, rng);

  SmootherModel start = truth_model;
  start.vehicle.k_us *= 4;
  start.vehicle.k_s *= 2;
  start.vehicle.c *= 0.5;
  start.prior.a_v *= 10;
  FitOptions o;
  o.global_evals = 0;  // the local search alone: the start is in the basin
  const FitResult r = fit_smoother(profile, y, speed, rate, start, o);
  ASSERT_EQ(r.extra.size(), 4u);
  EXPECT_EQ(r.unit, "m");
  // The fitted model (a_v) and its SD's calibration (every intensity scaled alike).
  SmootherModel fitted = truth_model, calibrated = truth_model;
  fitted.vehicle = calibrated.vehicle = r.params;
  const double alpha = r.sd_scale * r.sd_scale;
  fitted.prior.a_v = r.extra[0].second / alpha;
  for (const auto& [k, v] : r.extra) {
    if (k == "a_v") calibrated.prior.a_v = v;
    if (k == "a_r") calibrated.prior.a_r = v;
    if (k == "support_level") calibrated.support.level = v;
    if (k == "noise_density") calibrated.noise_density = v;
  }
  // On data the model made, the SD needs little calibration (what it gets makes up for the
  // fitted a_v's scatter).
  EXPECT_NEAR(r.sd_scale, 1, 0.25);
  // The RMSE the fit reports is the smoother's, without the first and last second.
  auto rmse = [&](const SmootherModel& m, const Eigen::VectorXd& aba, const Eigen::VectorXd& u) {
    const Eigen::VectorXd e = smooth(m, aba, speed, rate).profile - u;
    const auto edge = static_cast<Eigen::Index>(rate);
    return std::sqrt(e.segment(edge, N - 2 * edge).squaredNorm() /
                     static_cast<double>(N - 2 * edge));
  };
  EXPECT_NEAR(rmse(fitted, y, profile), r.rmse, 1e-9 * r.rmse);
  EXPECT_LT(r.rmse, 1.001 * rmse(truth_model, y, profile));
  const double truth_other = rmse(truth_model, other_y, other_profile);
  EXPECT_GT(rmse(start, other_y, other_profile), 1.05 * truth_other);  // the start is off
  EXPECT_LT(rmse(fitted, other_y, other_profile), 1.02 * truth_other);
  // The calibration leaves the estimate and scales the SD to the error on the fitted record.
  const Smoothed a = smooth(fitted, y, speed, rate), b = smooth(calibrated, y, speed, rate);
  const auto edge = static_cast<Eigen::Index>(rate);
  EXPECT_LT((a.profile - b.profile).cwiseAbs().maxCoeff(), 1e-9 * r.rmse);
  EXPECT_NEAR(b.sd.segment(edge, N - 2 * edge).norm() / a.sd.segment(edge, N - 2 * edge).norm(),
              r.sd_scale, 1e-6 * r.sd_scale);
  EXPECT_NEAR(
      std::sqrt(b.sd.segment(edge, N - 2 * edge).squaredNorm() / static_cast<double>(N - 2 * edge)),
      r.rmse, 1e-6 * r.rmse);
  // On the independent record, the calibrated +-1.645 SD covers 90 % of the errors.
  const Smoothed c = smooth(calibrated, other_y, speed, rate);
  const Eigen::ArrayXd e = (c.profile - other_profile).segment(edge, N - 2 * edge).array().abs();
  const double covered =
      (e < 1.645 * c.sd.segment(edge, N - 2 * edge).array()).cast<double>().mean();
  EXPECT_NEAR(covered, 0.90, 0.05);
}

}  // namespace
