// Covariance intersection: the fused covariance against its closed form, the
// optimal weights against brute force on a fine grid, robot-swap symmetry,
// and bad input.
#include "consensus/ci.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Dense>

namespace dclipse::consensus {
namespace {

using ::testing::HasSubstr;

// A random SPD matrix with eigenvalues in [0.1, 10] * scale.
Eigen::MatrixXd RandomSpd(int n, double scale, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> log_eigenvalue(std::log(0.1), std::log(10.0));
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) a(i, j) = std::normal_distribution<double>()(rng);
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::MatrixXd q = qr.householderQ();
  Eigen::VectorXd eigenvalues(n);
  for (int i = 0; i < n; ++i) eigenvalues(i) = scale * std::exp(log_eigenvalue(rng));
  const Eigen::MatrixXd p = q * eigenvalues.asDiagonal() * q.transpose();
  return 0.5 * (p + p.transpose());
}

// The objective straight from the definition, with explicit inverses.
double ReferenceObjective(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j, double w,
                          CiObjective objective) {
  const Eigen::MatrixXd fused = (w * p_i.inverse() + (1.0 - w) * p_j.inverse()).inverse();
  return objective == CiObjective::kTrace ? fused.trace() : std::log(fused.determinant());
}

// Brute force: the grid point of spacing 1e-6 on [0, 1] with the least
// objective, after a coarse pass of spacing 1e-3.
double GridMinimizer(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j,
                     CiObjective objective) {
  double best_w = 0.0, best_f = ReferenceObjective(p_i, p_j, 0.0, objective);
  for (int k = 1; k <= 1000; ++k) {
    const double w = k * 1e-3;
    const double f = ReferenceObjective(p_i, p_j, w, objective);
    if (f < best_f) best_w = w, best_f = f;
  }
  const double center = best_w;
  for (int k = -1000; k <= 1000; ++k) {
    const double w = center + k * 1e-6;
    if (w < 0.0 || w > 1.0) continue;
    const double f = ReferenceObjective(p_i, p_j, w, objective);
    if (f < best_f) best_w = w, best_f = f;
  }
  return best_w;
}

CiOptions Options(CiObjective objective) {
  CiOptions options;
  options.objective = objective;
  return options;
}

TEST(CiFusedCovarianceTest, ScalarMatchesClosedForm) {
  const double a = 0.3, b = 2.0;
  for (double w : {0.0, 0.1, 0.5, 0.77, 1.0}) {
    const Eigen::MatrixXd fused = CiFusedCovariance(Eigen::MatrixXd::Constant(1, 1, a),
                                                    Eigen::MatrixXd::Constant(1, 1, b), w);
    EXPECT_NEAR(fused(0, 0), 1.0 / (w / a + (1.0 - w) / b), 1e-15) << "w = " << w;
  }
}

TEST(CiFusedCovarianceTest, MatchesDefinitionAndIsSymmetricPositiveDefinite) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 6;
    const Eigen::MatrixXd p_i = RandomSpd(n, 0.01, rng);
    const Eigen::MatrixXd p_j = RandomSpd(n, 0.05, rng);
    const double w = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    const Eigen::MatrixXd fused = CiFusedCovariance(p_i, p_j, w);
    const Eigen::MatrixXd reference = (w * p_i.inverse() + (1.0 - w) * p_j.inverse()).inverse();
    EXPECT_LT((fused - reference).norm(), 1e-10 * reference.norm()) << "trial " << trial;
    EXPECT_EQ(fused, fused.transpose());
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(fused).info(), Eigen::Success);
  }
  // The end points are the two inputs.
  const Eigen::MatrixXd p_i = RandomSpd(3, 1.0, rng), p_j = RandomSpd(3, 1.0, rng);
  EXPECT_LT((CiFusedCovariance(p_i, p_j, 1.0) - p_i).norm(), 1e-12);
  EXPECT_LT((CiFusedCovariance(p_i, p_j, 0.0) - p_j).norm(), 1e-12);
}

