// Prior over one or several blocks of any group with a joint covariance,
// LinearizedPrior (a marginal kept at its linearization point) and
// BiasRandomWalk: Jacobians, values, whitening through FactorCostFunction,
// and bad input.
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "factors/bias_random_walk.h"
#include "factors/ceres_cost.h"
#include "factors/prior.h"
#include "test/factors/factor_test_util.h"

namespace dclipse::factors {
namespace {

using testing::EvaluateAt;
using testing::RandomCovariance;

template <class F>
void ExpectThrowsWith(F make, const std::string& text) {
  try {
    make();
    ADD_FAILURE() << "no exception; expected one mentioning \"" << text << "\"";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

// Every kind of block: SE2, SE23, a 6-vector bias, SO3, SE3, SO2.
lie::CompositeState MixedState(std::mt19937& rng) {
  lie::CompositeState x;
  x.Add<lie::SE2>({1, 0}, lie::SE2::Random(rng));
  x.Add<lie::SE23>({2, 0}, lie::SE23::Random(rng));
  x.Add<lie::EuclideanX>({2, 1}, lie::EuclideanX::Random(rng, 6));
  x.Add<lie::SO3>({3, 0}, lie::SO3::Random(rng));
  x.Add<lie::SE3>({4, 0}, lie::SE3::Random(rng));
  x.Add<lie::SO2>({5, 0}, lie::SO2::Random(rng));
  return x;
}

// A tangent vector whose rotation parts have angles in [0.3, 2.8] rad, on both sides of
// SO3::Log's switch to its near-pi formula at 2 pi / 3.
Eigen::VectorXd FarTangent(const lie::CompositeState& x, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.3, 2.8);
  Eigen::VectorXd xi(x.Dim());
  for (int i = 0; i < xi.size(); ++i) xi(i) = normal(rng);
  for (const auto& b : x.blocks()) {
    const lie::GroupKind kind = lie::KindOf(b.value);
    if (kind == lie::GroupKind::kSO2 || kind == lie::GroupKind::kSE2) {
      xi(b.offset) = angle(rng) * (normal(rng) < 0 ? -1.0 : 1.0);
    } else if (kind != lie::GroupKind::kEuclidean) {
      xi.segment<3>(b.offset) *= angle(rng) / xi.segment<3>(b.offset).norm();
    }
  }
  return xi;
}

TEST(PriorTest, JacobiansOverEveryGroupKind) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const lie::CompositeState mean = MixedState(rng);
    const lie::CompositeState x = mean.Plus(FarTangent(mean, rng));
    auto prior = std::make_shared<Prior>(mean, RandomCovariance(mean.Dim(), 0.5, rng));
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    testing::ExpectJacobiansCorrect(prior, x);
  }
}

TEST(PriorTest, ThreeSe2BlocksWithJointCovariance) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 20; ++trial) {
    lie::CompositeState mean;
    for (int robot = 1; robot <= 3; ++robot) mean.Add<lie::SE2>({robot, 0}, lie::SE2::Random(rng));
    const Eigen::MatrixXd covariance = RandomCovariance(9, 0.4, rng);
    const lie::CompositeState x = mean.Plus(FarTangent(mean, rng));
    auto prior = std::make_shared<Prior>(mean, covariance);
    EXPECT_EQ(prior->num_residuals(), 9);
    ASSERT_EQ(prior->blocks().size(), 3u);
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    testing::ExpectJacobiansCorrect(prior, x);

    // r = X (-) X_bar blockwise; J = blkdiag(JrInv(r_i)).
    const testing::Evaluation e = EvaluateAt(*prior, x);
    ASSERT_TRUE(e.ok);
    const Eigen::VectorXd expected = x.Minus(mean);
    EXPECT_LT((e.residual - expected).norm(), 1e-12);
    const Eigen::MatrixXd jr_inv = mean.JrInv(expected);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT((e.jacobians[k] - jr_inv.middleCols(3 * k, 3)).norm(), 1e-12);
    }

    // Ceres sees the whitened residual, whose squared norm is the
    // Mahalanobis distance r^T P^-1 r.
    const FactorCostFunction cost(prior);
    const std::vector<const double*> parameters = testing::Parameters(x);
    Eigen::VectorXd whitened(9);
    ASSERT_TRUE(cost.Evaluate(parameters.data(), whitened.data(), nullptr));
    EXPECT_NEAR(whitened.squaredNorm(), expected.dot(covariance.llt().solve(expected)),
                1e-9 * whitened.squaredNorm());
  }
}

