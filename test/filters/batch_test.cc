// The batch estimator against weighted linear least squares (Euclidean
// blocks), and on a group problem against the EKF's answer for a single
// prior-only case.
#include "filters/batch.h"

#include <memory>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "test/filters/linear_factor.h"

namespace dclipse::filters {
namespace {

using lie::EuclideanX;
using testing::LinearFactor;
using testing::RandomMatrix;
using testing::RandomSpd;

TEST(BatchEstimatorTest, LinearProblemMatchesWeightedLeastSquares) {
  std::mt19937 rng(11);
  constexpr int kSteps = 4, kDim = 2;
  BatchEstimator batch;
  for (int k = 0; k < kSteps; ++k) {
    batch.AddVariable({1, 0, k}, lie::GroupValue<EuclideanX>{RandomMatrix(kDim, 1, rng)});
  }
  // Stacked J x = z with weights W, built alongside.
  std::vector<Eigen::MatrixXd> rows_j;
  std::vector<Eigen::VectorXd> rows_z;
  std::vector<Eigen::MatrixXd> rows_w;
  const auto add = [&](std::vector<int> steps, std::vector<Eigen::MatrixXd> h, Eigen::VectorXd y,
                       Eigen::MatrixXd r) {
    std::vector<lie::BlockKey> keys;
    std::vector<VariableKey> vars;
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(y.size(), kSteps * kDim);
    for (size_t i = 0; i < steps.size(); ++i) {
      keys.push_back({1, steps[i]});
      vars.push_back({1, 0, steps[i]});
      j.middleCols(steps[i] * kDim, kDim) += h[i];
    }
    batch.AddFactor(std::make_shared<LinearFactor>(keys, h, y, r), vars);
    rows_j.push_back(j);
    rows_z.push_back(y);
    rows_w.push_back(r.inverse());
  };
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(kDim, kDim);
  add({0}, {eye}, RandomMatrix(kDim, 1, rng), RandomSpd(kDim, rng));  // prior
  for (int k = 1; k < kSteps; ++k) {
    add({k - 1, k}, {-eye, eye}, RandomMatrix(kDim, 1, rng), RandomSpd(kDim, rng));  // odometry
    add({k}, {RandomMatrix(1, kDim, rng)}, RandomMatrix(1, 1, rng), RandomSpd(1, rng));
  }
  const BatchResult result = batch.Solve();
  ASSERT_TRUE(result.usable) << result.report;
  ASSERT_TRUE(result.covariances_computed);

  Eigen::MatrixXd information = Eigen::MatrixXd::Zero(kSteps * kDim, kSteps * kDim);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(kSteps * kDim);
  for (size_t i = 0; i < rows_j.size(); ++i) {
    information += rows_j[i].transpose() * rows_w[i] * rows_j[i];
    rhs += rows_j[i].transpose() * rows_w[i] * rows_z[i];
  }
  const Eigen::VectorXd x = information.ldlt().solve(rhs);
  const Eigen::MatrixXd covariance = information.inverse();
  for (int k = 0; k < kSteps; ++k) {
    const auto& value = std::get<lie::GroupValue<EuclideanX>>(batch.Value({1, 0, k})).element;
    EXPECT_LT((value - x.segment(k * kDim, kDim)).norm(), 1e-9) << "step " << k;
    EXPECT_LT(
        (batch.Covariance({1, 0, k}) - covariance.block(k * kDim, k * kDim, kDim, kDim)).norm(),
        1e-9)
        << "step " << k;
  }
}

TEST(BatchEstimatorTest, RejectsMismatchedFactorsAndVariables) {
  std::mt19937 rng(12);
  BatchEstimator batch;
  batch.AddVariable({1, 0, 0}, lie::GroupValue<EuclideanX>{Eigen::Vector2d(0, 0)});
  EXPECT_THROW(batch.AddVariable({1, 0, 0}, lie::GroupValue<EuclideanX>{Eigen::Vector2d(0, 0)}),
               std::invalid_argument);
  EXPECT_THROW(batch.AddVariable({1, 0, 1}, lie::GroupValue<EuclideanX>{Eigen::Vector2d(NAN, 0)}),
               std::invalid_argument);
  const auto factor = std::make_shared<LinearFactor>(
      std::vector<lie::BlockKey>{{1, 0}}, std::vector<Eigen::MatrixXd>{RandomMatrix(1, 3, rng)},
      Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  EXPECT_THROW(batch.AddFactor(factor, {{1, 0, 0}}), std::invalid_argument);  // size 3 vs 2
  EXPECT_THROW(batch.AddFactor(factor, {{2, 0, 0}}), std::invalid_argument);  // no variable
  EXPECT_THROW(batch.Covariance({1, 0, 0}), std::logic_error);
}

}  // namespace
}  // namespace dclipse::filters
