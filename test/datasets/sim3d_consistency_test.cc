// The 3D simulator's data and sim3d_models' models agree: a single-robot EKF
// of robot 2 of the paper's experiment (filters::Ekf, ImuModel::Propagate on
// its IMU samples, updates with its anchor ranges and its altimeter) is
// consistent over Monte Carlo trials of 30 s: the pose NEES (9 dof), averaged
// over time and over the trials and at the last step, is inside the
// two-sided 99% chi-square bounds for the trial count.
//
//   - On the Gaussian core (no outliers, no gate): the data are exactly what
//     the models assume. DCLIPSE_SIM3D_EKF_TRIALS trials (50 in the default
//     run, more in the montecarlo one).
//   - With the default outliers and the EKF's 99% NIS gate: the outliers are
//     gated. The gate itself raises the NEES by ~5% (it drops the largest
//     innovations, which are the ones that would correct a large error), and
//     in about 0.3% of the trials an early outlier that passes the gate makes
//     the filter reject the good ranges that follow (lost lock; measured 3 of
//     1000): at most one such trial of 20 is accepted, and counted.
#include <chrono>
#include <iostream>
#include <variant>

#include <gtest/gtest.h>

#include "datasets/sim3d.h"
#include "datasets/sim3d_models.h"
#include "filters/chi_square.h"
#include "filters/ekf.h"

#ifndef DCLIPSE_SIM3D_EKF_TRIALS
#define DCLIPSE_SIM3D_EKF_TRIALS 50
#endif