TEST(PriorTest, HandComputedValues) {
  // SE2: X = X_bar Exp([0.3, 0, 0]) -> r = [0.3, 0, 0]; Euclidean: x - x_bar.
  lie::CompositeState mean;
  const lie::SE2::Element pose = lie::SE2::Make(1.0, Eigen::Vector2d(2.0, -1.0));
  mean.Add<lie::SE2>({1, 0}, pose);
  mean.Add<lie::EuclideanX>({1, 1}, Eigen::Vector3d(1.0, 2.0, 3.0));
  const Prior prior(mean, Eigen::MatrixXd::Identity(6, 6));
  EXPECT_EQ(prior.type(), "prior");
  lie::CompositeState x;
  x.Add<lie::SE2>({1, 0}, pose * lie::SE2::Make(0.3, Eigen::Vector2d::Zero()));
  x.Add<lie::EuclideanX>({1, 1}, Eigen::Vector3d(1.5, 2.0, 2.0));
  const testing::Evaluation e = EvaluateAt(prior, x);
  ASSERT_TRUE(e.ok);
  Eigen::VectorXd expected(6);
  expected << 0.3, 0.0, 0.0, 0.5, 0.0, -1.0;
  EXPECT_LT((e.residual - expected).norm(), 1e-14);
  // At the mean the residual is zero and the Jacobian the identity.
  const testing::Evaluation at_mean = EvaluateAt(prior, mean);
  EXPECT_LT(at_mean.residual.norm(), 1e-14);
  EXPECT_LT((at_mean.jacobians[0].topRows(3) - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_TRUE(at_mean.jacobians[0].bottomRows(3).isZero(0.0));
  EXPECT_TRUE(at_mean.jacobians[1].topRows(3).isZero(0.0));
  EXPECT_EQ(at_mean.jacobians[1].bottomRows(3), Eigen::Matrix3d::Identity());

  const Prior single =
      Prior::OnBlock<lie::SE3>({7, 0}, lie::SE3::Identity(), 0.1 * Eigen::MatrixXd::Identity(6, 6));
  EXPECT_EQ(single.blocks().size(), 1u);
  EXPECT_EQ(single.blocks()[0].kind, lie::GroupKind::kSE3);
  EXPECT_EQ(single.blocks()[0].ambient_size, 16);
}

TEST(PriorTest, BadInputThrows) {
  lie::CompositeState mean;
  mean.Add<lie::SE2>({1, 0}, lie::SE2::Identity());
  mean.Add<lie::SE2>({2, 0}, lie::SE2::Identity());
  Eigen::MatrixXd indefinite = Eigen::MatrixXd::Identity(6, 6);
  indefinite(5, 5) = -1e-3;
  ExpectThrowsWith([&] { Prior(mean, indefinite); }, "prior: covariance");
  ExpectThrowsWith([&] { Prior(mean, Eigen::MatrixXd::Identity(3, 3)); }, "must be 6x6");
  ExpectThrowsWith([&] { Prior(lie::CompositeState(), Eigen::MatrixXd::Identity(1, 1)); },
                   "prior: mean has no blocks");
  lie::CompositeState bad = mean;
  lie::SE2::Element nan_pose = lie::SE2::Identity();
  nan_pose(0, 2) = std::nan("");
  bad.Set<lie::SE2>({2, 0}, nan_pose);
  ExpectThrowsWith([&] { Prior(bad, Eigen::MatrixXd::Identity(6, 6)); },
                   "prior: mean block (robot 2, part 0)");
}

// r = r_0 + A (X (-) X_bar), fewer rows than the tangent (a singular
// information), over every kind of block: the residual everywhere, its
// derivative at the linearization point, the first-estimate Jacobian A
// away from it.
TEST(LinearizedPriorTest, ResidualAndFirstEstimateJacobians) {
  std::mt19937 rng(15);
  for (int trial = 0; trial < 20; ++trial) {
    const lie::CompositeState point = MixedState(rng);
    const lie::CompositeState x = point.Plus(FarTangent(point, rng));
    const int rows = point.Dim() - 1 - trial % 4;
    const Eigen::MatrixXd a = Eigen::MatrixXd::Random(rows, point.Dim());
    const Eigen::VectorXd r0 = Eigen::VectorXd::Random(rows);
    auto prior = std::make_shared<LinearizedPrior>(point, a, r0);
    EXPECT_EQ(prior->type(), "linearized_prior");
    EXPECT_EQ(prior->num_residuals(), rows);
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    testing::ExpectJacobiansCorrect(prior, point);
    const testing::Evaluation e = EvaluateAt(*prior, x);
    ASSERT_TRUE(e.ok);
    EXPECT_LT((e.residual - (r0 + a * x.Minus(point))).norm(), 1e-12);
    const testing::Evaluation at_point = EvaluateAt(*prior, point);
    EXPECT_LT((at_point.residual - r0).norm(), 1e-14);
    for (size_t i = 0; i < point.blocks().size(); ++i) {
      const lie::CompositeState::Block& block = point.blocks()[i];
      EXPECT_EQ(e.jacobians[i], a.middleCols(block.offset, block.dim));
    }
  }
}

TEST(LinearizedPriorTest, BadInputThrows) {
  lie::CompositeState point;
  point.Add<lie::SE2>({1, 0}, lie::SE2::Identity());
  ExpectThrowsWith(
      [&] { LinearizedPrior(point, Eigen::MatrixXd::Ones(2, 2), Eigen::Vector2d(1, 2)); },
      "linearized_prior: A is 2x2, expected 2x3");
  Eigen::MatrixXd a = Eigen::MatrixXd::Ones(2, 3);
  a(1, 2) = std::numeric_limits<double>::infinity();
  ExpectThrowsWith([&] { LinearizedPrior(point, a, Eigen::Vector2d(1, 2)); },
                   "linearized_prior: A");
  ExpectThrowsWith(
      [&] { LinearizedPrior(lie::CompositeState(), Eigen::MatrixXd(1, 0), Eigen::VectorXd(1)); },
      "prior: mean has no blocks");
}

TEST(BiasRandomWalkTest, JacobiansAndValues) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 6;
    lie::CompositeState state;
    state.Add<lie::EuclideanX>({1, 1}, lie::EuclideanX::Random(rng, n));
    state.Add<lie::EuclideanX>({1, 2}, lie::EuclideanX::Random(rng, n));
    auto walk = std::make_shared<BiasRandomWalk>(lie::BlockKey{1, 1}, lie::BlockKey{1, 2},
                                                 RandomCovariance(n, 0.1, rng));
    EXPECT_EQ(walk->bias_dim(), n);
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    testing::ExpectJacobiansCorrect(walk, state);
    const testing::Evaluation e = EvaluateAt(*walk, state);
    EXPECT_LT(
        (e.residual - (state.Get<lie::EuclideanX>({1, 2}) - state.Get<lie::EuclideanX>({1, 1})))
            .norm(),
        1e-15);
  }
  lie::CompositeState s;
  s.Add<lie::EuclideanX>({1, 1}, Eigen::Vector3d(1.0, 2.0, 3.0));
  s.Add<lie::EuclideanX>({1, 2}, Eigen::Vector3d(1.5, 2.0, 2.0));
  const double dt = 0.005;
  const BiasRandomWalk walk =
      BiasRandomWalk::FromContinuous({1, 1}, {1, 2}, 4e-6 * Eigen::MatrixXd::Identity(3, 3), dt);
  EXPECT_EQ(walk.type(), "bias_random_walk");
  EXPECT_NEAR(walk.noise().covariance()(1, 1), 2e-8, 1e-20);
  const testing::Evaluation e = EvaluateAt(walk, s);
  EXPECT_LT((e.residual - Eigen::Vector3d(0.5, 0.0, -1.0)).norm(), 1e-15);
  EXPECT_EQ(e.jacobians[0], -Eigen::MatrixXd::Identity(3, 3));
  EXPECT_EQ(e.jacobians[1], Eigen::MatrixXd::Identity(3, 3));
}

