// PoseTraits: which blocks of an element are the rotation, the position and
// (SE23) the velocity, and the point Jacobians against central differences
// of X Exp(xi).
#include <random>

#include <gtest/gtest.h>

#include "factors/pose.h"
#include "test/factors/factor_test_util.h"

namespace dclipse::factors {
namespace {

template <class G>
class PoseTraitsTest : public ::testing::Test {};

TYPED_TEST_SUITE(PoseTraitsTest, testing::PoseGroups, testing::GroupNames);

TYPED_TEST(PoseTraitsTest, BodyPointJacobiansMatchCentralDifferences) {
  using G = TypeParam;
  using Traits = PoseTraits<G>;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 25; ++trial) {
    const typename G::Element x = testing::RandomPose<G>(3.0, rng);
    const typename Traits::Vector l = testing::RandomVector<Traits::kSpaceDim>(0.3, rng);
    auto numeric = [&](auto f) {
      return lie::testing::CentralDifference(
          [&](const Eigen::VectorXd& xi) -> Eigen::VectorXd {
            return f(G::Plus(x, typename G::Tangent(xi)));
          },
          Eigen::VectorXd::Zero(G::kDof), 1e-6);
    };
    const Eigen::MatrixXd position = numeric([](const auto& y) { return Traits::Position(y); });
    const Eigen::MatrixXd lever =
        numeric([&](const auto& y) { return typename Traits::Vector(Traits::Rotation(y) * l); });
    const Eigen::MatrixXd point = numeric([&](const auto& y) { return Traits::BodyPoint(y, l); });
    EXPECT_LT((Traits::PositionJacobian(x) - position).norm(), 1e-8);
    EXPECT_LT((Traits::RotatedLeverArmJacobian(x, l) - lever).norm(), 1e-8);
    EXPECT_LT((Traits::BodyPointJacobian(x, l) - point).norm(), 1e-8);
  }
}

TEST(PoseTraitsTest, Se2PartsAndDimensions) {
  using Traits = PoseTraits<lie::SE2>;
  static_assert(Traits::kSpaceDim == 2 && Traits::kPositionOffset == 1);
  const lie::SE2::Element x = lie::SE2::Make(M_PI / 2, Eigen::Vector2d(1.0, 2.0));
  EXPECT_TRUE(Traits::Position(x).isApprox(Eigen::Vector2d(1.0, 2.0)));
  // A 90 degree turn maps the body x axis to the world y axis.
  EXPECT_LT((Traits::BodyPoint(x, Eigen::Vector2d(0.5, 0.0)) - Eigen::Vector2d(1.0, 2.5)).norm(),
            1e-15);
}

TEST(PoseTraitsTest, Se23PositionIsTheLastColumnAndVelocityTheFirst) {
  using Traits = PoseTraits<lie::SE23>;
  static_assert(Traits::kSpaceDim == 3 && Traits::kPositionOffset == 6);
  lie::SE23::Element x = lie::SE23::Identity();
  x.topLeftCorner<3, 3>() = lie::SO3::Exp(Eigen::Vector3d(0.0, 0.0, M_PI / 2));
  x.col(3).head<3>() = Eigen::Vector3d(10.0, 20.0, 30.0);
  x.col(4).head<3>() = Eigen::Vector3d(1.0, 2.0, 3.0);
  EXPECT_EQ(Traits::Position(x), Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_EQ(Traits::Velocity(x), Eigen::Vector3d(10.0, 20.0, 30.0));
  EXPECT_LT((Traits::BodyPoint(x, Eigen::Vector3d(1.0, 0.0, 0.0)) - Eigen::Vector3d(1.0, 3.0, 3.0))
                .norm(),
            1e-15);
  // The position Jacobian is C in the last three columns only.
  const auto j = Traits::PositionJacobian(x);
  EXPECT_TRUE(j.leftCols<6>().isZero(0.0));
  EXPECT_TRUE(j.rightCols<3>().isApprox(Traits::Rotation(x)));
}

}  // namespace
}  // namespace dclipse::factors
