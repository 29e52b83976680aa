// The RelativeMotion factors: Ceres' GradientChecker on FactorCostFunction
// over the lie manifolds at random states, zero residual at states
// propagated exactly by the RMI, consistency with ApplyRmi, bad input.
#include "factors/relative_motion.h"

#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include "factors/ceres_cost.h"
#include "filters/preintegration.h"
#include "lie/ceres_manifold.h"
#include "motion_test_util.h"

namespace dclipse::filters {
namespace {

using factors::FactorCostFunction;
using factors::ImuRelativeMotion;
using factors::RelativeMotion;

const UnicycleNoise kUnicycleNoise{0.05, 0.2, 0.05};
const ImuNoise kImuNoise{0.02, 0.1, 0.005, 0.05};

template <class Rng>
Se2Rmi MakeSe2Rmi(Rng& rng) {
  UnicyclePreintegrator preintegrator(UnicycleModel(kUnicycleNoise), 1.0);
  std::normal_distribution<double> normal;
  for (int k = 0; k < 100; ++k) {
    preintegrator.Integrate(UnicycleModel::Input(2.0 + normal(rng), 1.0 + normal(rng)), 0.02);
  }
  return preintegrator.rmi();
}

ImuModel::Bias LinearizationBias() {
  ImuModel::Bias b;
  b << 0.01, 0.02, -0.01, 0.1, -0.2, 0.05;
  return b;
}

template <class Rng>
ImuRmi MakeImuRmi(Rng& rng) {
  ImuPreintegrator preintegrator(ImuModel(kImuNoise), LinearizationBias(), 0.5);
  for (int k = 0; k < 200; ++k) {
    ImuModel::Input u;
    u.head<3>() = Eigen::Vector3d(1.0, -2.0, 0.5) + testing::RandomVector<3>(rng, 0.5);
    u.tail<3>() = Eigen::Vector3d(0.5, 0.0, 9.8) + testing::RandomVector<3>(rng, 1.0);
    preintegrator.Integrate(u, 0.005);
  }
  return preintegrator.rmi();
}

std::vector<std::unique_ptr<ceres::Manifold>> ManifoldsOf(const factors::Factor& factor) {
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds;
  for (const factors::BlockSpec& block : factor.blocks()) {
    manifolds.push_back(lie::MakeManifold(block.kind, block.dof));
  }
  return manifolds;
}

void ExpectGradientCheckPasses(const std::shared_ptr<const factors::Factor>& factor,
                               const std::vector<const double*>& blocks) {
  const FactorCostFunction cost(factor);
  const auto owned = ManifoldsOf(*factor);
  std::vector<const ceres::Manifold*> manifolds;
  for (const auto& m : owned) manifolds.push_back(m.get());
  const ceres::NumericDiffOptions options;
  const ceres::GradientChecker checker(&cost, &manifolds, options);
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(blocks.data(), 1e-6, &results)) << results.error_log;
}

TEST(RelativeMotionTest, GradientCheckerAcceptsSe2FactorAtRandomStates) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 10; ++trial) {
    const Se2Rmi rmi = MakeSe2Rmi(rng);
    const auto factor =
        std::make_shared<RelativeMotion>(lie::BlockKey{1, 0}, lie::BlockKey{1, 1}, rmi);
    lie::SE2::Element x_p = lie::SE2::Random(rng);
    // X_q far from the prediction: the residual is large, JrInv far from I.
    lie::SE2::Element x_q = lie::SE2::Plus(rmi.Predict(x_p), testing::RandomVector<3>(rng, 0.8));
    ExpectGradientCheckPasses(factor, {x_p.data(), x_q.data()});
  }
}

TEST(RelativeMotionTest, GradientCheckerAcceptsImuFactorAtRandomStates) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 10; ++trial) {
    const ImuRmi rmi = MakeImuRmi(rng);
    const auto factor = std::make_shared<ImuRelativeMotion>(
        lie::BlockKey{2, 0}, lie::BlockKey{2, 1}, lie::BlockKey{2, 2}, rmi);
    lie::SE23::Element t_p = lie::SE23::Random(rng);
    Eigen::Matrix<double, 6, 1> b_p = LinearizationBias() + testing::RandomVector<6>(rng, 0.1);
    lie::SE23::Element t_q =
        lie::SE23::Plus(rmi.PredictPose(t_p, b_p), testing::RandomVector<9>(rng, 0.5));
    ExpectGradientCheckPasses(factor, {t_p.data(), b_p.data(), t_q.data()});
  }
}

