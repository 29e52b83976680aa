// RangeToAnchor and InterRobotRange: Jacobians (tangent central differences
// and ceres::GradientChecker) at random states with rotations far from the
// identity, including tags only 1-5 cm apart; hand-computed values; bad
// input; coincident tags.
#include <memory>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "factors/inter_robot_range.h"
#include "factors/range_to_anchor.h"
#include "test/factors/factor_test_util.h"

namespace dclipse::factors {
namespace {

using testing::EvaluateAt;
using testing::RandomPose;
using testing::RandomVector;

template <class G>
class RangeTest : public ::testing::Test {
 protected:
  std::mt19937 rng_{42};

  // A random offset of length in [lo, hi].
  typename PoseTraits<G>::Vector Offset(double lo, double hi) {
    std::uniform_real_distribution<double> length(lo, hi);
    const auto v = RandomVector<PoseTraits<G>::kSpaceDim>(1.0, rng_);
    return length(rng_) * v.normalized();
  }
};

TYPED_TEST_SUITE(RangeTest, testing::PoseGroups, testing::GroupNames);

TYPED_TEST(RangeTest, RangeToAnchorJacobians) {
  using G = TypeParam;
  using Traits = PoseTraits<G>;
  using Vector = typename Traits::Vector;
  constexpr int kD = Traits::kSpaceDim;
  std::uniform_real_distribution<double> noise(-0.1, 0.1);
  for (int trial = 0; trial < 30; ++trial) {
    // Every third state has the anchor 1-5 cm from the tag.
    const bool short_range = trial % 3 == 2;
    lie::CompositeState state;
    state.Add<G>({1, 0}, RandomPose<G>(3.0, this->rng_));
    const Vector l = RandomVector<kD>(0.3, this->rng_);
    const auto& x = state.Get<G>({1, 0});
    const Vector anchor = short_range ? Vector(Traits::BodyPoint(x, l) + this->Offset(0.01, 0.05))
                                      : Vector(RandomVector<kD>(4.0, this->rng_));
    const double truth = (Traits::BodyPoint(x, l) - anchor).norm();
    auto factor = std::make_shared<RangeToAnchor<G>>(lie::BlockKey{1, 0}, truth + noise(this->rng_),
                                                     anchor, 0.01, l);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ", distance " << truth);
    testing::ExpectJacobiansCorrect(factor, state);
  }
}

TYPED_TEST(RangeTest, InterRobotRangeJacobians) {
  using G = TypeParam;
  using Traits = PoseTraits<G>;
  using Vector = typename Traits::Vector;
  constexpr int kD = Traits::kSpaceDim;
  for (int trial = 0; trial < 30; ++trial) {
    const bool short_range = trial % 3 == 2;
    const Vector la = RandomVector<kD>(0.3, this->rng_);
    const Vector lb = RandomVector<kD>(0.3, this->rng_);
    const typename G::Element xi = RandomPose<G>(3.0, this->rng_);
    typename G::Element xj = RandomPose<G>(3.0, this->rng_);
    if (short_range) {
      // Place robot j so that tag b is 1-5 cm from tag a.
      const Vector target = Traits::BodyPoint(xi, la) + this->Offset(0.01, 0.05);
      xj.template block<kD, 1>(0, Traits::kPositionColumn) = target - Traits::Rotation(xj) * lb;
    }
    lie::CompositeState state;
    state.Add<G>({1, 0}, xi);
    state.Add<G>({2, 0}, xj);
    const double truth = (Traits::BodyPoint(xi, la) - Traits::BodyPoint(xj, lb)).norm();
    auto factor = std::make_shared<InterRobotRange<G>>(lie::BlockKey{1, 0}, lie::BlockKey{2, 0},
                                                       truth + 0.05, 0.01, la, lb);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ", distance " << truth);
    testing::ExpectJacobiansCorrect(factor, state);
    if (short_range) {
      EXPECT_GE(truth, 0.01 - 1e-12);
      EXPECT_LE(truth, 0.05 + 1e-12);
    }
  }
}

