// The EKF against the textbook Kalman filter on linear-Gaussian problems
// (Euclidean blocks, where the on-manifold filter must reduce to it), plus
// gating, bad input and block management.
#include "filters/ekf.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "factors/inter_robot_range.h"
#include "lie/se2.h"
#include "test/filters/linear_factor.h"

namespace dclipse::filters {
namespace {

using lie::BlockKey;
using lie::EuclideanX;
using testing::LinearFactor;
using testing::RandomMatrix;
using testing::RandomSpd;

// Blocks (1,0) of size 2, (2,0) of size 3, (3,0) of size 4.
Ekf MakeFilter(std::mt19937& rng) {
  lie::CompositeState x;
  x.Add<EuclideanX>({1, 0}, RandomMatrix(2, 1, rng));
  x.Add<EuclideanX>({2, 0}, RandomMatrix(3, 1, rng));
  x.Add<EuclideanX>({3, 0}, RandomMatrix(4, 1, rng));
  return Ekf(x, RandomSpd(9, rng), 0.0);
}

// The Euclidean blocks stacked into one vector.
Eigen::VectorXd Stacked(const lie::CompositeState& x) {
  Eigen::VectorXd v(x.Dim());
  for (const auto& b : x.blocks()) v.segment(b.offset, b.dim) = x.Get<EuclideanX>(b.key);
  return v;
}

TEST(EkfTest, SparseUpdateEqualsTextbookKalmanUpdate) {
  std::mt19937 rng(1);
  Ekf ekf = MakeFilter(rng);
  const Eigen::VectorXd x0 = Stacked(ekf.state());
  const Eigen::MatrixXd p0 = ekf.covariance();
  // A factor on blocks 3 and 1 (in that order), 2 residuals.
  const Eigen::MatrixXd h3 = RandomMatrix(2, 4, rng), h1 = RandomMatrix(2, 2, rng);
  const Eigen::MatrixXd r = RandomSpd(2, rng);
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(2, 9);
  h.block(0, 5, 2, 4) = h3;
  h.block(0, 0, 2, 2) = h1;
  const Eigen::VectorXd y = h * x0 + 0.3 * RandomMatrix(2, 1, rng);
  const LinearFactor factor({{3, 0}, {1, 0}}, {h3, h1}, y, r);

  const UpdateResult result = ekf.Update(factor, 0.0);
  ASSERT_EQ(result.status, UpdateStatus::kApplied) << result.reason;

  const Eigen::MatrixXd s = h * p0 * h.transpose() + r;
  const Eigen::MatrixXd k = p0 * h.transpose() * s.inverse();
  EXPECT_LT((Stacked(ekf.state()) - (x0 + k * (y - h * x0))).norm(), 1e-12);
  EXPECT_LT((ekf.covariance() - (p0 - k * h * p0)).norm(), 1e-12);
  EXPECT_NEAR(result.nis, (y - h * x0).dot(s.inverse() * (y - h * x0)), 1e-10);
  EXPECT_EQ(ekf.covariance(), ekf.covariance().transpose());
}

TEST(EkfTest, PredictEqualsTextbookPropagation) {
  std::mt19937 rng(2);
  Ekf ekf = MakeFilter(rng);
  const Eigen::VectorXd x0 = Stacked(ekf.state());
  const Eigen::MatrixXd p0 = ekf.covariance();
  // Propagate blocks 3 and 1 jointly (non-contiguous in the state).
  const Eigen::MatrixXd a = RandomMatrix(6, 6, rng);
  const Eigen::MatrixXd q = RandomSpd(6, rng);
  const Eigen::VectorXd new3 = RandomMatrix(4, 1, rng), new1 = RandomMatrix(2, 1, rng);
  Propagation prop{{{3, 0}, {1, 0}},
                   {lie::GroupValue<EuclideanX>{new3}, lie::GroupValue<EuclideanX>{new1}},
                   a,
                   q};
  ASSERT_TRUE(ekf.Predict(prop, 0.5));
  EXPECT_EQ(ekf.time(), 0.5);

  // Dense F over the state order (1: 0-1, 2: 2-4, 3: 5-8) with the
  // propagation order (3 then 1).
  const std::vector<int> idx = {5, 6, 7, 8, 0, 1};
  Eigen::MatrixXd f = Eigen::MatrixXd::Identity(9, 9), g = Eigen::MatrixXd::Zero(9, 6);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) f(idx[i], idx[j]) = a(i, j);
    g(idx[i], i) = 1.0;
  }
  EXPECT_LT((ekf.covariance() - (f * p0 * f.transpose() + g * q * g.transpose())).norm(), 1e-12);
  EXPECT_EQ(ekf.state().Get<EuclideanX>({3, 0}), new3);
  EXPECT_EQ(ekf.state().Get<EuclideanX>({2, 0}), x0.segment(2, 3));
}