TEST(RelativeMotionTest, ResidualVanishesAtStatesPropagatedByTheRmi) {
  std::mt19937 rng(43);
  const Se2Rmi rmi2 = MakeSe2Rmi(rng);
  const RelativeMotion factor2({3, 0}, {3, 1}, rmi2);
  const lie::SE2::Element x_p = lie::SE2::Random(rng);
  const Propagation prop2 = ApplyRmi(3, x_p, rmi2);
  const lie::SE2::Element x_q = std::get<lie::GroupValue<lie::SE2>>(prop2.values[0]).element;
  Eigen::Vector3d r2;
  const double* blocks2[] = {x_p.data(), x_q.data()};
  ASSERT_TRUE(factor2.Evaluate(blocks2, r2.data(), nullptr));
  EXPECT_LT(r2.norm(), 1e-12);
  EXPECT_EQ(factor2.type(), "relative_motion");
  EXPECT_EQ(factor2.num_residuals(), 3);
  EXPECT_EQ(factor2.noise().covariance(), Eigen::MatrixXd(rmi2.covariance));

  const ImuRmi rmi3 = MakeImuRmi(rng);
  const ImuRelativeMotion factor3({3, 0}, {3, 1}, {3, 2}, rmi3);
  for (double offset : {0.0, 0.05}) {
    ImuState x;
    x.pose = lie::SE23::Random(rng);
    x.bias = LinearizationBias() + testing::RandomVector<6>(rng, offset);
    const Propagation prop3 = ApplyRmi(3, x, rmi3);
    const lie::SE23::Element t_q = std::get<lie::GroupValue<lie::SE23>>(prop3.values[0]).element;
    Eigen::Matrix<double, 9, 1> r3;
    const double* blocks3[] = {x.pose.data(), x.bias.data(), t_q.data()};
    ASSERT_TRUE(factor3.Evaluate(blocks3, r3.data(), nullptr));
    EXPECT_LT(r3.norm(), 1e-12) << "bias offset " << offset;
    // Away from the prediction the residual is T_q (-) T_hat_q.
    const lie::SE23::Tangent xi = testing::RandomVector<9>(rng, 0.1);
    const lie::SE23::Element moved = lie::SE23::Plus(t_q, xi);
    const double* blocks4[] = {x.pose.data(), x.bias.data(), moved.data()};
    ASSERT_TRUE(factor3.Evaluate(blocks4, r3.data(), nullptr));
    EXPECT_LT((r3 - xi).norm(), 1e-12);
  }
  EXPECT_EQ(factor3.type(), "imu_relative_motion");
  EXPECT_EQ(factor3.num_residuals(), 9);
  EXPECT_EQ(factor3.noise().covariance(), Eigen::MatrixXd(rmi3.covariance.topLeftCorner<9, 9>()));
  ASSERT_EQ(factor3.blocks().size(), 3u);
  EXPECT_EQ(factor3.blocks()[1].kind, lie::GroupKind::kEuclidean);
  EXPECT_EQ(factor3.blocks()[1].dof, 6);
}

TEST(RelativeMotionTest, RejectsBadConstruction) {
  std::mt19937 rng(44);
  const Se2Rmi rmi2 = MakeSe2Rmi(rng);
  EXPECT_THROW(RelativeMotion({1, 0}, {1, 0}, rmi2), std::invalid_argument);
  EXPECT_THROW(RelativeMotion({1, 0}, {1, 1}, Se2Rmi{}), std::invalid_argument);  // Q = 0
  Se2Rmi bad = rmi2;
  bad.delta(0, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(RelativeMotion({1, 0}, {1, 1}, bad), std::invalid_argument);
  const ImuRmi rmi3 = MakeImuRmi(rng);
  EXPECT_THROW(ImuRelativeMotion({1, 0}, {1, 1}, {1, 0}, rmi3), std::invalid_argument);
  EXPECT_THROW(ImuRelativeMotion({1, 0}, {1, 0}, {1, 2}, rmi3), std::invalid_argument);
  ImuRmi bad3 = rmi3;
  bad3.duration = -1.0;
  EXPECT_THROW(ImuRelativeMotion({1, 0}, {1, 1}, {1, 2}, bad3), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::filters