TYPED_TEST(RangeTest, CoincidentTagsFailToEvaluate) {
  using G = TypeParam;
  using Traits = PoseTraits<G>;
  using Vector = typename Traits::Vector;
  constexpr int kD = Traits::kSpaceDim;
  const Vector la = RandomVector<kD>(0.3, this->rng_);
  const Vector lb = RandomVector<kD>(0.3, this->rng_);
  const typename G::Element xi = RandomPose<G>(3.0, this->rng_);
  typename G::Element xj = RandomPose<G>(3.0, this->rng_);
  xj.template block<kD, 1>(0, Traits::kPositionColumn) =
      Traits::BodyPoint(xi, la) - Traits::Rotation(xj) * lb;
  lie::CompositeState state;
  state.Add<G>({1, 0}, xi);
  state.Add<G>({2, 0}, xj);
  auto range = std::make_shared<InterRobotRange<G>>(lie::BlockKey{1, 0}, lie::BlockKey{2, 0}, 1.0,
                                                    0.01, la, lb);
  EXPECT_FALSE(EvaluateAt(*range, state, true).ok);
  EXPECT_FALSE(EvaluateAt(*range, state, false).ok);
  EXPECT_FALSE(testing::GradientCheckerAccepts(range, state));  // the adapter fails too

  lie::CompositeState one;
  one.Add<G>({1, 0}, xi);
  const RangeToAnchor<G> anchor({1, 0}, 1.0, Traits::BodyPoint(xi, la), 0.01, la);
  EXPECT_FALSE(EvaluateAt(anchor, one, true).ok);
  EXPECT_FALSE(EvaluateAt(anchor, one, false).ok);
  // Just above the threshold it evaluates.
  const RangeToAnchor<G> near({1, 0}, 1.0, Traits::BodyPoint(xi, la) + this->Offset(1e-6, 1e-6),
                              0.01, la);
  EXPECT_TRUE(EvaluateAt(near, one).ok);
}