TEST(CiWeightTest, ScalarTraceOptimumIsTheSmallerVarianceClamped) {
  // 1/(w/a + (1-w)/b) decreases in w when a < b: the optimum is w = 1,
  // clamped to 1 - kMinCiWeight; swapped, it is w = 0, clamped to kMinCiWeight.
  const Eigen::MatrixXd a = Eigen::MatrixXd::Constant(1, 1, 0.3);
  const Eigen::MatrixXd b = Eigen::MatrixXd::Constant(1, 1, 2.0);
  for (CiObjective objective : {CiObjective::kTrace, CiObjective::kLogDet}) {
    EXPECT_DOUBLE_EQ(CiWeight(a, b, Options(objective)), 1.0 - kMinCiWeight);
    EXPECT_DOUBLE_EQ(CiWeight(b, a, Options(objective)), kMinCiWeight);
  }
}

TEST(CiWeightTest, IdenticalMatricesGiveOneHalf) {
  std::mt19937_64 rng(12);
  const Eigen::MatrixXd p = RandomSpd(4, 1.0, rng);
  EXPECT_EQ(CiWeight(p, p, Options(CiObjective::kTrace)), 0.5);
  EXPECT_EQ(CiWeight(p, p, Options(CiObjective::kLogDet)), 0.5);
}

TEST(CiWeightTest, FixedWeightIsReturnedAndClamped) {
  std::mt19937_64 rng(13);
  const Eigen::MatrixXd p_i = RandomSpd(2, 1.0, rng), p_j = RandomSpd(2, 1.0, rng);
  CiOptions options = Options(CiObjective::kFixed);
  options.fixed_weight = 0.3;
  EXPECT_EQ(CiWeight(p_i, p_j, options), 0.3);
  options.fixed_weight = 0.99999;
  EXPECT_EQ(CiWeight(p_i, p_j, options), 1.0 - kMinCiWeight);
  options.fixed_weight = 1e-7;
  EXPECT_EQ(CiWeight(p_i, p_j, options), kMinCiWeight);
}

// diag(1, 4) and diag(4, 1): each is better on one axis, so the optimum is
// interior (w = 0.5 by symmetry of this pair); diag(1, 9) against diag(3, 2)
// has an asymmetric interior optimum.
TEST(CiWeightTest, DiagonalInteriorOptimaMatchBruteForce) {
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs = {
      {{1.0, 4.0}, {4.0, 1.0}}, {{1.0, 9.0}, {3.0, 2.0}}, {{0.01, 0.2}, {0.05, 0.03}}};
  for (const auto& [d_i, d_j] : pairs) {
    const Eigen::MatrixXd p_i = d_i.asDiagonal(), p_j = d_j.asDiagonal();
    for (CiObjective objective : {CiObjective::kTrace, CiObjective::kLogDet}) {
      const double expected = GridMinimizer(p_i, p_j, objective);
      ASSERT_GT(expected, 0.01);
      ASSERT_LT(expected, 0.99);
      EXPECT_NEAR(CiWeight(p_i, p_j, Options(objective)), expected, 1e-6)
          << "diag(" << d_i.transpose() << ") vs diag(" << d_j.transpose() << "), "
          << (objective == CiObjective::kTrace ? "trace" : "logdet");
    }
  }
  // Closed form for the first pair's trace objective: by symmetry, w = 0.5.
  EXPECT_NEAR(CiWeight(Eigen::Vector2d(1.0, 4.0).asDiagonal().toDenseMatrix(),
                       Eigen::Vector2d(4.0, 1.0).asDiagonal().toDenseMatrix(),
                       Options(CiObjective::kTrace)),
              0.5, 1e-8);
}

