// Each library of the design, linked and answering a problem with a known exact solution, so a
// broken install is found here and not deep inside a later stage.
#include <gtest/gtest.h>

#include <ceres/ceres.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <Eigen/Dense>
#include <cmath>
#include <nlopt.hpp>
#include <opencv2/core.hpp>
#include <unsupported/Eigen/MatrixFunctions>

namespace {

TEST(Dependencies, CvodeIntegratesExponentialDecay) {
  SUNContext ctx;
  ASSERT_EQ(SUNContext_Create(nullptr, &ctx), 0);
  N_Vector y = N_VNew_Serial(1, ctx);
  NV_Ith_S(y, 0) = 1.0;
  void* mem = CVodeCreate(CV_BDF, ctx);
  auto rhs = [](sunrealtype, N_Vector y, N_Vector dy, void*) {
    NV_Ith_S(dy, 0) = -NV_Ith_S(y, 0);
    return 0;
  };
  ASSERT_EQ(CVodeInit(mem, rhs, 0.0, y), CV_SUCCESS);
  CVodeSStolerances(mem, 1e-10, 1e-12);
  SUNMatrix A = SUNDenseMatrix(1, 1, ctx);
  SUNLinearSolver LS = SUNLinSol_Dense(y, A, ctx);
  CVodeSetLinearSolver(mem, LS, A);
  sunrealtype t = 0;
  ASSERT_GE(CVode(mem, 2.0, y, &t, CV_NORMAL), 0);
  EXPECT_NEAR(NV_Ith_S(y, 0), std::exp(-2.0), 1e-8);
  CVodeFree(&mem);
  SUNLinSolFree(LS);
  SUNMatDestroy(A);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
}

TEST(Dependencies, NloptFindsTheMinimumOfAQuadratic) {
  nlopt::opt opt(nlopt::GN_DIRECT_L, 2);
  opt.set_lower_bounds({-10, -10});
  opt.set_upper_bounds({10, 10});
  opt.set_min_objective([](const std::vector<double>& x, std::vector<double>&,
                           void*) { return (x[0] - 3) * (x[0] - 3) + (x[1] + 1) * (x[1] + 1); },
                        nullptr);
  opt.set_maxeval(2000);
  std::vector<double> x = {0, 0};
  double f = 0;
  opt.optimize(x, f);
  EXPECT_NEAR(x[0], 3, 1e-2);
  EXPECT_NEAR(x[1], -1, 1e-2);
}

struct LineResidual {
  double x, y;
  template <typename T>
  bool operator()(const T* ab, T* r) const {
    r[0] = T(y) - (ab[0] * T(x) + ab[1]);
    return true;
  }
};

TEST(Dependencies, CeresFitsAStraightLineExactly) {
  double ab[2] = {0, 0};
  ceres::Problem problem;
  for (int i = 0; i < 10; ++i)
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(new LineResidual{1.0 * i, 2.5 * i - 4}),
        nullptr, ab);
  ceres::Solver::Options options;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  EXPECT_NEAR(ab[0], 2.5, 1e-9);
  EXPECT_NEAR(ab[1], -4, 1e-9);
}

TEST(Dependencies, OpenCvDftOfAnImpulseIsFlat) {
  cv::Mat x = cv::Mat::zeros(1, 8, CV_64F), X;
  x.at<double>(0, 3) = 1.0;
  cv::dft(x, X, cv::DFT_COMPLEX_OUTPUT);
  for (int k = 0; k < 8; ++k) {
    auto v = X.at<cv::Vec2d>(0, k);
    EXPECT_NEAR(std::hypot(v[0], v[1]), 1.0, 1e-12);
    EXPECT_NEAR(std::atan2(v[1], v[0]), std::remainder(-2 * M_PI * 3 * k / 8, 2 * M_PI), 1e-12);
  }
}

TEST(Dependencies, EigenMatrixExponentialOfARotation) {
  Eigen::Matrix2d A;
  A << 0, -1, 1, 0;
  Eigen::Matrix2d E = (A * M_PI / 2).exp();
  EXPECT_NEAR(E(0, 0), 0, 1e-12);
  EXPECT_NEAR(E(1, 0), 1, 1e-12);
}

}  // namespace