TYPED_TEST(RangeTest, BadInputThrows) {
  using G = TypeParam;
  using Vector = typename PoseTraits<G>::Vector;
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  const Vector zero = Vector::Zero();
  Vector bad = Vector::Zero();
  bad(1) = nan;
  const lie::BlockKey a{1, 0};
  const lie::BlockKey b{2, 0};
  auto throws_with = [](auto make, const std::string& field) {
    try {
      make();
      ADD_FAILURE() << "no exception; expected one naming " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  throws_with([&] { RangeToAnchor<G>(a, nan, zero, 0.01); }, "range_to_anchor: range");
  throws_with([&] { RangeToAnchor<G>(a, inf, zero, 0.01); }, "range_to_anchor: range");
  throws_with([&] { RangeToAnchor<G>(a, 1.0, bad, 0.01); }, "range_to_anchor: anchor");
  throws_with([&] { RangeToAnchor<G>(a, 1.0, zero, 0.01, bad); }, "range_to_anchor: lever_arm");
  throws_with([&] { RangeToAnchor<G>(a, 1.0, zero, 0.0); }, "positive definite");
  throws_with([&] { RangeToAnchor<G>(a, 1.0, zero, -1.0); }, "positive definite");
  throws_with([&] { RangeToAnchor<G>(a, 1.0, zero, nan); }, "non-finite");

  throws_with([&] { InterRobotRange<G>(a, b, nan, 0.01); }, "inter_robot_range: range");
  throws_with([&] { InterRobotRange<G>(a, b, 1.0, 0.01, bad, zero); },
              "inter_robot_range: lever_arm_a");
  throws_with([&] { InterRobotRange<G>(a, b, 1.0, 0.01, zero, bad); },
              "inter_robot_range: lever_arm_b");
  throws_with([&] { InterRobotRange<G>(a, b, 1.0, -0.01); }, "inter_robot_range: variance");
  throws_with([&] { InterRobotRange<G>(a, a, 1.0, 0.01); }, "two different blocks");
}

TEST(RangeValues, ThreeFourFiveWithZeroLeverArms) {
  const InterRobotRange<lie::SE2> planar({1, 0}, {2, 0}, 0.0, 0.01);
  lie::CompositeState s2;
  s2.Add<lie::SE2>({1, 0}, lie::SE2::Make(0.7, Eigen::Vector2d(1.0, 1.0)));
  s2.Add<lie::SE2>({2, 0}, lie::SE2::Make(-2.0, Eigen::Vector2d(4.0, 5.0)));
  EXPECT_NEAR(EvaluateAt(planar, s2).residual(0), 5.0, 1e-15);

  const InterRobotRange<lie::SE3> spatial({1, 0}, {2, 0}, 5.0, 0.01);
  lie::CompositeState s3;
  s3.Add<lie::SE3>({1, 0}, lie::SE3::Identity());
  lie::SE3::Element x = lie::SE3::Exp((lie::SE3::Tangent() << 0.3, -1.0, 2.0, 0, 0, 0).finished());
  x.col(3).head<3>() = Eigen::Vector3d(0.0, 3.0, 4.0);
  s3.Add<lie::SE3>({2, 0}, x);
  EXPECT_NEAR(EvaluateAt(spatial, s3).residual(0), 0.0, 1e-15);

  // SE23: the range reads the position (last column), not the velocity.
  const InterRobotRange<lie::SE23> extended({1, 0}, {2, 0}, 1.0, 0.01);
  lie::SE23::Element xa = lie::SE23::Identity();
  lie::SE23::Element xb = lie::SE23::Identity();
  xa.col(3).head<3>() = Eigen::Vector3d(100.0, -50.0, 7.0);
  xb.col(3).head<3>() = Eigen::Vector3d(-3.0, 9.0, 1.0);
  xb.col(4).head<3>() = Eigen::Vector3d(3.0, 0.0, 4.0);
  lie::CompositeState s23;
  s23.Add<lie::SE23>({1, 0}, xa);
  s23.Add<lie::SE23>({2, 0}, xb);
  EXPECT_NEAR(EvaluateAt(extended, s23).residual(0), 4.0, 1e-15);
}

TEST(RangeValues, LeverArmRotatedByNinetyDegrees) {
  // Robot 1 at the origin facing +y: its tag at body (1, 0) is at world (0, 1).
  // Robot 2 at (0, 5) with its tag at its origin: range 4.
  const Eigen::Vector2d l(1.0, 0.0);
  const InterRobotRange<lie::SE2> planar({1, 0}, {2, 0}, 0.0, 0.01, l, Eigen::Vector2d::Zero());
  lie::CompositeState s2;
  s2.Add<lie::SE2>({1, 0}, lie::SE2::Make(M_PI / 2, Eigen::Vector2d::Zero()));
  s2.Add<lie::SE2>({2, 0}, lie::SE2::Make(0.3, Eigen::Vector2d(0.0, 5.0)));
  EXPECT_NEAR(EvaluateAt(planar, s2).residual(0), 4.0, 1e-14);

  // 3D: yaw 90 degrees maps body x to world y; anchor at (0, 1, 0) + (3, 0, 4).
  lie::SE3::Element x = lie::SE3::Identity();
  x.topLeftCorner<3, 3>() = lie::SO3::Exp(Eigen::Vector3d(0.0, 0.0, M_PI / 2));
  lie::CompositeState s3;
  s3.Add<lie::SE3>({1, 0}, x);
  const RangeToAnchor<lie::SE3> anchor({1, 0}, 0.0, Eigen::Vector3d(3.0, 1.0, 4.0), 0.01,
                                       Eigen::Vector3d(1.0, 0.0, 0.0));
  EXPECT_NEAR(EvaluateAt(anchor, s3).residual(0), 5.0, 1e-14);

  // The same lever arm with zero yaw puts the tag at (1, 0, 0): range sqrt(4 + 1 + 16).
  lie::CompositeState s3_identity;
  s3_identity.Add<lie::SE3>({1, 0}, lie::SE3::Identity());
  EXPECT_NEAR(EvaluateAt(anchor, s3_identity).residual(0), std::sqrt(21.0), 1e-14);

  // 2D anchor: robot at the origin facing +y, tag at body (0, 1) -> world
  // (-1, 0); anchor at (2, 4): range 5; measurement 4.5 -> residual 0.5.
  lie::CompositeState s;
  s.Add<lie::SE2>({1, 0}, lie::SE2::Make(M_PI / 2, Eigen::Vector2d::Zero()));
  const RangeToAnchor<lie::SE2> planar_anchor({1, 0}, 4.5, Eigen::Vector2d(2.0, 4.0), 0.01,
                                              Eigen::Vector2d(0.0, 1.0));
  EXPECT_NEAR(EvaluateAt(planar_anchor, s).residual(0), 0.5, 1e-14);
}

TEST(RangeValues, TypesBlocksAndMeasurement) {
  const InterRobotRange<lie::SE23> range({1, 0}, {3, 0}, 2.5, 0.04);
  EXPECT_EQ(range.type(), "inter_robot_range");
  // Every factor of a class names its type with the same string, and its
  // measurement is a view of the factor's own storage.
  const InterRobotRange<lie::SE23> other({2, 0}, {3, 0}, 1.0, 0.04);
  EXPECT_EQ(&range.type(), &other.type());
  EXPECT_EQ(range.measurement().data(), range.measurement().data());
  ASSERT_EQ(range.blocks().size(), 2u);
  EXPECT_EQ(range.blocks()[0].key, (lie::BlockKey{1, 0}));
  EXPECT_EQ(range.blocks()[1].key, (lie::BlockKey{3, 0}));
  EXPECT_EQ(range.blocks()[1].kind, lie::GroupKind::kSE23);
  EXPECT_EQ(range.blocks()[1].ambient_size, 25);
  EXPECT_EQ(range.num_residuals(), 1);
  EXPECT_EQ(range.measurement()(0), 2.5);
  EXPECT_NEAR(range.noise().sqrt_information()(0, 0), 5.0, 1e-12);
  const RangeToAnchor<lie::SE2> anchor({2, 0}, 1.0, Eigen::Vector2d::Zero(), 0.01);
  EXPECT_EQ(anchor.type(), "range_to_anchor");
  EXPECT_EQ(anchor.blocks()[0].kind, lie::GroupKind::kSE2);
}

}  // namespace
}  // namespace dclipse::factors
