// Reconditioning: the exact Gaussian conditional for Euclidean blocks, a
// Monte Carlo check of the reconditioned covariance on SE2 (with and without
// the group Jacobians J_S, J_U), layout independence, the identity case, and
// bad input.
#include "consensus/recondition.h"

#include <cmath>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "lie/composite.h"

namespace dclipse::consensus {
namespace {

using lie::BlockKey;
using lie::CompositeState;
using lie::EuclideanX;
using lie::SE2;
using ::testing::HasSubstr;

Eigen::MatrixXd RandomGaussianMatrix(int rows, int cols, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, sigma);
  Eigen::MatrixXd a(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) a(i, j) = normal(rng);
  }
  return a;
}

Eigen::VectorXd RandomGaussianVector(int n, double sigma, std::mt19937_64& rng) {
  return RandomGaussianMatrix(n, 1, sigma, rng);
}

// A random SPD matrix sigma^2 Q diag(lambda) Q^T, lambda in [0.3, 3].
Eigen::MatrixXd RandomSpd(int n, double sigma, std::mt19937_64& rng) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(RandomGaussianMatrix(n, n, 1.0, rng));
  const Eigen::MatrixXd q = qr.householderQ();
  std::uniform_real_distribution<double> eigenvalue(0.3, 3.0);
  Eigen::VectorXd lambda(n);
  for (int i = 0; i < n; ++i) lambda(i) = sigma * sigma * eigenvalue(rng);
  const Eigen::MatrixXd p = q * lambda.asDiagonal() * q.transpose();
  return 0.5 * (p + p.transpose());
}

// A joint covariance over [S; U] in which U depends strongly on S:
// U = A S + noise, A = I + small, so that M = A and M dx is as large as dx.
Eigen::MatrixXd CorrelatedJointCovariance(int dim_s, int dim_u, double sigma,
                                          std::mt19937_64& rng) {
  const Eigen::MatrixXd p_ss = RandomSpd(dim_s, sigma, rng);
  Eigen::MatrixXd a = RandomGaussianMatrix(dim_u, dim_s, 0.3, rng);
  a.leftCols(std::min(dim_s, dim_u)) += Eigen::MatrixXd::Identity(dim_u, std::min(dim_s, dim_u));
  Eigen::MatrixXd p(dim_s + dim_u, dim_s + dim_u);
  p.topLeftCorner(dim_s, dim_s) = p_ss;
  p.bottomLeftCorner(dim_u, dim_s) = a * p_ss;
  p.topRightCorner(dim_s, dim_u) = (a * p_ss).transpose();
  p.bottomRightCorner(dim_u, dim_u) = a * p_ss * a.transpose() + RandomSpd(dim_u, 0.5 * sigma, rng);
  return 0.5 * (p + p.transpose());
}

// Scatters a covariance given over the stacked blocks `keys` into `layout`'s
// tangent order.
Eigen::MatrixXd Scatter(const Eigen::MatrixXd& p_stacked, const CompositeState& layout,
                        const std::vector<BlockKey>& keys) {
  const std::vector<int> indices = layout.TangentIndices(keys);
  Eigen::MatrixXd p(layout.Dim(), layout.Dim());
  p(indices, indices) = p_stacked;
  return p;
}