TEST(EkfTest, PredictOfContiguousBlocksEqualsTextbookPropagation) {
  std::mt19937 rng(7);
  Ekf ekf = MakeFilter(rng);
  const Eigen::MatrixXd p0 = ekf.covariance();
  // Blocks 2 and 3 are adjacent (indices 2..8).
  const Eigen::MatrixXd a = RandomMatrix(7, 7, rng);
  const Eigen::MatrixXd q = RandomSpd(7, rng);
  Propagation prop{{{2, 0}, {3, 0}},
                   {lie::GroupValue<EuclideanX>{RandomMatrix(3, 1, rng)},
                    lie::GroupValue<EuclideanX>{RandomMatrix(4, 1, rng)}},
                   a,
                   q};
  ASSERT_TRUE(ekf.Predict(prop, 0.1));
  Eigen::MatrixXd f = Eigen::MatrixXd::Identity(9, 9), g = Eigen::MatrixXd::Zero(9, 7);
  f.block(2, 2, 7, 7) = a;
  g.bottomRows(7).setIdentity();
  EXPECT_LT((ekf.covariance() - (f * p0 * f.transpose() + g * q * g.transpose())).norm(), 1e-12);
}

// A whose rows are the identity's in some places (an IMU's biases, or any
// block a propagation carries unchanged): the filter leaves those rows out of
// its products, which must not change the result, wherever they are.
TEST(EkfTest, PredictWithIdentityRowsEqualsTextbookPropagation) {
  std::mt19937 rng(8);
  const std::vector<std::vector<int>> identity_rows = {
      {}, {0}, {6}, {4, 5, 6}, {0, 1, 2}, {1, 3, 5}, {0, 1, 2, 3, 4, 5, 6}};
  for (const bool contiguous : {true, false}) {
    for (const std::vector<int>& rows : identity_rows) {
      Ekf ekf = MakeFilter(rng);
      const Eigen::MatrixXd p0 = ekf.covariance();
      // Blocks 2 and 3 (indices 2..8), or 3 and 1 (5..8, then 0..1) padded
      // to 7 with block 2's first index out of the way: 3 then 2 is not
      // contiguous in state order either.
      const std::vector<BlockKey> keys = contiguous ? std::vector<BlockKey>{{2, 0}, {3, 0}}
                                                    : std::vector<BlockKey>{{3, 0}, {2, 0}};
      const std::vector<int> idx = contiguous ? std::vector<int>{2, 3, 4, 5, 6, 7, 8}
                                              : std::vector<int>{5, 6, 7, 8, 2, 3, 4};
      Eigen::MatrixXd a = RandomMatrix(7, 7, rng);
      a.block(0, 4, 3, 3).setZero();  // a zero block, as in a pose's Jacobian
      for (int r : rows) a.row(r) = Eigen::MatrixXd::Identity(7, 7).row(r);
      const Eigen::MatrixXd q = RandomSpd(7, rng);
      Propagation prop{keys,
                       {lie::GroupValue<EuclideanX>{RandomMatrix(contiguous ? 3 : 4, 1, rng)},
                        lie::GroupValue<EuclideanX>{RandomMatrix(contiguous ? 4 : 3, 1, rng)}},
                       a,
                       q};
      ASSERT_TRUE(ekf.Predict(prop, 0.1));
      Eigen::MatrixXd f = Eigen::MatrixXd::Identity(9, 9), g = Eigen::MatrixXd::Zero(9, 7);
      for (int i = 0; i < 7; ++i) {
        for (int j = 0; j < 7; ++j) f(idx[i], idx[j]) = a(i, j);
        g(idx[i], i) = 1.0;
      }
      const Eigen::MatrixXd expected = f * p0 * f.transpose() + g * q * g.transpose();
      EXPECT_LT((ekf.covariance() - expected).norm(), 1e-12 * expected.norm())
          << (contiguous ? "contiguous" : "scattered") << ", " << rows.size() << " identity rows";
      EXPECT_EQ(ekf.covariance(), ekf.covariance().transpose());
    }
  }
}