TEST(CiWeightTest, RandomOptimaMatchBruteForceAndBeatOtherWeights) {
  std::mt19937_64 rng(14);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 2 + trial % 4;
    const Eigen::MatrixXd p_i = RandomSpd(n, 1.0, rng), p_j = RandomSpd(n, 1.0, rng);
    for (CiObjective objective : {CiObjective::kTrace, CiObjective::kLogDet}) {
      const double w = CiWeight(p_i, p_j, Options(objective));
      const double expected =
          std::clamp(GridMinimizer(p_i, p_j, objective), kMinCiWeight, 1.0 - kMinCiWeight);
      EXPECT_NEAR(w, expected, 1e-6) << "trial " << trial;
      const double f = ReferenceObjective(p_i, p_j, w, objective);
      const double slack = 1e-12 * std::abs(f);
      EXPECT_LE(f, ReferenceObjective(p_i, p_j, 0.5, objective) + slack);
      for (int k = 1; k < 100; ++k) {
        const double w_grid = std::clamp(k * 0.01, kMinCiWeight, 1.0 - kMinCiWeight);
        EXPECT_LE(f, ReferenceObjective(p_i, p_j, w_grid, objective) + slack)
            << "trial " << trial << ", w = " << w_grid;
      }
    }
  }
}

TEST(CiWeightTest, OptimalFusedCovarianceIsSpdWithTraceAtMostGridValues) {
  std::mt19937_64 rng(15);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::MatrixXd p_i = RandomSpd(3, 0.01, rng), p_j = RandomSpd(3, 0.01, rng);
    const double w = CiWeight(p_i, p_j, Options(CiObjective::kTrace));
    const Eigen::MatrixXd fused = CiFusedCovariance(p_i, p_j, w);
    EXPECT_EQ(fused, fused.transpose());
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(fused).info(), Eigen::Success);
    const double slack = 1e-12 * fused.trace();
    EXPECT_LE(fused.trace(), CiFusedCovariance(p_i, p_j, 0.5).trace() + slack);
    for (int k = 1; k < 1000; ++k) {
      const double w_grid = std::clamp(k * 1e-3, kMinCiWeight, 1.0 - kMinCiWeight);
      ASSERT_LE(fused.trace(), CiFusedCovariance(p_i, p_j, w_grid).trace() + slack)
          << "trial " << trial << ", w = " << w_grid;
    }
  }
}

TEST(CiWeightTest, SwappingTheRobotsGivesTheComplementaryWeight) {
  std::mt19937_64 rng(16);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + trial % 6;
    const Eigen::MatrixXd p_i = RandomSpd(n, 0.1, rng), p_j = RandomSpd(n, 0.1, rng);
    for (CiObjective objective : {CiObjective::kTrace, CiObjective::kLogDet}) {
      const double w_i = CiWeight(p_i, p_j, Options(objective));
      const double w_j = CiWeight(p_j, p_i, Options(objective));
      EXPECT_NEAR(w_j, 1.0 - w_i, 1e-15) << "trial " << trial;
      // Both robots form the same fused covariance.
      EXPECT_LT((CiFusedCovariance(p_i, p_j, w_i) - CiFusedCovariance(p_j, p_i, w_j)).norm(),
                1e-12 * CiFusedCovariance(p_i, p_j, w_i).norm());
    }
  }
}