std::vector<BlockKey> Concatenate(std::vector<BlockKey> a, const std::vector<BlockKey>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The Gaussian answer computed from the definition, with explicit inverses,
// in [S; U] order: M, P~_UU.
struct Conditional {
  Eigen::MatrixXd m;
  Eigen::MatrixXd p_uu_given_s;
};
Conditional ReferenceConditional(const Eigen::MatrixXd& p_stacked, int dim_s) {
  const int dim_u = static_cast<int>(p_stacked.rows()) - dim_s;
  const Eigen::MatrixXd p_ss = p_stacked.topLeftCorner(dim_s, dim_s);
  const Eigen::MatrixXd p_us = p_stacked.bottomLeftCorner(dim_u, dim_s);
  Conditional c;
  c.m = p_us * p_ss.inverse();
  c.p_uu_given_s = p_stacked.bottomRightCorner(dim_u, dim_u) - c.m * p_us.transpose();
  return c;
}

// [[P*, P* A^T], [A P*, A P* A^T + B P~ B^T]].
Eigen::MatrixXd StackedCovariance(const Eigen::MatrixXd& p_star, const Eigen::MatrixXd& a,
                                  const Eigen::MatrixXd& b, const Eigen::MatrixXd& p_tilde) {
  const int dim_s = static_cast<int>(p_star.rows());
  const int dim_u = static_cast<int>(p_tilde.rows());
  Eigen::MatrixXd p(dim_s + dim_u, dim_s + dim_u);
  p.topLeftCorner(dim_s, dim_s) = p_star;
  p.topRightCorner(dim_s, dim_u) = p_star * a.transpose();
  p.bottomLeftCorner(dim_u, dim_s) = a * p_star;
  p.bottomRightCorner(dim_u, dim_u) = a * p_star * a.transpose() + b * p_tilde * b.transpose();
  return p;
}

double MaxAbs(const Eigen::MatrixXd& a) { return a.size() == 0 ? 0.0 : a.cwiseAbs().maxCoeff(); }

TEST(ReconditionTest, EuclideanBlocksGiveTheExactGaussianConditional) {
  std::mt19937_64 rng(21);
  // Full layout U1 (2), S1 (3), U2 (1), S2 (2); S is passed as (S2, S1).
  const BlockKey u1{1, 0}, s1{2, 0}, u2{3, 0}, s2{4, 0};
  CompositeState x;
  x.Add<EuclideanX>(u1, RandomGaussianVector(2, 1.0, rng));
  x.Add<EuclideanX>(s1, RandomGaussianVector(3, 1.0, rng));
  x.Add<EuclideanX>(u2, RandomGaussianVector(1, 1.0, rng));
  x.Add<EuclideanX>(s2, RandomGaussianVector(2, 1.0, rng));
  const std::vector<BlockKey> shared = {s2, s1}, unique = {u1, u2};
  const std::vector<BlockKey> stacked_keys = Concatenate(shared, unique);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::MatrixXd p_stacked = CorrelatedJointCovariance(5, 3, 0.5, rng);
    const filters::Belief full{x, Scatter(p_stacked, x, stacked_keys)};
    filters::Belief fused{x.Subset(shared), RandomSpd(5, 0.3, rng)};
    fused.mean = fused.mean.Plus(RandomGaussianVector(5, 1.0, rng));

    const filters::Belief result = Recondition(full, shared, fused);

    // mean_U = x_U + M (x*_S - x_S).
    const Conditional c = ReferenceConditional(p_stacked, 5);
    const Eigen::VectorXd expected_u_shift = c.m * fused.mean.Minus(x.Subset(shared));
    const CompositeState result_u = result.mean.Subset(unique);
    EXPECT_LT(MaxAbs(result_u.Minus(x.Subset(unique)) - expected_u_shift), 1e-12)
        << "trial " << trial;
    EXPECT_EQ(result.mean.Subset(shared).Minus(fused.mean).norm(), 0.0);
    ASSERT_EQ(result.mean.Keys(), x.Keys());

    const Eigen::MatrixXd expected =
        StackedCovariance(fused.covariance, c.m, Eigen::MatrixXd::Identity(3, 3), c.p_uu_given_s);
    const std::vector<int> indices = x.TangentIndices(stacked_keys);
    EXPECT_LT(MaxAbs(Eigen::MatrixXd(result.covariance(indices, indices)) - expected), 1e-12)
        << "trial " << trial;
    EXPECT_EQ(result.covariance, result.covariance.transpose());
  }
}

