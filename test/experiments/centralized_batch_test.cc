// CentralizedBatch's initializer (experiments/centralized.h): its EKF's
// fusion period only moves the Gauss-Newton solve's start, so the batch's
// estimates with the ranges fused at every instant, at 10 Hz and at 1 Hz
// agree to its convergence tolerance; and they do differ, which shows that
// the period is honoured.
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/sim2d.h"
#include "experiments/centralized.h"
#include "experiments/metrics.h"
#include "experiments/simulated_trial.h"
#include "experiments/trial.h"

namespace dclipse::experiments {
namespace {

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