TEST(CiWeightTest, BadInputThrows) {
  std::mt19937_64 rng(17);
  const Eigen::MatrixXd p2 = RandomSpd(2, 1.0, rng), p3 = RandomSpd(3, 1.0, rng);
  const Eigen::MatrixXd indefinite = Eigen::Vector2d(1.0, -0.5).asDiagonal();
  Eigen::MatrixXd asymmetric = p2;
  asymmetric(0, 1) += 0.1;
  Eigen::MatrixXd non_finite = p2;
  non_finite(1, 1) = std::nan("");
  const CiOptions trace = Options(CiObjective::kTrace);
  EXPECT_THROW(CiWeight(p2, p3, trace), std::invalid_argument);
  EXPECT_THROW(CiWeight(p2, indefinite, trace), std::invalid_argument);
  EXPECT_THROW(CiWeight(indefinite, p2, trace), std::invalid_argument);
  EXPECT_THROW(CiWeight(p2, asymmetric, trace), std::invalid_argument);
  EXPECT_THROW(CiWeight(p2, non_finite, trace), std::invalid_argument);
  EXPECT_THROW(CiWeight(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 0), trace),
               std::invalid_argument);
  EXPECT_THROW(CiWeight(Eigen::MatrixXd::Identity(2, 3), Eigen::MatrixXd::Identity(2, 3), trace),
               std::invalid_argument);
  CiOptions fixed = Options(CiObjective::kFixed);
  for (double bad : {0.0, 1.0, 1.5, -0.2, std::nan("")}) {
    fixed.fixed_weight = bad;
    EXPECT_THROW(CiWeight(p2, p2, fixed), std::invalid_argument) << bad;
  }
  CiOptions bad_tolerance = trace;
  bad_tolerance.tolerance = 0.0;
  EXPECT_THROW(CiWeight(p2, 2.0 * p2, bad_tolerance), std::invalid_argument);
  EXPECT_THROW(CiFusedCovariance(p2, p3, 0.5), std::invalid_argument);
  EXPECT_THROW(CiFusedCovariance(p2, indefinite, 0.5), std::invalid_argument);
  EXPECT_THROW(CiFusedCovariance(p2, p2, 1.5), std::invalid_argument);
  EXPECT_THROW(CiFusedCovariance(p2, p2, -0.1), std::invalid_argument);
  try {
    CiWeight(p2, p3, trace);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("2x2"));
    EXPECT_THAT(e.what(), HasSubstr("3x3"));
  }
  try {
    CiWeight(p2, indefinite, trace);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("P_j is not positive definite"));
  }
  fixed.fixed_weight = 1.5;
  try {
    CiWeight(p2, p2, fixed);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("1.5"));
  }
}

TEST(ParseCiOptionsTest, AcceptsTheThreeForms) {
  EXPECT_EQ(ParseCiOptions("trace").objective, CiObjective::kTrace);
  EXPECT_EQ(ParseCiOptions("logdet").objective, CiObjective::kLogDet);
  const CiOptions fixed = ParseCiOptions("0.25");
  EXPECT_EQ(fixed.objective, CiObjective::kFixed);
  EXPECT_EQ(fixed.fixed_weight, 0.25);
  EXPECT_EQ(ParseCiOptions("1e-2").fixed_weight, 0.01);
}

TEST(ParseCiOptionsTest, ToStringIsItsInverse) {
  for (const std::string text : {"trace", "logdet", "0.5", "0.3", "0.99", "0.001", "0.123456789"}) {
    EXPECT_EQ(ToString(ParseCiOptions(text)), text);
  }
  CiOptions options = Options(CiObjective::kFixed);
  std::mt19937_64 rng(18);
  for (int trial = 0; trial < 100; ++trial) {
    options.fixed_weight = std::uniform_real_distribution<double>(1e-6, 1.0 - 1e-6)(rng);
    const CiOptions parsed = ParseCiOptions(ToString(options));
    EXPECT_EQ(parsed.objective, CiObjective::kFixed);
    EXPECT_EQ(parsed.fixed_weight, options.fixed_weight);
  }
}

TEST(ParseCiOptionsTest, RejectsOtherValuesQuotingThem) {
  for (const std::string text : {"", "Trace", "log_det", "det", "0", "1", "1.5", "-0.5", "0.5x",
                                 " 0.5", "nan", "inf", "abc"}) {
    try {
      ParseCiOptions(text);
      ADD_FAILURE() << "accepted \"" << text << "\"";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("\"" + text + "\""));
      EXPECT_THAT(e.what(), HasSubstr("trace"));
      EXPECT_THAT(e.what(), HasSubstr("logdet"));
      EXPECT_THAT(e.what(), HasSubstr("(0, 1)"));
    }
  }
}

}  // namespace
}  // namespace dclipse::consensus