// A four-robot SE2 full state with the shared blocks interleaved:
// U_a = (3, 0), S_1 = (1, 0), U_b = (4, 0), S_2 = (2, 0).
struct Se2Scenario {
  CompositeState x;
  std::vector<BlockKey> shared = {{1, 0}, {2, 0}};
  std::vector<BlockKey> unique = {{3, 0}, {4, 0}};
  Eigen::MatrixXd p_stacked;  // over [S; U]
  filters::Belief full;
  filters::Belief fused;
};

Se2Scenario MakeSe2Scenario(double sigma, const Eigen::VectorXd& dx, std::mt19937_64& rng) {
  Se2Scenario scenario;
  scenario.x.Add<SE2>({3, 0}, SE2::Make(0.4, Eigen::Vector2d(1.0, -2.0)));
  scenario.x.Add<SE2>({1, 0}, SE2::Make(-1.2, Eigen::Vector2d(3.0, 0.5)));
  scenario.x.Add<SE2>({4, 0}, SE2::Make(2.5, Eigen::Vector2d(-1.5, 4.0)));
  scenario.x.Add<SE2>({2, 0}, SE2::Make(0.9, Eigen::Vector2d(0.2, 2.2)));
  scenario.p_stacked = CorrelatedJointCovariance(6, 6, sigma, rng);
  scenario.full = {scenario.x, Scatter(scenario.p_stacked, scenario.x,
                                       Concatenate(scenario.shared, scenario.unique))};
  scenario.fused = {scenario.x.Subset(scenario.shared).Plus(dx), RandomSpd(6, 0.8 * sigma, rng)};
  return scenario;
}

Eigen::MatrixXd Cholesky(const Eigen::MatrixXd& p) {
  return Eigen::LLT<Eigen::MatrixXd>(p).matrixL().toDenseMatrix();
}

TEST(ReconditionTest, MonteCarloOnSe2MatchesAndNeedsTheJacobians) {
  std::mt19937_64 rng(22);
  Eigen::VectorXd dx(6);
  dx << 0.2, 0.3, -0.25, -0.2, 0.15, 0.3;  // [phi, x, y] per shared block
  const Se2Scenario scenario = MakeSe2Scenario(0.05, dx, rng);
  const filters::Belief result = Recondition(scenario.full, scenario.shared, scenario.fused);

  const CompositeState x_s = scenario.x.Subset(scenario.shared);
  const CompositeState x_u = scenario.x.Subset(scenario.unique);
  const CompositeState& x_s_star = scenario.fused.mean;
  const CompositeState x_u_new = result.mean.Subset(scenario.unique);
  const Conditional c = ReferenceConditional(scenario.p_stacked, 6);
  const Eigen::MatrixXd l_star = Cholesky(scenario.fused.covariance);
  const Eigen::MatrixXd l_tilde = Cholesky(c.p_uu_given_s);
  // The unique blocks' mean is X_U (+) M dx.
  EXPECT_LT(x_u_new.Minus(x_u.Plus(c.m * x_s_star.Minus(x_s))).norm(), 1e-12);
  EXPECT_GT((c.m * dx).norm(), 0.3);

  // Sample the reconditioned joint exactly: S = X*_S (+) xi,
  // U = X_U (+) (M (S (-) X_iS) + n), and collect [S (-) X*_S; U (-) X_U_new].
  constexpr int kSamples = 200000;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(12);
  Eigen::MatrixXd sum_outer = Eigen::MatrixXd::Zero(12, 12);
  std::normal_distribution<double> normal;
  Eigen::VectorXd z(6), e(12);
  for (int k = 0; k < kSamples; ++k) {
    for (int i = 0; i < 6; ++i) z(i) = normal(rng);
    const CompositeState s = x_s_star.Plus(l_star * z);
    for (int i = 0; i < 6; ++i) z(i) = normal(rng);
    const CompositeState u = x_u.Plus(c.m * s.Minus(x_s) + l_tilde * z);
    e << s.Minus(x_s_star), u.Minus(x_u_new);
    sum += e;
    sum_outer.noalias() += e * e.transpose();
  }
  const Eigen::VectorXd mean = sum / kSamples;
  const Eigen::MatrixXd covariance =
      (sum_outer - kSamples * mean * mean.transpose()) / (kSamples - 1.0);

  const std::vector<int> indices =
      scenario.x.TangentIndices(Concatenate(scenario.shared, scenario.unique));
  const Eigen::MatrixXd returned = result.covariance(indices, indices);
  // Without the group Jacobians: J_S = M, J_U = I (the dx ~ 0 approximation).
  const Eigen::MatrixXd without_jacobians = StackedCovariance(
      scenario.fused.covariance, c.m, Eigen::MatrixXd::Identity(6, 6), c.p_uu_given_s);
  const double error = (returned - covariance).norm() / covariance.norm();
  const double error_without_jacobians =
      (without_jacobians - covariance).norm() / covariance.norm();
  std::cout << "relative Frobenius error of the covariance: " << error << " with J_S, J_U; "
            << error_without_jacobians << " with J_S = M, J_U = I\n";
  RecordProperty("error_with_jacobians", std::to_string(error));
  RecordProperty("error_without_jacobians", std::to_string(error_without_jacobians));
  EXPECT_LT(error, 0.03);
  EXPECT_GT(error_without_jacobians, 2.0 * error);

  // The mean error is zero up to sampling noise (4 standard errors) and the
  // second-order (BCH) bias of the unique blocks, O(sigma^2) = O(2.5e-3).
  const Eigen::VectorXd standard_error = (covariance.diagonal() / kSamples).cwiseSqrt();
  std::cout << "mean error / standard error: " << (mean.cwiseQuotient(standard_error)).transpose()
            << "\n";
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(mean(i)), 4.0 * standard_error(i)) << i;
  const double second_order_bias = covariance.diagonal().maxCoeff();
  for (int i = 6; i < 12; ++i) {
    EXPECT_LT(std::abs(mean(i)), 4.0 * standard_error(i) + second_order_bias) << i;
  }
}