// A process noise that is not symmetric to 1e-9 or has a negative diagonal
// entry, and a non-finite Jacobian, are rejected and counted; a noise
// asymmetric only by rounding is accepted, and P stays exactly symmetric.
TEST(EkfTest, PredictRejectsBadNoiseAndJacobian) {
  std::mt19937 rng(9);
  Ekf ekf = MakeFilter(rng);
  const Eigen::MatrixXd q = RandomSpd(3, rng);
  const auto propagation = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& noise) {
    return Propagation{{{2, 0}}, {lie::GroupValue<EuclideanX>{Eigen::Vector3d::Zero()}}, a, noise};
  };
  const Eigen::MatrixXd a = RandomMatrix(3, 3, rng);
  ASSERT_TRUE(ekf.Predict(propagation(a, q), 0.1));
  const Eigen::MatrixXd p_before = ekf.covariance();

  Eigen::MatrixXd asymmetric = q;
  asymmetric(0, 2) += 1e-6 * q.norm();
  EXPECT_FALSE(ekf.Predict(propagation(a, asymmetric), 0.2));
  Eigen::MatrixXd negative = q;
  negative(1, 1) = -1e-3;
  EXPECT_FALSE(ekf.Predict(propagation(a, negative), 0.2));
  EXPECT_EQ(ekf.stats().rejected.at("propagation/bad_noise"), 2);
  Eigen::MatrixXd bad_a = a;
  bad_a(2, 1) = INFINITY;
  EXPECT_FALSE(ekf.Predict(propagation(bad_a, q), 0.2));
  EXPECT_EQ(ekf.stats().rejected.at("propagation/non_finite"), 1);
  EXPECT_EQ(ekf.covariance(), p_before);

  Eigen::MatrixXd rounded = q;
  rounded(2, 0) = std::nextafter(q(2, 0), INFINITY);
  ASSERT_TRUE(ekf.Predict(propagation(a, rounded), 0.3));
  EXPECT_EQ(ekf.covariance(), ekf.covariance().transpose());
}

TEST(EkfTest, GateRejectsOutlierAndCountsIt) {
  std::mt19937 rng(3);
  Ekf ekf = MakeFilter(rng);
  const lie::CompositeState before = ekf.state();
  const Eigen::MatrixXd h = RandomMatrix(1, 3, rng);
  const Eigen::VectorXd y = h * before.Get<EuclideanX>({2, 0}) + Eigen::VectorXd::Constant(1, 1e3);
  const LinearFactor factor({{2, 0}}, {h}, y, Eigen::MatrixXd::Identity(1, 1));
  const UpdateResult result = ekf.Update(factor, 0.0);
  EXPECT_EQ(result.status, UpdateStatus::kGated);
  EXPECT_GT(result.nis, 6.63);
  EXPECT_EQ(ekf.stats().rejected.at("linear/gated"), 1);
  EXPECT_EQ(ekf.state().Minus(before).norm(), 0.0);
  // With the gate off the same update is applied.
  EkfOptions options;
  options.gate_probability["linear"] = 1.0;
  Ekf ungated(before, ekf.covariance(), 0.0, options);
  EXPECT_EQ(ungated.Update(factor, 0.0).status, UpdateStatus::kApplied);
}

