// CovariancePropagator against the dense product F P F^T + Q_I, for the index
// patterns its callers use (one block, an IMU pose ahead of its biases, blocks
// out of order), and its rejections, which leave P unchanged.
#include "filters/covariance_propagation.h"

#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "test/filters/linear_factor.h"

namespace dclipse::filters {
namespace {

using Result = CovariancePropagator::Result;
using testing::RandomMatrix;
using testing::RandomSpd;

// An exactly symmetric positive definite matrix, as the propagator requires
// of P (and its callers produce for Q).
Eigen::MatrixXd SymmetricSpd(int n, std::mt19937& rng) {
  const Eigen::MatrixXd p = RandomSpd(n, rng);
  return 0.5 * (p + p.transpose());
}

// F P F^T + Q_I with F = I except F(I, I) = A, densely.
Eigen::MatrixXd Dense(const Eigen::MatrixXd& p, const Eigen::MatrixXd& a, const Eigen::MatrixXd& q,
                      const std::vector<int>& indices) {
  const int n = static_cast<int>(p.rows());
  Eigen::MatrixXd f = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd q_full = Eigen::MatrixXd::Zero(n, n);
  for (size_t k = 0; k < indices.size(); ++k) {
    for (size_t l = 0; l < indices.size(); ++l) {
      f(indices[k], indices[l]) = a(k, l);
      q_full(indices[k], indices[l]) = q(k, l);
    }
  }
  return f * p * f.transpose() + q_full;
}

struct Case {
  const char* name;
  int n;
  std::vector<int> indices;
  int identity_rows;  // the last rows of A that are the identity's
};

TEST(CovariancePropagatorTest, EqualsDenseProductAndStaysExactlySymmetric) {
  const std::vector<Case> cases = {
      {"one block of a 9-dim state", 9, {3, 4, 5}, 0},
      {"IMU pose + biases, the whole state",
       15,
       {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14},
       6},
      {"IMU blocks inside a 27-dim state",
       27,
       {6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20},
       6},
      {"blocks out of order", 12, {9, 10, 11, 0, 1, 2}, 0},
      {"scattered, with identity rows", 12, {7, 2, 10, 4}, 1},
      {"A = I: only Q is added", 6, {1, 2}, 2},
  };
  std::mt19937 rng(3);
  CovariancePropagator propagator;
  for (const Case& c : cases) {
    const int d = static_cast<int>(c.indices.size());
    Eigen::MatrixXd p = SymmetricSpd(c.n, rng);
    Eigen::MatrixXd a = RandomMatrix(d, d, rng);
    a.bottomRows(c.identity_rows) = Eigen::MatrixXd::Identity(d, d).bottomRows(c.identity_rows);
    if (d >= 6) a.block(0, 3, 3, 3).setZero();  // a zero block, as in Ad
    Eigen::MatrixXd q = SymmetricSpd(d, rng);
    const Eigen::MatrixXd expected = Dense(p, a, q, c.indices);
    ASSERT_EQ(propagator.Apply(a, q, c.indices, p), Result::kApplied) << c.name;
    EXPECT_LT((p - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff())
        << c.name;
    EXPECT_EQ(p, p.transpose()) << c.name;
  }
}

// Cases the index patterns above do not reach: moved rows that are not
// consecutive (an identity row between them, so A's moved rows are copied
// and P is written entry by entry), and A = I on scattered indices right
// after a step with moved rows (the products' buffers must not keep their
// old size). One propagator serves all, as in a long-lived filter.
TEST(CovariancePropagatorTest, IdentityRowsAnywhereAndAfterOtherSteps) {
  std::mt19937 rng(8);
  CovariancePropagator propagator;
  const auto check = [&](const std::vector<int>& indices, const Eigen::MatrixXd& a, int n,
                         const char* name) {
    const int d = static_cast<int>(indices.size());
    Eigen::MatrixXd p = SymmetricSpd(n, rng);
    const Eigen::MatrixXd q = SymmetricSpd(d, rng);
    const Eigen::MatrixXd expected = Dense(p, a, q, indices);
    ASSERT_EQ(propagator.Apply(a, q, indices, p), Result::kApplied) << name;
    EXPECT_LT((p - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff()) << name;
    EXPECT_EQ(p, p.transpose()) << name;
  };
  Eigen::MatrixXd middle_identity = RandomMatrix(6, 6, rng);
  middle_identity.row(2) = Eigen::MatrixXd::Identity(6, 6).row(2);
  middle_identity.row(3) = Eigen::MatrixXd::Identity(6, 6).row(3);
  check({4, 5, 6, 7, 8, 9}, middle_identity, 12, "identity rows between moved ones");
  check({9, 1, 4}, Eigen::MatrixXd::Identity(3, 3), 12, "A = I, scattered, after moved rows");
  check({}, Eigen::MatrixXd(0, 0), 12, "no indices");
  check({0, 1, 2, 3, 4, 5}, middle_identity, 6, "identity rows between moved ones, again");
}

TEST(CovariancePropagatorTest, WorksOnAFixedSizeCovariance) {
  std::mt19937 rng(4);
  Eigen::Matrix<double, 15, 15> p = SymmetricSpd(15, rng);
  const Eigen::MatrixXd a = RandomMatrix(15, 15, rng);
  Eigen::MatrixXd q = SymmetricSpd(15, rng);
  std::vector<int> all(15);
  for (int i = 0; i < 15; ++i) all[i] = i;
  const Eigen::MatrixXd expected = a * p * a.transpose() + q;
  ASSERT_EQ(CovariancePropagator().Apply(a, q, all, p), Result::kApplied);
  EXPECT_LT((Eigen::MatrixXd(p) - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.norm());
}

TEST(CovariancePropagatorTest, SymmetrizesANoiseSymmetricToRounding) {
  std::mt19937 rng(5);
  Eigen::MatrixXd p = SymmetricSpd(6, rng);
  const Eigen::MatrixXd a = RandomMatrix(3, 3, rng);
  Eigen::MatrixXd q = SymmetricSpd(3, rng);
  Eigen::MatrixXd q_rounded = q;
  q_rounded(0, 1) *= 1.0 + 1e-14;
  const std::vector<int> indices = {0, 1, 2};
  const Eigen::MatrixXd expected = Dense(p, a, 0.5 * (q_rounded + q_rounded.transpose()), indices);
  ASSERT_EQ(CovariancePropagator().Apply(a, q_rounded, indices, p), Result::kApplied);
  EXPECT_EQ(p, p.transpose());
  EXPECT_LT((p - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
}

TEST(CovariancePropagatorTest, RejectsBadJacobiansAndNoisesLeavingPUnchanged) {
  std::mt19937 rng(6);
  Eigen::MatrixXd p0 = SymmetricSpd(6, rng);
  const Eigen::MatrixXd a = RandomMatrix(3, 3, rng);
  Eigen::MatrixXd q = SymmetricSpd(3, rng);
  const std::vector<int> indices = {1, 2, 3};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  struct Bad {
    const char* name;
    Eigen::MatrixXd a, q;
    Result expected;
  };
  Eigen::MatrixXd a_nan = a, a_inf = a, q_nan = q, q_asymmetric = q, q_negative = q;
  a_nan(2, 0) = nan;
  a_inf(1, 1) = inf;
  // NaN in a row that would otherwise be the identity's; finite entries whose
  // products overflow.
  Eigen::MatrixXd a_nan_identity_row = Eigen::MatrixXd::Identity(3, 3);
  a_nan_identity_row(1, 2) = nan;
  Eigen::MatrixXd a_overflow = a;
  a_overflow.row(0).setConstant(1e308);
  q_nan(1, 1) = nan;
  q_asymmetric(0, 2) += 1e-3 * q.norm();
  q_negative(2, 2) = -1e-6;
  const std::vector<Bad> bad = {
      {"NaN in A", a_nan, q, Result::kNonFinite},
      {"inf in A", a_inf, q, Result::kNonFinite},
      {"NaN in an identity row of A", a_nan_identity_row, q, Result::kNonFinite},
      {"finite A whose products overflow", a_overflow, q, Result::kNonFinite},
      {"NaN in Q", a, q_nan, Result::kNonFinite},
      {"asymmetric Q", a, q_asymmetric, Result::kBadNoise},
      {"negative variance", a, q_negative, Result::kBadNoise},
      {"A of the wrong size", RandomMatrix(2, 2, rng), q, Result::kMalformed},
      {"Q of the wrong size", a, RandomSpd(4, rng), Result::kMalformed},
  };
  CovariancePropagator propagator;
  for (const Bad& b : bad) {
    Eigen::MatrixXd p = p0;
    EXPECT_EQ(propagator.Apply(b.a, b.q, indices, p), b.expected) << b.name;
    EXPECT_EQ(p, p0) << b.name;
  }
}

TEST(CovariancePropagatorTest, ThrowsOnIndicesOrStorageItCannotUse) {
  std::mt19937 rng(7);
  Eigen::MatrixXd p = SymmetricSpd(6, rng);
  const Eigen::MatrixXd a = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd q = Eigen::MatrixXd::Identity(2, 2);
  CovariancePropagator propagator;
  EXPECT_THROW(propagator.Apply(a, q, {5, 6}, p), std::invalid_argument);   // out of range
  EXPECT_THROW(propagator.Apply(a, q, {-1, 0}, p), std::invalid_argument);  // negative
  EXPECT_THROW(propagator.Apply(a, q, {4, 4}, p), std::invalid_argument);   // repeated
  EXPECT_THROW(propagator.Apply(a, q, {3, 1}, p.block(0, 0, 4, 4)), std::invalid_argument);
  Eigen::MatrixXd wide(4, 5);
  EXPECT_THROW(propagator.Apply(a, q, {0, 1}, wide), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::filters