TEST(ReconditionTest, LayoutDoesNotMatter) {
  std::mt19937_64 rng(23);
  Eigen::VectorXd dx(6);
  dx << 0.3, -0.4, 0.2, -0.1, 0.5, 0.1;
  const Se2Scenario scenario = MakeSe2Scenario(0.1, dx, rng);
  const filters::Belief interleaved = Recondition(scenario.full, scenario.shared, scenario.fused);

  // The same belief with S first, and with the shared keys in the other order.
  const std::vector<BlockKey> s_first_keys = Concatenate(scenario.shared, scenario.unique);
  const CompositeState s_first = scenario.x.Subset(s_first_keys);
  const filters::Belief full_s_first{s_first, scenario.p_stacked};
  const filters::Belief from_s_first = Recondition(full_s_first, scenario.shared, scenario.fused);

  const std::vector<BlockKey> reversed = {scenario.shared[1], scenario.shared[0]};
  const std::vector<int> reverse_fused = scenario.fused.mean.TangentIndices(reversed);
  const filters::Belief fused_reversed{scenario.fused.mean.Subset(reversed),
                                       scenario.fused.covariance(reverse_fused, reverse_fused)};
  const filters::Belief from_reversed = Recondition(scenario.full, reversed, fused_reversed);

  const std::vector<int> in_interleaved = scenario.x.TangentIndices(s_first_keys);
  const Eigen::MatrixXd interleaved_stacked =
      interleaved.covariance(in_interleaved, in_interleaved);
  EXPECT_LT(MaxAbs(interleaved_stacked - from_s_first.covariance), 1e-12);
  EXPECT_LT(MaxAbs(interleaved.covariance - from_reversed.covariance), 1e-12);
  EXPECT_LT(interleaved.mean.Subset(s_first_keys).Minus(from_s_first.mean).norm(), 1e-12);
  EXPECT_LT(interleaved.mean.Minus(from_reversed.mean).norm(), 1e-12);
  EXPECT_EQ(interleaved.mean.Keys(), scenario.x.Keys());
  EXPECT_EQ(from_s_first.mean.Keys(), s_first_keys);
  EXPECT_EQ(interleaved.covariance, interleaved.covariance.transpose());
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(interleaved.covariance).info(), Eigen::Success);
}

