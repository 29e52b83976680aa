// The metrics on hand-computed cases.
#include "experiments/metrics.h"

#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "lie/lie.h"

namespace dclipse::experiments {
namespace {

TEST(MetricsTest, NeesOfAKnownError) {
  // e = [1, 2], Sigma = diag(1, 4): e^T Sigma^-1 e = 1 + 1 = 2, NEES = 2 / 2.
  const Eigen::Vector2d e(1.0, 2.0);
  const Eigen::Matrix2d sigma = Eigen::Vector2d(1.0, 4.0).asDiagonal();
  EXPECT_DOUBLE_EQ(MahalanobisSquared(e, sigma), 2.0);
  NeesAccumulator nees;
  nees.Add(e, sigma);
  nees.Add(Eigen::Vector2d::Zero(), sigma);
  EXPECT_DOUBLE_EQ(nees.Nees(), 2.0 / (2 * 2));
  EXPECT_THROW(MahalanobisSquared(e, -sigma), std::invalid_argument);
}

TEST(MetricsTest, PoseErrorIsTruthMinusEstimateInTheGroupOfThePose) {
  // X_true = X_hat Exp(xi) for a known xi: the error is xi (right perturbation).
  Eigen::Matrix<double, 9, 1> xi;
  xi << 0.1, -0.2, 0.3, 1.0, 2.0, -1.0, 0.5, -0.4, 0.3;
  const lie::SE23::Element estimate = lie::SE23::Exp(0.7 * Eigen::Matrix<double, 9, 1>::Ones());
  const lie::BlockValue truth = lie::GroupValue<lie::SE23>{estimate * lie::SE23::Exp(xi)};
  EXPECT_LT((PoseError(truth, lie::GroupValue<lie::SE23>{estimate}) - xi).norm(), 1e-12);
  EXPECT_THROW(PoseError(truth, lie::GroupValue<lie::SE2>{lie::SE2::Identity()}),
               std::invalid_argument);
}

TEST(MetricsTest, PoseComponentsFollowTheTangentOrdering) {
  const PoseComponents& se2 = ComponentsOf(lie::GroupKind::kSE2);
  EXPECT_EQ(se2.attitude.offset, 0);
  EXPECT_EQ(se2.attitude.size, 1);
  EXPECT_EQ(se2.position.offset, 1);
  EXPECT_EQ(se2.velocity.size, 0);
  const PoseComponents& se23 = ComponentsOf(lie::GroupKind::kSE23);
  EXPECT_EQ(se23.velocity.offset, 3);
  EXPECT_EQ(se23.position.offset, 6);
  EXPECT_EQ(se23.names.size(), 9u);
  EXPECT_EQ(se23.names[8], "z");
  EXPECT_THROW(ComponentsOf(lie::GroupKind::kEuclidean), std::invalid_argument);
}

TEST(MetricsTest, BuresOfCommutingCovariances) {
  // Commuting (diagonal) covariances: Bures^2 = sum (sqrt(a_i) - sqrt(b_i))^2.
  const Eigen::Matrix3d a = Eigen::Vector3d(1.0, 4.0, 9.0).asDiagonal();
  const Eigen::Matrix3d b = Eigen::Vector3d(4.0, 4.0, 1.0).asDiagonal();
  EXPECT_NEAR(Bures(a, b), std::sqrt(1.0 + 0.0 + 4.0), 1e-12);
  EXPECT_NEAR(Bures(b, a), std::sqrt(5.0), 1e-12);
  // The same rotated: still commuting.
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_NEAR(Bures(r * a * r.transpose(), r * b * r.transpose()), std::sqrt(5.0), 1e-12);
}

// A reference's square root computed once serves every estimate measured
// against it: the same number, to the bit, in fixed size (3 x 3) or not.
TEST(MetricsTest, BuresWithTheReferencesRootIsBures) {
  for (const int n : {2, 3, 6}) {
    SCOPED_TRACE(n);
    const Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n), b = Eigen::MatrixXd::Random(n, n);
    const Eigen::MatrixXd x = a * a.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd y = b * b.transpose() + 0.2 * Eigen::MatrixXd::Identity(n, n);
    EXPECT_EQ(Bures(x, y, SqrtPsd(y)), Bures(x, y));
    EXPECT_NEAR((SqrtPsd(y) * SqrtPsd(y) - y).norm(), 0.0, 1e-14 * y.norm());
    EXPECT_NEAR(Bures(x, y), Bures(y, x), 1e-12);
  }
}

TEST(MetricsTest, W2OfIdenticalDistributionsIsZero) {
  Eigen::Matrix3d s;
  s << 2.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 0.5;
  const Eigen::MatrixXd root = SqrtPsd(s);
  const lie::SE2::Element mu = lie::SE2::Make(0.4, Eigen::Vector2d(1.0, -2.0));
  const lie::BlockValue at_mu = lie::GroupValue<lie::SE2>{mu};
  const Wasserstein2Parts w = Wasserstein2(at_mu, at_mu, s, s, root);
  EXPECT_EQ(w.mean, 0.0);
  EXPECT_NEAR(w.covariance, 0.0, 1e-7);  // sqrt of a rounding-level difference
  // Moved by 3 and 4 m along the pose's own axes: |mu_x (-) mu_y| = 5.
  const lie::BlockValue moved =
      lie::GroupValue<lie::SE2>{mu * lie::SE2::Make(0.0, Eigen::Vector2d(3.0, 4.0))};
  const Wasserstein2Parts shifted = Wasserstein2(moved, at_mu, s, s, root);
  EXPECT_NEAR(shifted.mean, 5.0, 1e-14);
  EXPECT_NEAR(shifted.Total(), 5.0, 1e-9);
  EXPECT_THROW(Wasserstein2(at_mu, lie::GroupValue<lie::SE3>{lie::SE3::Identity()}, s, s, root),
               std::invalid_argument);
}

TEST(MetricsTest, BuresOfScalarsIsDifferenceOfStdDevs) {
  EXPECT_NEAR(Bures(Eigen::MatrixXd::Constant(1, 1, 0.25), Eigen::MatrixXd::Constant(1, 1, 4.0)),
              1.5, 1e-14);
}

TEST(MetricsTest, ArmseOverTrialsAndTime) {
  ArmseAccumulator armse(2);
  // Step 0: errors [3, 4] and [0, 0]: mean of e^T e / n = (25/2 + 0) / 2.
  armse.Add(0, Eigen::Vector2d(3.0, 4.0));
  armse.Add(0, Eigen::Vector2d(0.0, 0.0));
  armse.Add(1, Eigen::Vector2d(1.0, 1.0));
  EXPECT_DOUBLE_EQ(armse.Armse(0), std::sqrt(25.0 / 4.0));
  EXPECT_DOUBLE_EQ(armse.Armse(1), 1.0);
  EXPECT_DOUBLE_EQ(armse.TimeAverage(), (2.5 + 1.0) / 2.0);
  EXPECT_THROW(armse.Add(2, Eigen::Vector2d::Zero()), std::out_of_range);
}

// The allocation-free paths (metrics.cc's stack storage, views in place) against the
// heap copies they stand for, to the bit: the study's summaries must not
// depend on which one computed them.
bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

template <class G>
void ExpectPoseDistanceIsTheErrorsNorm(std::mt19937_64& rng) {
  for (int trial = 0; trial < 200; ++trial) {
    const lie::BlockValue x = lie::GroupValue<G>{G::Random(rng)};
    const lie::BlockValue y = lie::GroupValue<G>{G::Random(rng)};
    const double heap = PoseError(x, y).norm();
    EXPECT_TRUE(SameBits(PoseDistance(x, y), heap)) << G::kName << " trial " << trial;
  }
}

TEST(MetricsTest, AllocationFreePathsGiveTheHeapCopiesBits) {
  std::mt19937_64 rng(7);
  ExpectPoseDistanceIsTheErrorsNorm<lie::SE2>(rng);
  ExpectPoseDistanceIsTheErrorsNorm<lie::SE3>(rng);
  ExpectPoseDistanceIsTheErrorsNorm<lie::SE23>(rng);
  EXPECT_THROW(PoseDistance(lie::GroupValue<lie::SE2>{lie::SE2::Identity()},
                            lie::GroupValue<lie::SE3>{lie::SE3::Identity()}),
               std::invalid_argument);

  std::normal_distribution<double> normal;
  for (int n = 1; n <= 10; ++n) {  // 10: past the stack copies' size
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::MatrixXd root = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
      const Eigen::MatrixXd sigma = root * root.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
      const Eigen::VectorXd e = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(rng); });
      const double heap = Eigen::LLT<Eigen::MatrixXd>(sigma).matrixL().solve(e).squaredNorm();
      EXPECT_TRUE(SameBits(MahalanobisSquared(e, sigma), heap)) << "n = " << n;

      // A segment read in place, against the squared norm of its heap copy.
      ArmseAccumulator of_segment(1);
      const Eigen::VectorXd longer =
          Eigen::VectorXd::NullaryExpr(n + 1, [&] { return normal(rng); });
      of_segment.Add(0, longer.tail(n));
      const double copied = std::sqrt(Eigen::VectorXd(longer.tail(n)).squaredNorm() / n);
      EXPECT_TRUE(SameBits(of_segment.Armse(0), copied)) << "n = " << n;
    }
  }
}

}  // namespace
}  // namespace dclipse::experiments
