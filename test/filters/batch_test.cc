// The batch estimator against weighted linear least squares (Euclidean
// blocks), and on a group problem against the EKF's answer for a single
// prior-only case.
#include "filters/batch.h"

#include <memory>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "factors/prior.h"
#include "factors/relative_motion.h"
#include "filters/preintegration.h"
#include "filters/unicycle.h"
#include "test/filters/linear_factor.h"

namespace dclipse::filters {
namespace {

using lie::EuclideanX;
using testing::LinearFactor;
using testing::RandomMatrix;
using testing::RandomSpd;

// A trajectory of Euclidean blocks over key frames 0..3 (steps of one block
// (1, 0)): odometry factors between consecutive frames, built over their
// two frames, and measurements built for the current state (step 0) and
// placed at their frame with AtStep.
TEST(BatchEstimatorTest, LinearProblemOverKeyFramesMatchesWeightedLeastSquares) {
  std::mt19937 rng(11);
  constexpr int kSteps = 4, kDim = 2;
  BatchEstimator batch;
  for (int k = 0; k < kSteps; ++k) {
    batch.AddVariable({1, 0, k}, lie::GroupValue<EuclideanX>{RandomMatrix(kDim, 1, rng)});
  }
  // Stacked J x = z with weights W, built alongside: the variable of step k
  // is columns [k kDim, (k + 1) kDim).
  std::vector<Eigen::MatrixXd> rows_j;
  std::vector<Eigen::VectorXd> rows_z;
  std::vector<Eigen::MatrixXd> rows_w;
  // r = sum_i H_i x_i - y with random y and R over `keys`, moved to key
  // frame `frame` if one is given.
  const auto add = [&](std::vector<lie::BlockKey> keys, std::vector<Eigen::MatrixXd> h,
                       std::optional<int> frame) {
    const Eigen::VectorXd y = RandomMatrix(static_cast<int>(h[0].rows()), 1, rng);
    const Eigen::MatrixXd r = RandomSpd(static_cast<int>(y.size()), rng);
    std::shared_ptr<const factors::Factor> factor = std::make_shared<LinearFactor>(keys, h, y, r);
    if (frame) factor = factor->AtStep(*frame);
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(y.size(), kSteps * kDim);
    for (size_t i = 0; i < h.size(); ++i) {
      j.middleCols(factor->blocks()[i].key.step * kDim, kDim) += h[i];
    }
    batch.AddFactor(std::move(factor));
    rows_j.push_back(j);
    rows_z.push_back(y);
    rows_w.push_back(r.inverse());
  };
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(kDim, kDim);
  add({{1, 0, 0}}, {eye}, std::nullopt);  // prior
  for (int k = 1; k < kSteps; ++k) {
    add({{1, 0, k - 1}, {1, 0, k}}, {-eye, eye}, std::nullopt);  // odometry
    add({{1, 0}}, {RandomMatrix(1, kDim, rng)}, k);              // a measurement of frame k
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
  EXPECT_THROW(batch.AddFactor(factor), std::invalid_argument);             // size 3 vs 2
  EXPECT_THROW(batch.AddFactor(factor->AtStep(4)), std::invalid_argument);  // no variable
  EXPECT_THROW(batch.Covariance({1, 0, 0}), std::logic_error);
}

// Two SE2 robots, 3 s of odometry; robot 1 has a prior and GPS, robot 2 no
// prior at all, only odometry and two-tag ranges to robot 1. On noiseless data, starting
// robot 2's trajectory 1.5 m and 0.3 rad off, the joint problem must return
// both true trajectories: robot 2 is located only through the inter-robot
// factors that link the two trajectories.
TEST(BatchEstimatorTest, MultiRobotProblemLinkedByInterRobotRanges) {
  using lie::SE2;
  constexpr double kDt = 0.01;
  constexpr int kSteps = 300, kEvery = 10;
  const UnicycleModel model({0.01, 0.02, 0.0});
  const std::vector<Eigen::Vector2d> tags = {{0.3, 0.2}, {-0.3, -0.2}};
  std::vector<std::vector<SE2::Element>> truth(2);
  truth[0].push_back(SE2::Make(0.3, Eigen::Vector2d(0.0, 0.0)));
  truth[1].push_back(SE2::Make(-1.0, Eigen::Vector2d(4.0, 2.0)));
  const std::vector<Eigen::Vector2d> inputs = {{0.2, 1.0}, {-0.3, 0.8}};
  for (int r = 0; r < 2; ++r) {
    for (int k = 0; k < kSteps; ++k) {
      truth[r].push_back(truth[r].back() * SE2::Exp(kDt * UnicycleModel::TwistOf(inputs[r])));
    }
  }
  BatchEstimator batch;
  const SE2::Tangent offset(0.3, 1.5, -1.0);
  for (int r = 0; r < 2; ++r) {
    for (int k = 0; k <= kSteps; k += kEvery) {
      const SE2::Element guess = r == 0 ? truth[r][k] : SE2::Plus(truth[r][k], offset);
      batch.AddVariable({r + 1, 0, k}, lie::GroupValue<SE2>{guess});
    }
  }
  const Eigen::Matrix3d tight = 1e-4 * Eigen::Matrix3d::Identity();
  batch.AddFactor(std::make_shared<factors::Prior>(
      factors::Prior::OnBlock<SE2>({1, 0, 0}, truth[0][0], tight)));
  for (int r = 0; r < 2; ++r) {
    UnicyclePreintegrator preintegrator(model, 0.0);
    for (int k = 0; k < kSteps; ++k) {
      preintegrator.Integrate(inputs[r], kDt);
      if ((k + 1) % kEvery != 0) continue;
      batch.AddFactor(std::make_shared<factors::RelativeMotion>(
          lie::BlockKey{r + 1, 0, k + 1 - kEvery}, lie::BlockKey{r + 1, 0, k + 1},
          preintegrator.rmi()));
      preintegrator.Reset((k + 1) * kDt);
    }
  }
  int inter_robot = 0;
  for (int k = 0; k <= kSteps; k += kEvery) {
    batch.AddFactor(std::make_shared<factors::GlobalPosition<SE2>>(
        lie::BlockKey{1, 0, k}, truth[0][k].topRightCorner<2, 1>(),
        0.01 * Eigen::Matrix2d::Identity()));
    for (const Eigen::Vector2d& la : tags) {
      for (const Eigen::Vector2d& lb : tags) {
        const Eigen::Vector2d pa =
            truth[0][k].topRightCorner<2, 1>() + truth[0][k].topLeftCorner<2, 2>() * la;
        const Eigen::Vector2d pb =
            truth[1][k].topRightCorner<2, 1>() + truth[1][k].topLeftCorner<2, 2>() * lb;
        batch.AddFactor(std::make_shared<factors::InterRobotRange<SE2>>(
            lie::BlockKey{1, 0, k}, lie::BlockKey{2, 0, k}, (pa - pb).norm(), 1e-4, la, lb));
        ++inter_robot;
      }
    }
  }
  EXPECT_EQ(inter_robot, 31 * 4);
  const BatchResult result = batch.Solve();
  ASSERT_TRUE(result.usable) << result.report;
  double worst = 0.0;
  for (int r = 0; r < 2; ++r) {
    for (int k = 0; k <= kSteps; k += kEvery) {
      const auto& x = std::get<lie::GroupValue<SE2>>(batch.Value({r + 1, 0, k})).element;
      worst = std::max(worst, SE2::Minus(truth[r][k], x).norm());
    }
  }
  EXPECT_LT(worst, 1e-6) << result.report;
}

}  // namespace
}  // namespace dclipse::filters