// The gate's threshold is the factor type's at the update's size, whichever
// size the filter met first: an NIS of 8 is beyond the 0.99 quantile with 1
// degree of freedom (6.63) and within that with 2 (9.21).
TEST(EkfTest, GateThresholdIsTheTypesAtTheUpdatesSize) {
  std::mt19937 rng(5);
  Ekf ekf = MakeFilter(rng);
  // r = -y, S = I: NIS 8 with m residuals.
  const auto nis_of_8 = [](int m) {
    return LinearFactor({{2, 0}}, {Eigen::MatrixXd::Zero(m, 3)},
                        Eigen::VectorXd::Constant(m, std::sqrt(8.0 / m)),
                        Eigen::MatrixXd::Identity(m, m));
  };
  for (int round = 0; round < 2; ++round) {
    const UpdateResult scalar = ekf.Update(nis_of_8(1), 0.0);
    EXPECT_EQ(scalar.status, UpdateStatus::kGated);
    EXPECT_NEAR(scalar.nis, 8.0, 1e-12);
    const UpdateResult pair = ekf.Update(nis_of_8(2), 0.0);
    EXPECT_EQ(pair.status, UpdateStatus::kApplied);
    EXPECT_NEAR(pair.nis, 8.0, 1e-12);
  }
  EXPECT_EQ(ekf.stats().rejected.at("linear/gated"), 2);
}

