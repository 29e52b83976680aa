// The centralized EKF's joint update of each instant's measurements
// (--centralized_update=joint) against the sequential one on the same S1
// trials: consistent, and within 3% of it in accuracy and NEES for every
// robot (it differs at second order: the sequential update relinearizes
// after every range). The default run: N = 9 (an all-pairs ranging epoch of
// 144 ranges on a 27-dimensional state), 40 trials of 10 s; with the label
// montecarlo: N = 33 (2,112 ranges on 99 dimensions), 50 trials of 30 s.
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/centralized.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"
#include "filters/chi_square.h"
#include "test/experiments/simulated_study.h"

#ifndef DCLIPSE_JOINT_ROBOTS
#define DCLIPSE_JOINT_ROBOTS 9
#endif
#ifndef DCLIPSE_JOINT_TRIALS
#define DCLIPSE_JOINT_TRIALS 40
#endif
#ifndef DCLIPSE_JOINT_DURATION_S
#define DCLIPSE_JOINT_DURATION_S 10.0
#endif

namespace dclipse::experiments {
namespace {

TEST(CentralizedJointUpdateTest, IsConsistentAndAgreesWithTheSequentialUpdate) {
  constexpr int kTrials = DCLIPSE_JOINT_TRIALS;
  constexpr int kRobots = DCLIPSE_JOINT_ROBOTS;
  datasets::Sim2dConfig config = datasets::Scenario("S1", kRobots);
  config.duration_s = DCLIPSE_JOINT_DURATION_S;
  const StudyOptions options = SimulatedStudy(config, 7, kTrials);
  // One study each: a study's estimators have names of their own.
  const auto run = [&](CentralizedUpdate update) {
    std::vector<std::unique_ptr<Estimator>> estimators;
    estimators.push_back(std::make_unique<CentralizedEkf>(filters::EkfOptions{}, update));
    return RunStudy(options, estimators).estimators.at(0);
  };
  const EstimatorSummary in_turn = run(CentralizedUpdate::kSequential);
  const EstimatorSummary at_once = run(CentralizedUpdate::kJoint);
  const filters::NeesBounds bounds = filters::AverageNeesBounds(kTrials, 3);
  const auto& sequential = in_turn.estimates;
  const auto& joint = at_once.estimates;
  ASSERT_EQ(joint.size(), static_cast<size_t>(kRobots));
  for (size_t r = 0; r < joint.size(); ++r) {
    EXPECT_GT(joint[r].nees, bounds.lower) << "robot " << r + 1;
    EXPECT_LT(joint[r].nees, bounds.upper) << "robot " << r + 1;
    EXPECT_NEAR(joint[r].nees, sequential[r].nees, 0.03 * sequential[r].nees) << "robot " << r + 1;
    EXPECT_NEAR(joint[r].position_armse_m, sequential[r].position_armse_m,
                0.03 * sequential[r].position_armse_m)
        << "robot " << r + 1;
  }
  // The same ranges are gated, give or take the ones near the threshold.
  const long gated_sequential = in_turn.rejected.at("inter_robot_range/gated");
  const long gated_joint = at_once.rejected.at("inter_robot_range/gated");
  EXPECT_NEAR(gated_joint, gated_sequential, 0.01 * gated_sequential);
}

}  // namespace
}  // namespace dclipse::experiments
