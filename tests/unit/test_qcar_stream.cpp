// The quarter car streamed: simulate and invert as kernels give, block by block, what the
// whole-signal computation gives (the recursions carry their state across blocks, the drift
// suppression equals the whole-signal zero-phase high-pass), whatever the block sizes.
#include <gtest/gtest.h>

#include <cstdio>

#include "qcar_test_util.hpp"
#include "rtw/qcar/qcar.hpp"

namespace rtw::qcar {
namespace {

// The kernel's output with the input pushed in blocks of the given sizes (cycled).
Eigen::MatrixXd run_blocks(stage::Kernel& k, const Eigen::VectorXd& x,
                           const std::vector<Eigen::Index>& sizes) {
  std::vector<Eigen::MatrixXd> parts;
  Eigen::Index at = 0;
  for (std::size_t j = 0; at < x.size(); ++j) {
    const Eigen::Index n = std::min(sizes[j % sizes.size()], x.size() - at);
    parts.push_back(k.push(x.segment(at, n)));
    at += n;
  }
  parts.push_back(k.finish());
  Eigen::Index rows = 0;
  for (const auto& p : parts) rows += p.rows();
  Eigen::MatrixXd y(rows, parts.back().cols());
  rows = 0;
  for (const auto& p : parts) y.middleRows(rows, p.rows()) = p, rows += p.rows();
  return y;
}

const std::vector<Eigen::Index> kOdd = {1, 7, 333, 4095, 4097, 20000};

QuarterCarParams nonlinear() {
  QuarterCarParams p = example();
  p.c_h = 1e11, p.f_c = 200, p.k_3 = 1e12;
  return p;
}

TEST(Stream, SimulateInBlocksEqualsOnePush) {
  const double rate = 2667;
  const Eigen::Index n = 30000;
  const Eigen::VectorXd u = 1e-2 * random_profile(n, 5) + sines(n, rate);
  for (const QuarterCarParams& p : {example(), nonlinear()})
    for (Method m : {Method::exact, Method::cvode}) {
      if (m == Method::exact && !p.linear()) continue;
      IntegratorOptions o;
      o.method = m;
      auto whole = simulate_kernel(p, rate, o, true);
      const Eigen::MatrixXd ref = run_blocks(*whole, u, {n});
      ASSERT_EQ(ref.rows(), n);
      ASSERT_EQ(ref.cols(), 6);
      auto blocks = simulate_kernel(p, rate, o, true);
      const Eigen::MatrixXd got = run_blocks(*blocks, u, kOdd);
      ASSERT_EQ(got.rows(), n);
      // The same arithmetic in the same order: CVODE stops on a fixed grid, not at blocks.
      EXPECT_EQ((got - ref).cwiseAbs().maxCoeff(), 0.0) << int(m) << p.linear();
    }
}

TEST(Stream, RawInverseInBlocksEqualsOnePush) {
  const double rate = 2667;
  const Eigen::Index n = 30000;
  const Eigen::VectorXd y = simulate(example(), sines(n, rate), rate).aba;
  for (const QuarterCarParams& p : {example(), nonlinear()})
    for (Method m : {Method::exact, Method::cvode}) {
      if (m == Method::exact && !p.linear()) continue;
      InvertOptions o;
      o.integrator.method = m;
      o.highpass = 0;
      auto whole = invert_kernel(p, rate, o);
      const Eigen::MatrixXd ref = run_blocks(*whole, y, {n});
      auto blocks = invert_kernel(p, rate, o);
      const Eigen::MatrixXd got = run_blocks(*blocks, y, kOdd);
      ASSERT_EQ(got.rows(), n);
      EXPECT_EQ((got - ref).cwiseAbs().maxCoeff(), 0.0) << int(m) << p.linear();
    }
}

TEST(Stream, InvertInBlocksEqualsTheWholeSignalDriftSuppression) {
  // Long enough for the ZeroPhaseFilter to work in several blocks: 300 s at 500 Hz, 0.5 Hz.
  const double rate = 500;
  const Eigen::Index n = static_cast<Eigen::Index>(300 * rate);
  const Eigen::VectorXd u = random_profile(n, 9) + sines(n, rate);
  IntegratorOptions ex;
  ex.method = Method::exact;
  const Eigen::VectorXd y = simulate(example(), u, rate, ex).aba;
  {
    InvertOptions o;
    o.integrator.method = Method::exact;
    o.highpass = 0.5;
    InvertOptions raw = o;
    raw.highpass = 0;
    // The independent reference: the raw inverse, then the whole-signal filtfilt.
    auto r = invert_kernel(example(), rate, raw);
    const Eigen::VectorXd want =
        highpass_zero_phase(run_blocks(*r, y, {n}).col(0), rate, o.highpass);
    auto k = invert_kernel(example(), rate, o, 2);
    const Eigen::MatrixXd got = run_blocks(*k, y, kOdd);
    ASSERT_EQ(got.rows(), n);
    EXPECT_LT((got.col(0) - want).cwiseAbs().maxCoeff(), 1e-12 * want.cwiseAbs().maxCoeff());
  }
}

TEST(Stream, ShortInvertFallsBackToTheWholeSignal) {
  // Shorter than the pad (3 / highpass s): the pad is n - 1, as before.
  const double rate = 2667;
  const Eigen::VectorXd y = sines(2000, rate);
  InvertOptions o;
  o.integrator.method = Method::exact;
  InvertOptions raw = o;
  raw.highpass = 0;
  auto r = invert_kernel(example(), rate, raw);
  const Eigen::VectorXd want =
      highpass_zero_phase(run_blocks(*r, y, {2000}).col(0), rate, o.highpass);
  auto k = invert_kernel(example(), rate, o);
  EXPECT_LT((run_blocks(*k, y, kOdd).col(0) - want).norm(), 1e-12 * want.norm());
}

TEST(Stream, CvodeRoundTripInBlocks) {
  // invert(simulate(u)) with CVODE both ways, streamed, recovers u (drift-suppressed alike).
  const double rate = 20625;
  const Eigen::Index n = static_cast<Eigen::Index>(3 * rate);
  const Eigen::VectorXd u = random_profile(n, 11) + sines(n, rate);
  auto s = simulate_kernel(example(), rate, {}, false);
  const Eigen::VectorXd y = run_blocks(*s, u, kOdd).col(0);
  InvertOptions o;
  // A 1 Hz drift high-pass: with the default 0.25 Hz on this 3 s signal more of the integration
  // error below 1 Hz passes and the error is 6.0e-3 (measured; 5.8e-2 at the former defaults).
  o.highpass = 1;
  auto k = invert_kernel(example(), rate, o);
  const Eigen::VectorXd got = run_blocks(*k, y, kOdd).col(0);
  const Eigen::VectorXd want = suppress_drift(u, rate, o.highpass);
  // At the default tolerances 1.3e-3 (measured; 1.8e-3 with the four-state inverse at
  // simulate's tolerances, 6e-3 at the former defaults): the forward model's integration error,
  // integrated twice by the inverse, and the interpolants' own difference.
  const double e = rel_rms_middle(got, want, rate, 0.8);
  InvertOptions slow = o;
  slow.highpass = InvertOptions{}.highpass;
  const double e_default = rel_rms_middle(invert(example(), y, rate, slow),
                                          suppress_drift(u, rate, slow.highpass), rate, 0.8);
  std::printf("round trip: %.2g (1 Hz high-pass), %.2g (0.25 Hz)\n", e, e_default);
  EXPECT_LT(e, 1e-2);
}

}  // namespace
}  // namespace rtw::qcar