namespace dclipse::datasets {
namespace {

constexpr int kRobot = 2;
// A trial whose time-averaged pose NEES exceeds this has lost lock (a
// consistent one's is 1 +- 0.3).
constexpr double kLostLockNees = 10.0;

struct EkfTrialResult {
  double average_nees = 0.0;  // time average of the pose NEES / 9
  double final_nees = 0.0;    // at the last step, / 9
  long outliers = 0;          // anchor ranges with an error >= outlier_min_m
  long outliers_applied = 0;  // of them, not gated
  long gated = 0;
};

double PoseNees(const filters::Ekf& ekf, const filters::ImuState& truth) {
  const Eigen::Matrix<double, 9, 1> e =
      lie::SE23::Minus(truth.pose, ekf.state().Get<lie::SE23>(ImuPoseKey(kRobot)));
  const Eigen::Matrix<double, 9, 9> p = ekf.covariance().topLeftCorner<9, 9>();
  return e.dot(p.ldlt().solve(e)) / 9.0;
}

bool IsOutlier(const Sim3dConfig& config, const filters::ImuState& truth,
               const AnchorRange& range) {
  const Eigen::Vector3d tag =
      truth.pose.block<3, 1>(0, 4) +
      truth.pose.topLeftCorner<3, 3>() * config.tag_lever_arms[kRobot - 1][range.tag];
  return range.range - (tag - config.anchors[range.anchor]).norm() >=
         config.anchor_range_noise.outlier_min_m;
}

EkfTrialResult RunEkf(const Sim3dConfig& config, const filters::EkfOptions& options,
                      int trial_index) {
  const Sim3dTrial trial = Simulate(config, 2024, trial_index);
  const filters::ImuModel model = MakeImuModel(config);
  const filters::Belief belief = MakeInitialBelief(trial, {kRobot});
  filters::Ekf ekf(belief.mean, belief.covariance, 0.0, options);
  filters::Propagation propagation;
  EkfTrialResult result;
  int steps = 0;
  for (const Sim3dEvent& event : trial.events) {
    if (const auto* imu = std::get_if<ImuSample>(&event.data); imu && imu->robot == kRobot) {
      model.Propagate(ekf.state(), kRobot, imu->input(), imu->dt, &propagation);
      EXPECT_TRUE(ekf.Predict(propagation, event.time));
      result.final_nees = PoseNees(ekf, trial.Truth(kRobot, event.time));
      result.average_nees += result.final_nees;
      ++steps;
    } else if (const auto* range = std::get_if<AnchorRange>(&event.data);
               range && range->robot == kRobot) {
      const bool outlier = IsOutlier(config, trial.Truth(kRobot, event.time), *range);
      const filters::UpdateStatus status =
          ekf.Update(MakeRangeFactor(*range, config), event.time).status;
      result.outliers += outlier;
      result.outliers_applied += outlier && status == filters::UpdateStatus::kApplied;
      result.gated += status == filters::UpdateStatus::kGated;
    } else if (const auto* reading = std::get_if<AltimeterReading>(&event.data);
               reading && reading->robot == kRobot) {
      ekf.Update(MakeAltitudeFactor(*reading, config), event.time);
    }
  }
  result.average_nees /= steps;
  return result;
}

// Sums over the trials (NEES over those that kept lock, then averaged).
struct MonteCarloResult {
  int trials = 0;  // that kept lock
  int lost_lock = 0;
  EkfTrialResult total;
};

MonteCarloResult RunTrials(const Sim3dConfig& config, const filters::EkfOptions& options,
                           int trials, const char* what) {
  const auto start = std::chrono::steady_clock::now();
  MonteCarloResult mc;
  EkfTrialResult& sum = mc.total;
  for (int m = 0; m < trials; ++m) {
    const EkfTrialResult r = RunEkf(config, options, m);
    sum.outliers += r.outliers;
    sum.outliers_applied += r.outliers_applied;
    sum.gated += r.gated;
    if (r.average_nees > kLostLockNees) {
      ++mc.lost_lock;
      continue;
    }
    ++mc.trials;
    sum.average_nees += r.average_nees;
    sum.final_nees += r.final_nees;
  }
  sum.average_nees /= mc.trials;
  sum.final_nees /= mc.trials;
  const filters::NeesBounds bounds = filters::AverageNeesBounds(mc.trials, 9);
  std::cout << what << ": robot 2's EKF over " << trials << " trials of " << config.duration_s
            << " s: pose NEES " << sum.average_nees << " (time average), " << sum.final_nees
            << " (last step), bounds [" << bounds.lower << ", " << bounds.upper << "] for "
            << mc.trials << " trials; " << mc.lost_lock << " lost lock; " << sum.outliers
            << " outliers, " << sum.outliers_applied << " applied, " << sum.gated
            << " ranges gated; "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s\n";
  EXPECT_GT(sum.average_nees, bounds.lower);
  EXPECT_LT(sum.average_nees, bounds.upper);
  EXPECT_GT(sum.final_nees, bounds.lower);
  EXPECT_LT(sum.final_nees, bounds.upper);
  return mc;
}

TEST(Sim3dConsistencyTest, SingleRobotEkfIsConsistentOnTheGaussianCore) {
  Sim3dConfig config = Scenario3d("miluv_0b");
  config.anchor_range_noise.outlier_fraction = 0.0;
  filters::EkfOptions options;
  options.default_gate_probability = 1.0;  // no gate
  const MonteCarloResult r =
      RunTrials(config, options, DCLIPSE_SIM3D_EKF_TRIALS, "Gaussian core, no gate");
  EXPECT_EQ(r.lost_lock, 0);
}

TEST(Sim3dConsistencyTest, TheNisGateRejectsTheOutliers) {
  const Sim3dConfig config = Scenario3d("miluv_0b");
  const MonteCarloResult r = RunTrials(config, filters::EkfOptions{}, 20, "outliers, 99% gate");
  EXPECT_LE(r.lost_lock, 1);
  EXPECT_GT(r.total.outliers, 200);
  EXPECT_LE(r.total.outliers_applied, r.total.outliers / 100);
  EXPECT_GE(r.total.gated, r.total.outliers - r.total.outliers_applied);
}

}  // namespace
}  // namespace dclipse::datasets