TEST(ReconditionTest, WithoutUniqueBlocksTheResultIsTheFusedBeliefReordered) {
  std::mt19937_64 rng(24);
  CompositeState x;
  x.Add<SE2>({2, 0}, SE2::Make(0.3, Eigen::Vector2d(1.0, 2.0)));
  x.Add<EuclideanX>({2, 1}, RandomGaussianVector(2, 1.0, rng));
  x.Add<SE2>({1, 0}, SE2::Make(-0.7, Eigen::Vector2d(-1.0, 0.5)));
  const filters::Belief full{x, RandomSpd(8, 0.1, rng)};
  const std::vector<BlockKey> shared = {{1, 0}, {2, 1}, {2, 0}};
  Eigen::VectorXd dx(8);
  dx << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8;
  const filters::Belief fused{x.Subset(shared).Plus(dx), RandomSpd(8, 0.1, rng)};
  const filters::Belief result = Recondition(full, shared, fused);
  EXPECT_EQ(result.mean.Keys(), x.Keys());
  EXPECT_EQ(result.mean.Subset(shared).Minus(fused.mean).norm(), 0.0);
  const std::vector<int> indices = x.TangentIndices(shared);
  EXPECT_EQ(Eigen::MatrixXd(result.covariance(indices, indices)), fused.covariance);
}

TEST(ReconditionTest, ConsensusEqualToTheLocalMarginalChangesNothing) {
  std::mt19937_64 rng(25);
  const Se2Scenario scenario = MakeSe2Scenario(0.1, Eigen::VectorXd::Zero(6), rng);
  const std::vector<int> s = scenario.x.TangentIndices(scenario.shared);
  const filters::Belief local_marginal{scenario.x.Subset(scenario.shared),
                                       scenario.full.covariance(s, s)};
  const filters::Belief result = Recondition(scenario.full, scenario.shared, local_marginal);
  EXPECT_EQ(result.mean.Keys(), scenario.x.Keys());
  EXPECT_LT(result.mean.Minus(scenario.x).norm(), 1e-12);
  EXPECT_LT(MaxAbs(result.covariance - scenario.full.covariance), 1e-12);

  // No shared blocks: nothing to fuse.
  const filters::Belief nothing_shared = Recondition(scenario.full, {}, filters::Belief{});
  EXPECT_EQ(nothing_shared.mean.Minus(scenario.x).norm(), 0.0);
  EXPECT_EQ(nothing_shared.covariance, scenario.full.covariance);
}

// Expects Recondition to throw std::invalid_argument mentioning `text`.
void ExpectThrowsMentioning(const filters::Belief& full, const std::vector<BlockKey>& shared,
                            const filters::Belief& fused, const std::string& text) {
  try {
    Recondition(full, shared, fused);
    ADD_FAILURE() << "no exception; expected one mentioning " << text;
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(text));
  }
}