TEST(BiasRandomWalkTest, BadInputThrows) {
  Eigen::MatrixXd asymmetric = Eigen::MatrixXd::Identity(3, 3);
  asymmetric(0, 2) = 0.3;
  Eigen::MatrixXd nan_cov = Eigen::MatrixXd::Identity(2, 2);
  nan_cov(1, 1) = std::nan("");
  ExpectThrowsWith([&] { BiasRandomWalk({1, 1}, {1, 2}, asymmetric); }, "not symmetric");
  ExpectThrowsWith(
      [&] {
        BiasRandomWalk({1, 1}, {1, 2}, -Eigen::MatrixXd::Identity(2, 2));
      },
      "bias_random_walk: covariance is not positive definite");
  ExpectThrowsWith([&] { BiasRandomWalk({1, 1}, {1, 2}, nan_cov); }, "non-finite");
  ExpectThrowsWith(
      [&] {
        BiasRandomWalk({1, 1}, {1, 2}, Eigen::MatrixXd(0, 0));
      },
      "square and non-empty");
  ExpectThrowsWith(
      [&] {
        BiasRandomWalk({1, 1}, {1, 2}, Eigen::MatrixXd::Identity(2, 3));
      },
      "square and non-empty");
  ExpectThrowsWith(
      [&] {
        BiasRandomWalk({1, 1}, {1, 1}, Eigen::MatrixXd::Identity(2, 2));
      },
      "two different blocks");
  ExpectThrowsWith(
      [&] {
        BiasRandomWalk::FromContinuous({1, 1}, {1, 2}, Eigen::MatrixXd::Identity(2, 2), 0.0);
      },
      "dt must be finite and positive");
  ExpectThrowsWith(
      [&] {
        BiasRandomWalk::FromContinuous({1, 1}, {1, 2}, Eigen::MatrixXd::Identity(2, 2),
                                       std::numeric_limits<double>::quiet_NaN());
      },
      "dt must be finite and positive");
}

}  // namespace
}  // namespace dclipse::factors