TEST(EkfTest, BadInputIsRejectedCountedAndNotApplied) {
  std::mt19937 rng(4);
  Ekf ekf = MakeFilter(rng);
  Propagation prop{{{2, 0}},
                   {lie::GroupValue<EuclideanX>{Eigen::Vector3d::Zero()}},
                   Eigen::MatrixXd::Identity(3, 3),
                   Eigen::MatrixXd::Identity(3, 3)};
  ASSERT_TRUE(ekf.Predict(prop, 1.0));
  const lie::CompositeState before = ekf.state();
  const Eigen::MatrixXd p_before = ekf.covariance();
  const Eigen::MatrixXd h = RandomMatrix(1, 3, rng);

  // Older than the filter.
  const LinearFactor ok({{2, 0}}, {h}, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  EXPECT_EQ(ekf.Update(ok, 0.5).status, UpdateStatus::kRejected);
  EXPECT_EQ(ekf.stats().rejected.at("linear/older_than_filter"), 1);
  // Non-finite measurement.
  const LinearFactor nan({{2, 0}}, {h}, Eigen::VectorXd::Constant(1, std::nan("")),
                         Eigen::MatrixXd::Identity(1, 1));
  EXPECT_EQ(ekf.Update(nan, 1.0).status, UpdateStatus::kRejected);
  EXPECT_EQ(ekf.stats().rejected.at("linear/non_finite_measurement"), 1);
  // Non-finite Jacobian.
  const LinearFactor inf({{2, 0}}, {Eigen::MatrixXd::Constant(1, 3, INFINITY)},
                         Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  EXPECT_EQ(ekf.Update(inf, 1.0).status, UpdateStatus::kRejected);
  // Non-PD noise never gets that far: the noise model refuses it.
  EXPECT_THROW(
      LinearFactor({{2, 0}}, {h}, Eigen::VectorXd::Zero(1), -Eigen::MatrixXd::Identity(1, 1)),
      std::invalid_argument);
  // A propagation older than the filter, or with non-finite noise.
  EXPECT_FALSE(ekf.Predict(prop, 0.2));
  prop.noise(0, 0) = NAN;
  EXPECT_FALSE(ekf.Predict(prop, 2.0));
  EXPECT_EQ(ekf.stats().rejected.at("propagation/non_finite"), 1);
  // A block the state lacks is a programming error.
  const LinearFactor unknown({{7, 0}}, {h}, Eigen::VectorXd::Zero(1),
                             Eigen::MatrixXd::Identity(1, 1));
  EXPECT_THROW(ekf.Update(unknown, 1.0), std::invalid_argument);

  EXPECT_EQ(ekf.state().Minus(before).norm(), 0.0);
  EXPECT_EQ(ekf.covariance(), p_before);
  EXPECT_EQ(ekf.time(), 1.0);
}

// Three linear factors of 1, 2 and 3 residuals over the blocks of
// MakeFilter, the measurements near H x0 (the returned H stacks them, in
// the filter's tangent order).
struct LinearEpoch {
  std::vector<LinearFactor> factors;
  Eigen::MatrixXd h;
  Eigen::VectorXd y;
  Eigen::MatrixXd r;
  std::vector<const factors::Factor*> Pointers() const {
    std::vector<const factors::Factor*> pointers;
    for (const LinearFactor& factor : factors) pointers.push_back(&factor);
    return pointers;
  }
};

LinearEpoch MakeLinearEpoch(const Eigen::VectorXd& x0, std::mt19937& rng) {
  LinearEpoch epoch;
  epoch.h = Eigen::MatrixXd::Zero(6, 9);
  epoch.r = Eigen::MatrixXd::Zero(6, 6);
  epoch.y.resize(6);
  const std::vector<std::vector<BlockKey>> keys = {{{2, 0}}, {{3, 0}, {1, 0}}, {{1, 0}, {2, 0}}};
  const auto offset = [](const BlockKey& key) { return std::vector<int>{0, 0, 2, 5}[key.robot]; };
  const auto size = [](const BlockKey& key) { return key.robot + 1; };
  for (int f = 0, row = 0; f < 3; row += f + 1, ++f) {
    const int m = f + 1;
    std::vector<Eigen::MatrixXd> blocks;
    for (const BlockKey& key : keys[f]) {
      blocks.push_back(RandomMatrix(m, size(key), rng));
      epoch.h.block(row, offset(key), m, size(key)) = blocks.back();
    }
    const Eigen::MatrixXd r = RandomSpd(m, rng);
    epoch.r.block(row, row, m, m) = r;
    const Eigen::VectorXd y = epoch.h.middleRows(row, m) * x0 + 0.3 * RandomMatrix(m, 1, rng);
    epoch.y.segment(row, m) = y;
    epoch.factors.emplace_back(keys[f], blocks, y, r);
  }
  return epoch;
}

// On linear measurements the joint update is the textbook Kalman update
// with the stacked measurement, and equals the updates in turn.
TEST(EkfTest, JointUpdateEqualsTextbookStackedKalmanUpdate) {
  std::mt19937 rng(11);
  EkfOptions no_gate;
  no_gate.default_gate_probability = 1.0;
  const Ekf start = MakeFilter(rng);
  Ekf joint(start.state(), start.covariance(), 0.0, no_gate);
  Ekf in_turn = joint;
  const Eigen::VectorXd x0 = Stacked(joint.state());
  const Eigen::MatrixXd p0 = joint.covariance();
  const LinearEpoch epoch = MakeLinearEpoch(x0, rng);

  const std::vector<UpdateResult> results = joint.UpdateJointly(epoch.Pointers(), 0.0);
  ASSERT_EQ(results.size(), 3u);
  for (const UpdateResult& result : results) {
    EXPECT_EQ(result.status, UpdateStatus::kApplied) << result.reason;
  }
  EXPECT_EQ(joint.stats().updates_applied, 3);

  const Eigen::MatrixXd& h = epoch.h;
  const Eigen::MatrixXd s = h * p0 * h.transpose() + epoch.r;
  const Eigen::MatrixXd k = p0 * h.transpose() * s.inverse();
  EXPECT_LT((Stacked(joint.state()) - (x0 + k * (epoch.y - h * x0))).norm(), 1e-12);
  EXPECT_LT((joint.covariance() - (p0 - k * h * p0)).norm(), 1e-12);
  EXPECT_EQ(joint.covariance(), joint.covariance().transpose());

  for (const LinearFactor& factor : epoch.factors) in_turn.Update(factor, 0.0);
  EXPECT_LT((Stacked(joint.state()) - Stacked(in_turn.state())).norm(), 1e-12);
  EXPECT_LT((joint.covariance() - in_turn.covariance()).norm(), 1e-12);
}

// Each factor's NIS is that of an update with it alone on the prior.
TEST(EkfTest, JointUpdateGatesEachFactorAgainstThePrior) {
  std::mt19937 rng(12);
  const Ekf start = MakeFilter(rng);
  LinearEpoch epoch = MakeLinearEpoch(Stacked(start.state()), rng);
  Ekf joint = start;
  const std::vector<UpdateResult> results = joint.UpdateJointly(epoch.Pointers(), 0.0);
  for (size_t f = 0; f < epoch.factors.size(); ++f) {
    Ekf alone = start;
    EXPECT_NEAR(results[f].nis, alone.Update(epoch.factors[f], 0.0).nis, 1e-12);
  }
}

// One outlier and one bad measurement among good ones: both refused and
// counted as Update counts them, and the rest applied exactly as without
// them.
TEST(EkfTest, JointUpdateRefusesOutliersAndBadInputAndAppliesTheRest) {
  std::mt19937 rng(13);
  const Ekf start = MakeFilter(rng);
  const LinearEpoch epoch = MakeLinearEpoch(Stacked(start.state()), rng);
  const Eigen::MatrixXd h = RandomMatrix(1, 3, rng);
  const LinearFactor outlier(
      {{2, 0}}, {h}, h * start.state().Get<EuclideanX>({2, 0}) + Eigen::VectorXd::Ones(1) * 1e3,
      Eigen::MatrixXd::Identity(1, 1));
  const LinearFactor nan({{2, 0}}, {h}, Eigen::VectorXd::Constant(1, std::nan("")),
                         Eigen::MatrixXd::Identity(1, 1));
  // An outlier of two residuals (the gate's path through S's factorization).
  const Eigen::MatrixXd h2 = RandomMatrix(2, 2, rng);
  const LinearFactor outlier2(
      {{1, 0}}, {h2}, h2 * start.state().Get<EuclideanX>({1, 0}) + Eigen::Vector2d(1e3, -1e3),
      Eigen::MatrixXd::Identity(2, 2));
  std::vector<const factors::Factor*> with_bad = epoch.Pointers();
  with_bad.insert(with_bad.begin() + 1, &outlier);
  with_bad.push_back(&nan);
  with_bad.push_back(&outlier2);

  Ekf joint = start;
  const std::vector<UpdateResult> results = joint.UpdateJointly(with_bad, 0.0);
  EXPECT_EQ(results[1].status, UpdateStatus::kGated);
  EXPECT_EQ(results[4].status, UpdateStatus::kRejected);
  EXPECT_THAT(results[4].reason, ::testing::HasSubstr("non_finite_measurement"));
  EXPECT_EQ(results[5].status, UpdateStatus::kGated);
  EXPECT_EQ(joint.stats().rejected.at("linear/gated"), 2);
  EXPECT_EQ(joint.stats().rejected.at("linear/non_finite_measurement"), 1);
  EXPECT_EQ(joint.stats().updates_applied, 3);

  Ekf clean = start;
  clean.UpdateJointly(epoch.Pointers(), 0.0);
  EXPECT_EQ(joint.state().Minus(clean.state()).norm(), 0.0);
  EXPECT_EQ(joint.covariance(), clean.covariance());

  // Nothing passes: nothing changes. Too old: everything is refused.
  Ekf refused = start;
  ASSERT_TRUE(refused.Predict({{}, {}, Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 0)}, 1.0));
  const Eigen::MatrixXd p1 = refused.covariance();
  for (const UpdateResult& result : refused.UpdateJointly({&outlier, &nan}, 1.0)) {
    EXPECT_NE(result.status, UpdateStatus::kApplied);
  }
  for (const UpdateResult& result : refused.UpdateJointly(epoch.Pointers(), 0.5)) {
    EXPECT_THAT(result.reason, ::testing::HasSubstr("older_than_filter"));
  }
  EXPECT_EQ(refused.stats().rejected.at("linear/older_than_filter"), 3);
  EXPECT_EQ(refused.state().Minus(start.state()).norm(), 0.0);
  EXPECT_EQ(refused.covariance(), p1);
  EXPECT_TRUE(refused.UpdateJointly({}, 1.0).empty());
  // An applied joint update brings the filter to its time.
  EXPECT_EQ(refused.UpdateJointly(epoch.Pointers(), 2.5)[0].status, UpdateStatus::kApplied);
  EXPECT_EQ(refused.time(), 2.5);

  const LinearFactor unknown({{7, 0}}, {h}, Eigen::VectorXd::Zero(1),
                             Eigen::MatrixXd::Identity(1, 1));
  EXPECT_THROW(refused.UpdateJointly({&unknown}, 2.5), std::invalid_argument);
}

// On a nonlinear measurement alone (an SE(2) range), the joint update is
// Update: the information form of the same step.
TEST(EkfTest, JointUpdateOfOneNonlinearFactorEqualsUpdate) {
  std::mt19937 rng(14);
  lie::CompositeState x;
  for (int r = 1; r <= 3; ++r) x.Add<lie::SE2>({r, 0}, lie::SE2::Random(rng));
  const Ekf start(x, RandomSpd(9, rng) * 0.1, 0.0);
  const lie::SE2::Element& x1 = x.Get<lie::SE2>({1, 0});
  const lie::SE2::Element& x3 = x.Get<lie::SE2>({3, 0});
  const double range = (x1.topRightCorner<2, 1>() - x3.topRightCorner<2, 1>()).norm() + 0.05;
  const factors::InterRobotRange<lie::SE2> factor(
      {1, 0}, {3, 0}, range, 0.01, Eigen::Vector2d(0.2, 0.1), Eigen::Vector2d(-0.2, 0.1));
  Ekf joint = start, single = start;
  ASSERT_EQ(joint.UpdateJointly({&factor}, 0.0)[0].status, UpdateStatus::kApplied);
  ASSERT_EQ(single.Update(factor, 0.0).status, UpdateStatus::kApplied);
  EXPECT_LT(joint.state().Minus(single.state()).norm(), 1e-12);
  EXPECT_LT((joint.covariance() - single.covariance()).norm(), 1e-12);
  EXPECT_EQ(joint.covariance(), joint.covariance().transpose());

  // A ranging epoch (every tag pair of every robot pair, ranges 2 cm off):
  // the joint and the sequential updates differ at second order, a small
  // part of the correction either makes.
  const std::vector<Eigen::Vector2d> tags = {{0.2, 0.1}, {-0.2, 0.1}};
  std::vector<factors::InterRobotRange<lie::SE2>> ranges;
  for (int i = 1; i <= 3; ++i) {
    for (int j = i + 1; j <= 3; ++j) {
      const lie::SE2::Element& xi = x.Get<lie::SE2>({i, 0});
      const lie::SE2::Element& xj = x.Get<lie::SE2>({j, 0});
      for (const Eigen::Vector2d& a : tags) {
        for (const Eigen::Vector2d& b : tags) {
          const double d = ((xi.topRightCorner<2, 1>() + xi.topLeftCorner<2, 2>() * a) -
                            (xj.topRightCorner<2, 1>() + xj.topLeftCorner<2, 2>() * b))
                               .norm();
          ranges.emplace_back(lie::BlockKey{i, 0}, lie::BlockKey{j, 0}, d + 0.02, 0.01, a, b);
        }
      }
    }
  }
  EkfOptions no_gate;
  no_gate.default_gate_probability = 1.0;
  Ekf epoch_joint(x, start.covariance(), 0.0, no_gate), epoch_in_turn = epoch_joint;
  std::vector<const factors::Factor*> epoch;
  for (const auto& epoch_range : ranges) {
    epoch.push_back(&epoch_range);
    epoch_in_turn.Update(epoch_range, 0.0);
  }
  epoch_joint.UpdateJointly(epoch, 0.0);
  const double correction = epoch_in_turn.state().Minus(x).norm();
  EXPECT_GT(correction, 1e-3);
  EXPECT_LT(epoch_joint.state().Minus(epoch_in_turn.state()).norm(), 0.05 * correction);
  EXPECT_LT((epoch_joint.covariance() - epoch_in_turn.covariance()).norm(),
            0.05 * (epoch_in_turn.covariance() - start.covariance()).norm());
}

TEST(EkfTest, AddRemoveAndMarginals) {
  std::mt19937 rng(5);
  Ekf ekf = MakeFilter(rng);
  const Eigen::MatrixXd p0 = ekf.covariance();
  const Eigen::MatrixXd cross = 0.01 * RandomMatrix(9, 2, rng);
  ekf.AddBlock({4, 0}, lie::GroupValue<EuclideanX>{Eigen::Vector2d(1, 2)},
               Eigen::Matrix2d::Identity(), cross);
  EXPECT_EQ(ekf.state().Dim(), 11);
  const Belief m = ekf.Marginal({{4, 0}, {1, 0}});
  EXPECT_EQ(m.mean.Keys()[0], (BlockKey{4, 0}));
  EXPECT_EQ(Eigen::MatrixXd(m.covariance.block(2, 0, 2, 2)), Eigen::MatrixXd(cross.topRows(2)));
  ekf.RemoveBlock({4, 0});
  EXPECT_EQ(ekf.covariance(), p0);
  EXPECT_THROW(ekf.AddBlock({5, 0}, lie::GroupValue<EuclideanX>{Eigen::Vector2d(1, 2)},
                            -Eigen::Matrix2d::Identity()),
               std::invalid_argument);
  EXPECT_THROW(ekf.SetBelief(ekf.state(), -ekf.covariance()), std::invalid_argument);
}

// A covariance asymmetric within the tolerance is judged by the symmetric
// part that the filter stores, not by the lower triangle a Cholesky
// factorization reads: P(0, 1) and P(1, 0) are 1 +- a few 2^-33, exactly.
TEST(EkfTest, SetBeliefJudgesTheSymmetricPartItStores) {
  std::mt19937 rng(6);
  Ekf ekf = MakeFilter(rng);
  const double step = std::ldexp(1.0, -33);
  Eigen::MatrixXd p = Eigen::MatrixXd::Identity(9, 9);
  p(0, 1) = 1.0 + step;
  p(1, 0) = 1.0 - step;
  ASSERT_EQ(Eigen::LLT<Eigen::MatrixXd>(p).info(), Eigen::Success);
  try {
    ekf.SetBelief(ekf.state(), p);  // (P + P^T) / 2 is singular
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(),
                ::testing::HasSubstr("Ekf::SetBelief: covariance is not positive definite"));
  }
  p(0, 1) = 1.0 - 3.0 * step;
  p(1, 0) = 1.0 + step;
  ASSERT_NE(Eigen::LLT<Eigen::MatrixXd>(p).info(), Eigen::Success);
  ekf.SetBelief(ekf.state(), p);  // (P + P^T) / 2 is definite
  EXPECT_EQ(ekf.covariance()(1, 0), 1.0 - step);
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(ekf.covariance()).info(), Eigen::Success);
}

}  // namespace
}  // namespace dclipse::filters
