// The quarter car as a linear operator (QuarterCarOperator): its forward is simulate()'s exact
// route; its adjoint passes the dot-product test to rounding and gives the gradient of a
// least-squares loss that central finite differences confirm.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rtw/error.hpp"
#include "rtw/qcar/operator.hpp"

namespace rtw::qcar {
namespace {

constexpr double kRate = 2667;

Eigen::VectorXd random_profile(Eigen::Index n, unsigned seed, double scale) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Eigen::VectorXd u(n);
  double lp = 0;  // a red profile, as a track's is
  for (Eigen::Index i = 0; i < n; ++i) u[i] = lp = 0.99 * lp + scale * g(rng);
  return u;
}

TEST(QuarterCarOperator, ApplyIsTheExactSimulation) {
  const QuarterCarParams p = example();
  const Eigen::VectorXd u = random_profile(5000, 1, 1e-5);
  IntegratorOptions exact;
  exact.method = Method::exact;
  const Eigen::VectorXd want = simulate(p, u, kRate, exact).aba;
  const Eigen::VectorXd got = QuarterCarOperator(p, kRate).apply(u);
  EXPECT_LT((got - want).norm(), 1e-12 * want.norm());
}

TEST(QuarterCarOperator, AdjointPassesTheDotProductTest) {
  const QuarterCarOperator H(example(), kRate);
  for (unsigned seed : {2u, 3u, 4u}) {
    const Eigen::VectorXd u = random_profile(3000, seed, 1e-5);
    const Eigen::VectorXd r = random_profile(3000, seed + 10, 1.0);
    const double lhs = H.apply(u).dot(r), rhs = u.dot(H.adjoint(r));
    EXPECT_NEAR(lhs, rhs, 1e-11 * std::abs(lhs)) << seed;
  }
  EXPECT_EQ(H.apply(Eigen::VectorXd()).size(), 0);
  EXPECT_EQ(H.adjoint(Eigen::VectorXd(1).setConstant(2)).size(), 1);
}

TEST(QuarterCarOperator, AdjointIsTheGradientOfTheLoss) {
  // L(u) = 1/2 |H u - a|^2, dL/du = H^T (H u - a), against central differences at samples
  // across the record (the first, inside, the last).
  const QuarterCarOperator H(example(), kRate);
  const Eigen::VectorXd u = random_profile(2000, 5, 1e-5);
  const Eigen::VectorXd a = H.apply(random_profile(2000, 6, 1e-5));
  auto loss = [&](const Eigen::VectorXd& v) { return 0.5 * (H.apply(v) - a).squaredNorm(); };
  const Eigen::VectorXd grad = H.adjoint(H.apply(u) - a);
  for (Eigen::Index i : {0, 1, 700, 1500, 1998, 1999}) {
    const double h = 1e-9;
    Eigen::VectorXd up = u, down = u;
    up[i] += h, down[i] -= h;
    const double fd = (loss(up) - loss(down)) / (2 * h);
    EXPECT_NEAR(grad[i], fd, 1e-6 * std::abs(grad[i]) + 1e-9) << i;
  }
}

TEST(QuarterCarOperator, StreamIsApplySampleBySample) {
  const QuarterCarOperator H(example(), kRate);
  const Eigen::VectorXd u = random_profile(3000, 7, 1e-5);
  const Eigen::VectorXd want = H.apply(u);
  QuarterCarOperator::Stream s(H);
  for (Eigen::Index k = 0; k < u.size(); ++k) ASSERT_EQ(s.push(u[k]), want[k]) << k;
}

TEST(QuarterCarOperator, SettlingIsWhereTheStepResponseStaysSmall) {
  // The step response from rest (apply of 0, 1, 1, ...) exceeds the fraction of its peak at
  // sample W and never after it, over a record many times W long.
  const QuarterCarOperator H(example(), kRate);
  for (double fraction : {0.1, 0.01, 0.001}) {
    const Eigen::Index W = H.settling(fraction);
    ASSERT_GT(W, 10) << fraction;
    Eigen::VectorXd step = Eigen::VectorXd::Ones(20 * W + 100);
    step[0] = 0;
    const Eigen::VectorXd y = H.apply(step).cwiseAbs();
    const double peak = y.maxCoeff();
    EXPECT_GT(y[W], fraction * peak) << fraction;
    EXPECT_LE(y.tail(y.size() - W - 1).maxCoeff(), fraction * peak) << fraction;
  }
  EXPECT_GT(H.settling(0.001), H.settling(0.01));
}

TEST(QuarterCarOperator, NeedsTheLinearModel) {
  QuarterCarParams p = example();
  p.c_h = 1e10;
  EXPECT_THROW(QuarterCarOperator(p, kRate), DataError);
}

}  // namespace
}  // namespace rtw::qcar
