// CentralizedBatch's initializer (experiments/centralized.h): which
// measurements its thinning lets through, and that its period only moves
// the Gauss-Newton solve's start: the batch's estimates with the ranges
// fused at every instant, at 10 Hz and at 1 Hz agree to well below the
// estimates' errors, and they do differ, which shows that the period is
// honoured.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iostream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "datasets/sim2d.h"
#include "experiments/centralized.h"
#include "experiments/metrics.h"
#include "experiments/simulated_trial.h"
#include "experiments/trial.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"

namespace dclipse::experiments {
namespace {

using internal::InitializerThinning;

factors::InterRobotRange<lie::SE2> Range(int i, int j) {
  return factors::InterRobotRange<lie::SE2>(lie::BlockKey{i, 0, 0}, lie::BlockKey{j, 0, 0}, 1.0,
                                            0.01);
}

TEST(InitializerThinningTest, FusesEachRobotPairsStreamOncePerPeriod) {
  InitializerThinning thinning(3, 0.1);
  std::vector<double> fused;
  // 50 Hz epochs from 0.02 s: 0.02 k is not exact in binary.
  for (int k = 1; k <= 25; ++k) {
    const double t = 0.02 * k;
    // Every measurement of the stream at an instant shares the verdict.
    const bool first = thinning.Fuses(Range(1, 2), t);
    EXPECT_EQ(thinning.Fuses(Range(1, 2), t), first) << t;
    EXPECT_EQ(thinning.Fuses(Range(2, 1), t), first) << t << ": (2, 1) is (1, 2)'s stream";
    if (first) fused.push_back(t);
  }
  // The first, then the first of each period on the grid 0.1 k (where S1's
  // GPS is), not 0.1 s after the last.
  const std::vector<double> expected = {0.02, 0.1, 0.2, 0.3, 0.4, 0.5};
  ASSERT_EQ(fused.size(), expected.size());
  for (size_t f = 0; f < fused.size(); ++f) EXPECT_NEAR(fused[f], expected[f], 1e-12);
}

TEST(InitializerThinningTest, StreamsOfOtherPairsAndRobotsDoNotStarve) {
  InitializerThinning thinning(3, 0.1);
  // A TDMA schedule: pairs (1, 2) and (1, 3) take turns every 0.05 s, so that
  // a stream by type alone would fuse (1, 2) only.
  int fused_12 = 0;
  int fused_13 = 0;
  int fused_gps = 0;
  const factors::GlobalPosition<lie::SE2> gps(lie::BlockKey{2, 0, 0}, Eigen::Vector2d::Zero(),
                                              Eigen::Matrix2d::Identity());
  for (int k = 0; k < 40; ++k) {
    const double t = 0.05 * k;
    if (k % 2 == 0) {
      fused_12 += thinning.Fuses(Range(1, 2), t) ? 1 : 0;
    } else {
      fused_13 += thinning.Fuses(Range(3, 1), t) ? 1 : 0;
    }
    fused_gps += thinning.Fuses(gps, t) ? 1 : 0;  // one robot's: always
  }
  EXPECT_EQ(fused_12, 20);  // each pair's stream is at 10 Hz already
  EXPECT_EQ(fused_13, 20);
  EXPECT_EQ(fused_gps, 40);
}

TEST(InitializerThinningTest, PeriodZeroAndUnknownRobotsFuseEverything) {
  InitializerThinning every(3, 0.0);
  InitializerThinning thinned(3, 1.0);
  for (int k = 0; k < 10; ++k) {
    EXPECT_TRUE(every.Fuses(Range(1, 2), 0.01 * k));
    EXPECT_TRUE(thinned.Fuses(Range(1, 4), 0.01 * k)) << "robot 4 of 3: the EKF's to refuse";
  }
  EXPECT_THROW(InitializerThinning(3, -1.0), std::invalid_argument);
}

TEST(CentralizedBatchTest, TheInitializersPeriodOnlyMovesTheStart) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", 3);
  config.duration_s = 10.0;
  const std::unique_ptr<Trial> trial = SimulatedTrials(config, 5)(0);
  const std::vector<double> times = EvaluationTimes(config.duration_s, 100.0, 10.0);
  const filters::BatchOptions gated = CentralizedBatch::Gated(0.9999);
  const EstimatorOutput every = CentralizedBatch(gated, 0.0).Run(*trial, times);
  for (double period : {CentralizedBatch::kInitializerPeriodS, 1.0}) {
    const EstimatorOutput thinned = CentralizedBatch(gated, period).Run(*trial, times);
    EXPECT_EQ(thinned.rejected, every.rejected) << "period " << period;
    ASSERT_EQ(thinned.beliefs.size(), every.beliefs.size());
    double mean_moved = 0.0;
    double covariance_moved = 0.0;  // relative to the largest entry
    for (size_t b = 0; b < every.beliefs.size(); ++b) {
      ASSERT_EQ(thinned.beliefs[b].mean.size(), times.size());
      for (size_t k = 0; k < times.size(); ++k) {
        mean_moved = std::max(mean_moved,
                              PoseDistance(thinned.beliefs[b].mean[k], every.beliefs[b].mean[k]));
        const Eigen::MatrixXd& p = every.beliefs[b].covariance[k];
        covariance_moved = std::max(
            covariance_moved,
            (thinned.beliefs[b].covariance[k] - p).cwiseAbs().maxCoeff() / p.cwiseAbs().maxCoeff());
      }
    }
    std::cout << "period " << period << " s: the means moved by up to " << mean_moved
              << ", the covariances by up to " << covariance_moved << " relative\n";
    // The solves stop where a step would lower the cost by less than 1e-12 of
    // it (about 3,500 here: 6,000 ranges and 300 GPS fixes), which leaves the
    // solution free to move by up to sqrt(2e-12 * 3,500) = 8e-5 standard
    // deviations along its least constrained direction, about 3e-7 m at the
    // estimates' 4 mm; measured: up to 1.9e-7.
    EXPECT_GT(mean_moved, 0.0) << "period " << period << ": the start did not move";
    EXPECT_LT(mean_moved, 1e-6) << "period " << period;
    EXPECT_LT(covariance_moved, 1e-6) << "period " << period;
  }
}

TEST(CentralizedBatchTest, RejectsABadInitializerPeriod) {
  for (double period :
       {-0.1, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(CentralizedBatch(CentralizedBatch::Gated(0.9999), period), std::invalid_argument)
        << period;
  }
}

}  // namespace
}  // namespace dclipse::experiments