TEST(ReconditionTest, BadInputThrowsNamingTheKey) {
  std::mt19937_64 rng(26);
  const Se2Scenario scenario = MakeSe2Scenario(0.1, Eigen::VectorXd::Zero(6), rng);
  const filters::Belief& full = scenario.full;
  const filters::Belief& fused = scenario.fused;
  const std::vector<BlockKey>& shared = scenario.shared;
  const std::string key1 = lie::ToString(BlockKey{1, 0});
  const std::string key2 = lie::ToString(BlockKey{2, 0});
  const std::string key3 = lie::ToString(BlockKey{3, 0});
  const std::string key7 = lie::ToString(BlockKey{7, 0});

  // A shared key absent from the full state, or listed twice.
  CompositeState fused_with_7 = fused.mean;
  fused_with_7.Add<SE2>({7, 0}, SE2::Identity());
  const filters::Belief fused7{fused_with_7, RandomSpd(9, 0.1, rng)};
  ExpectThrowsMentioning(full, {{1, 0}, {2, 0}, {7, 0}}, fused7, key7);
  ExpectThrowsMentioning(full, {{1, 0}, {1, 0}}, fused, key1);
  // fused.mean lacks a shared key, has an extra one, or another order.
  const filters::Belief fused_only_1{fused.mean.Subset({{1, 0}}), RandomSpd(3, 0.1, rng)};
  ExpectThrowsMentioning(full, shared, fused_only_1, key2);
  ExpectThrowsMentioning(full, {{1, 0}}, fused, key2);
  const filters::Belief fused_swapped{fused.mean.Subset({{2, 0}, {1, 0}}), fused.covariance};
  ExpectThrowsMentioning(full, shared, fused_swapped, key1);
  CompositeState fused_with_3 = fused.mean;
  fused_with_3.Add<SE2>({3, 0}, SE2::Identity());
  ExpectThrowsMentioning(full, shared, {fused_with_3, RandomSpd(9, 0.1, rng)}, key3);
  // A shared block of another group (same dimension) or size.
  CompositeState other_group;
  other_group.Add<SE2>({1, 0}, SE2::Identity());
  other_group.Add<EuclideanX>({2, 0}, Eigen::VectorXd::Zero(3));
  ExpectThrowsMentioning(full, shared, {other_group, fused.covariance}, key2);
  CompositeState other_size;
  other_size.Add<lie::SO2>({1, 0}, lie::SO2::Identity());
  other_size.Add<SE2>({2, 0}, SE2::Identity());
  ExpectThrowsMentioning(full, shared, {other_size, RandomSpd(4, 0.1, rng)}, key1);

  // Covariances of the wrong size, not symmetric, not positive definite.
  ExpectThrowsMentioning(full, shared, {fused.mean, RandomSpd(5, 0.1, rng)},
                         "fused belief covariance must be 6x6, got 5x5");
  ExpectThrowsMentioning({full.mean, RandomSpd(11, 0.1, rng)}, shared, fused,
                         "full belief covariance must be 12x12, got 11x11");
  Eigen::MatrixXd asymmetric = full.covariance;
  asymmetric(0, 5) += 1e-3;
  ExpectThrowsMentioning({full.mean, asymmetric}, shared, fused, "not symmetric");
  Eigen::MatrixXd indefinite = full.covariance;
  // Perfectly correlate a unique and a shared coordinate beyond 1: P~_UU < 0.
  const int s0 = full.mean.Offset({1, 0}), u0 = full.mean.Offset({3, 0});
  indefinite(s0, u0) = indefinite(u0, s0) =
      2.0 * std::sqrt(indefinite(s0, s0) * indefinite(u0, u0));
  ExpectThrowsMentioning({full.mean, indefinite}, shared, fused,
                         "full belief covariance is not positive definite");
  Eigen::MatrixXd indefinite_shared = full.covariance;
  indefinite_shared(s0, s0) = -1.0;
  ExpectThrowsMentioning({full.mean, indefinite_shared}, shared, fused,
                         "full belief covariance is not positive definite");
  ExpectThrowsMentioning(full, shared, {fused.mean, -fused.covariance},
                         "fused belief covariance is not positive definite");
  Eigen::MatrixXd non_finite = fused.covariance;
  non_finite(2, 2) = std::nan("");
  ExpectThrowsMentioning(full, shared, {fused.mean, non_finite}, "non-finite");
}

}  // namespace
}  // namespace dclipse::consensus
