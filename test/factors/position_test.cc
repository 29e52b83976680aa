// GlobalPosition and Altitude (with a constant bias and with a bias block):
// Jacobians at random states with rotations far from the identity and
// nonzero lever arms, hand-computed values and bad input.
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "factors/altitude.h"
#include "factors/global_position.h"
#include "test/factors/factor_test_util.h"

namespace dclipse::factors {
namespace {

using testing::EvaluateAt;
using testing::RandomCovariance;
using testing::RandomPose;
using testing::RandomVector;

// Expects make() to throw std::invalid_argument whose message contains `text`.
template <class F>
void ExpectThrowsWith(F make, const std::string& text) {
  try {
    make();
    ADD_FAILURE() << "no exception; expected one mentioning \"" << text << "\"";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

template <class G>
class GlobalPositionTest : public ::testing::Test {};
TYPED_TEST_SUITE(GlobalPositionTest, testing::PoseGroups, testing::GroupNames);

TYPED_TEST(GlobalPositionTest, Jacobians) {
  using G = TypeParam;
  constexpr int kD = PoseTraits<G>::kSpaceDim;
  std::mt19937 rng(3);
  for (int trial = 0; trial < 25; ++trial) {
    lie::CompositeState state;
    state.Add<G>({4, 0}, RandomPose<G>(5.0, rng));
    // Every fifth factor has no lever arm (rotation columns exactly zero).
    const auto l =
        trial % 5 == 0 ? Eigen::Matrix<double, kD, 1>::Zero().eval() : RandomVector<kD>(0.5, rng);
    auto factor = std::make_shared<GlobalPosition<G>>(
        lie::BlockKey{4, 0}, RandomVector<kD>(5.0, rng), RandomCovariance(kD, 0.3, rng), l);
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    testing::ExpectJacobiansCorrect(factor, state);
  }
}

TYPED_TEST(GlobalPositionTest, BadInputThrows) {
  using G = TypeParam;
  constexpr int kD = PoseTraits<G>::kSpaceDim;
  using Vector = Eigen::Matrix<double, kD, 1>;
  const Vector zero = Vector::Zero();
  Vector bad = zero;
  bad(0) = std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(kD, kD);
  Eigen::MatrixXd indefinite = cov;
  indefinite(0, 1) = indefinite(1, 0) = 2.0;
  Eigen::MatrixXd asymmetric = cov;
  asymmetric(0, 1) = 0.5;
  ExpectThrowsWith([&] { GlobalPosition<G>({1, 0}, bad, cov); }, "global_position: measurement");
  ExpectThrowsWith(
      [&] {
        GlobalPosition<G>({1, 0}, zero, cov, bad);
      },
      "global_position: lever_arm");
  ExpectThrowsWith([&] { GlobalPosition<G>({1, 0}, zero, indefinite); }, "positive definite");
  ExpectThrowsWith([&] { GlobalPosition<G>({1, 0}, zero, asymmetric); }, "not symmetric");
  ExpectThrowsWith(
      [&] {
        GlobalPosition<G>({1, 0}, zero, Eigen::MatrixXd::Identity(4, 4));
      },
      "global_position: covariance must be");
}

TEST(GlobalPositionValues, LeverArmRotatedByNinetyDegrees) {
  // Facing +y at (1, 2): the antenna at body (0.5, 0) is at world (1, 2.5).
  lie::CompositeState s2;
  s2.Add<lie::SE2>({1, 0}, lie::SE2::Make(M_PI / 2, Eigen::Vector2d(1.0, 2.0)));
  const GlobalPosition<lie::SE2> gps2({1, 0}, Eigen::Vector2d(0.0, 0.0),
                                      Eigen::Matrix2d::Identity(), Eigen::Vector2d(0.5, 0.0));
  EXPECT_LT((EvaluateAt(gps2, s2).residual - Eigen::Vector2d(1.0, 2.5)).norm(), 1e-15);
  EXPECT_EQ(gps2.type(), "global_position");
  EXPECT_EQ(gps2.measurement(), Eigen::Vector2d::Zero());

  // SE23 rolled by 90 degrees about x: body y maps to world z; velocity ignored.
  lie::SE23::Element x = lie::SE23::Identity();
  x.topLeftCorner<3, 3>() = lie::SO3::Exp(Eigen::Vector3d(M_PI / 2, 0.0, 0.0));
  x.col(3).head<3>() = Eigen::Vector3d(9.0, 9.0, 9.0);
  x.col(4).head<3>() = Eigen::Vector3d(1.0, 2.0, 3.0);
  lie::CompositeState s23;
  s23.Add<lie::SE23>({1, 0}, x);
  const GlobalPosition<lie::SE23> gps23({1, 0}, Eigen::Vector3d(1.0, 2.0, 3.5),
                                        Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0.5, 0));
  EXPECT_LT(EvaluateAt(gps23, s23).residual.norm(), 1e-15);
}

template <class G>
class AltitudeTest : public ::testing::Test {};
using SpatialGroups = ::testing::Types<lie::SE3, lie::SE23>;
TYPED_TEST_SUITE(AltitudeTest, SpatialGroups, testing::GroupNames);

TYPED_TEST(AltitudeTest, Jacobians) {
  using G = TypeParam;
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 25; ++trial) {
    lie::CompositeState state;
    state.Add<G>({2, 0}, RandomPose<G>(3.0, rng));
    auto fixed = std::make_shared<Altitude<G>>(lie::BlockKey{2, 0}, normal(rng), 0.04, normal(rng));
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    testing::ExpectJacobiansCorrect(fixed, state);

    state.Add<lie::EuclideanX>({2, 1}, lie::EuclideanX::Random(rng, 1));
    auto estimated = std::make_shared<AltitudeWithBias<G>>(lie::BlockKey{2, 0}, lie::BlockKey{2, 1},
                                                           normal(rng), 0.04);
    testing::ExpectJacobiansCorrect(estimated, state);
  }
}

TYPED_TEST(AltitudeTest, ValuesReadThePositionNotTheVelocity) {
  using G = TypeParam;
  typename G::Element x = G::Identity();
  x.template topLeftCorner<3, 3>() = lie::SO3::Exp(Eigen::Vector3d(0.4, -1.1, 2.0));
  x(2, G::kMatrixSize - 1) = 2.0;
  if constexpr (G::kMatrixSize == 5) x(2, 3) = 50.0;  // SE23 velocity
  lie::CompositeState state;
  state.Add<G>({1, 0}, x);
  // y = z + b: z = 2, b = 0.1, y = 2.0 -> r = 0.1.
  const Altitude<G> altitude({1, 0}, 2.0, 0.01, 0.1);
  EXPECT_NEAR(EvaluateAt(altitude, state).residual(0), 0.1, 1e-15);
  EXPECT_EQ(altitude.type(), "altitude");
  EXPECT_EQ(altitude.measurement()(0), 2.0);

  state.Add<lie::EuclideanX>({1, 1}, Eigen::VectorXd::Constant(1, -0.25));
  const AltitudeWithBias<G> with_bias({1, 0}, {1, 1}, 1.5, 0.01);
  EXPECT_NEAR(EvaluateAt(with_bias, state).residual(0), 0.25, 1e-15);
  EXPECT_EQ(with_bias.type(), "altitude");
  ASSERT_EQ(with_bias.blocks().size(), 2u);
  EXPECT_EQ(with_bias.blocks()[1].kind, lie::GroupKind::kEuclidean);
  EXPECT_EQ(with_bias.blocks()[1].dof, 1);
}

TYPED_TEST(AltitudeTest, BadInputThrows) {
  using G = TypeParam;
  const double nan = std::nan("");
  ExpectThrowsWith([&] { Altitude<G>({1, 0}, nan, 0.01); }, "altitude: measurement");
  ExpectThrowsWith([&] { Altitude<G>({1, 0}, 1.0, 0.01, nan); }, "altitude: bias");
  ExpectThrowsWith([&] { Altitude<G>({1, 0}, 1.0, -0.01); }, "altitude: variance");
  ExpectThrowsWith([&] { Altitude<G>({1, 0}, 1.0, 0.0); }, "positive definite");
  ExpectThrowsWith(
      [&] {
        AltitudeWithBias<G>({1, 0}, {1, 1}, nan, 0.01);
      },
      "altitude: measurement");
  ExpectThrowsWith([&] { AltitudeWithBias<G>({1, 0}, {1, 0}, 1.0, 0.01); }, "two different blocks");
}

}  // namespace
}  // namespace dclipse::factors
