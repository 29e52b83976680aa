// The sliding-window agent (consensus/window_estimator.h) against the
// estimators it must reduce to, and its consistency:
//   - one node and one Gauss-Newton iteration is the proposed EKF (the
//     EKF/one-step-GN equivalence), consensus included;
//   - a window as long as the trial, without consensus, is the batch of the
//     robot's own measurements;
//   - NEES of every (observer, target) pair within the 99% bounds on S1 and
//     on the 3D scenario, but for the 3D estimates of robot 1, which the
//     consensus makes conservative: never overconfident, and the EKF's.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <variant>

#include <gtest/gtest.h>

#include "datasets/sim3d.h"
#include "experiments/centralized.h"
#include "experiments/distributed.h"
#include "experiments/results.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"
#include "filters/chi_square.h"
#include "test/experiments/simulated_study.h"

// The default run on reduced trial counts; the `montecarlo` build of this
// file (window_montecarlo_test) on 100 trials of 30 s.
#ifndef DCLIPSE_WINDOW_TRIALS
#define DCLIPSE_WINDOW_TRIALS 20
#define DCLIPSE_WINDOW_DURATION_S 10.0
#define DCLIPSE_WINDOW_TEAM_SIZES 3
#define DCLIPSE_WINDOW_3D_TRIALS 10
#define DCLIPSE_WINDOW_3D_DURATION_S 5.0
#endif

namespace dclipse::experiments {
namespace {

std::unique_ptr<Estimator> Window(consensus::WindowOptions window, filters::EkfOptions ekf = {}) {
  return DistributedEstimator::Make("proposed_window", consensus::CiOptions{}, ekf, {}, {},
                                    TransportKind::kBus, window);
}

// The largest differences of two estimators' beliefs over every pair and
// time: of the means (the tangent norm) and of the covariances (relative
// to the largest entry).
struct Gap {
  double mean = 0.0;
  double covariance = 0.0;
};

Gap Compare(const EstimatorOutput& a, const EstimatorOutput& b) {
  Gap gap;
  EXPECT_EQ(a.beliefs.size(), b.beliefs.size());
  for (size_t k = 0; k < a.beliefs.size() && k < b.beliefs.size(); ++k) {
    const TrackedBelief& x = a.beliefs[k];
    const TrackedBelief& y = b.beliefs[k];
    EXPECT_EQ(x.observer, y.observer);
    EXPECT_EQ(x.target, y.target);
    for (size_t t = 0; t < x.mean.size(); ++t) {
      const auto& p = std::get<lie::GroupValue<lie::SE2>>(x.mean[t]).element;
      const auto& q = std::get<lie::GroupValue<lie::SE2>>(y.mean[t]).element;
      gap.mean = std::max(gap.mean, lie::SE2::Minus(p, q).norm());
      gap.covariance =
          std::max(gap.covariance, (x.covariance[t] - y.covariance[t]).cwiseAbs().maxCoeff() /
                                       x.covariance[t].cwiseAbs().maxCoeff());
    }
  }
  return gap;
}

// One node and one Gauss-Newton iteration on the prior and a node's
// measurements is the EKF's update with them at once; the EKF updates with
// one after the other, relinearizing in between, which differs at second
// order when a node has several. Without the gates (the EKF tests each
// measurement against the belief after the one before, the window all of a
// node's against the belief before them).
EstimatorOutput RunOneNodeWindowAndEkf(const datasets::Sim2dConfig& config, Gap* gap) {
  const std::unique_ptr<Trial> trial = SimulatedTrials(config, 7)(0);
  const std::vector<double> times = EvaluationTimes(config.duration_s, 100.0, 10.0);
  filters::EkfOptions ungated;
  ungated.default_gate_probability = 1.0;
  const auto ekf = DistributedEstimator::Make("proposed", consensus::CiOptions{}, ungated);
  const EstimatorOutput filtered = ekf->Run(*trial, times);
  const EstimatorOutput windowed = Window({1, 50.0, 1}, ungated)->Run(*trial, times);
  *gap = Compare(filtered, windowed);
  EXPECT_EQ(filtered.communication.exchanges, windowed.communication.exchanges);
  EXPECT_GT(filtered.communication.exchanges, 0);
  return windowed;
}

TEST(SlidingWindowTrialTest, OneNodeAndOneIterationIsTheProposedEkf) {
  // Two robots, one range per ranging epoch, no GPS: one measurement per
  // node, consensus on every exchange slot.
  datasets::Sim2dConfig config = datasets::Scenario("S1", 2);
  config.duration_s = 3.0;
  config.range_pattern = datasets::RangePattern::kTagPairInTurn;
  config.gps_robots.clear();
  Gap gap;
  RunOneNodeWindowAndEkf(config, &gap);
  std::cout << "one measurement per node: window vs EKF: mean " << gap.mean << ", covariance "
            << gap.covariance << "\n";
  EXPECT_LT(gap.mean, 1e-6);
  EXPECT_LT(gap.covariance, 1e-6);
}

TEST(SlidingWindowTrialTest, OneNodeWithSeveralMeasurementsDiffersFromTheEkfAtSecondOrder) {
  for (const datasets::RangePattern pattern :
       {datasets::RangePattern::kTagPairInTurn, datasets::RangePattern::kAllPairs}) {
    datasets::Sim2dConfig config = datasets::Scenario("S1", 3);
    config.duration_s = 3.0;
    config.range_pattern = pattern;
    Gap gap;
    RunOneNodeWindowAndEkf(config, &gap);
    std::cout << datasets::ToString(pattern) << ": window vs EKF: mean " << gap.mean
              << " m, covariance " << gap.covariance << "\n";
    // Far below the estimates' own uncertainty (position sigma ~ 1 cm).
    EXPECT_LT(gap.mean, 1e-3);
    EXPECT_LT(gap.covariance, 1e-2);
    EXPECT_GT(gap.mean, 1e-9);  // not the same arithmetic
  }
}

// Robot 1 of a trial alone: its inputs and the measurements of its own
// blocks (GPS), no team, no exchanges.
class OwnMeasurements final : public Trial {
 public:
  explicit OwnMeasurements(std::unique_ptr<Trial> team) : team_(std::move(team)) {}
  int num_robots() const override { return 1; }
  consensus::TeamModels robot_models() const override { return {team_->robot_models()[0]}; }
  std::vector<std::pair<int, int>> edges() const override { return {}; }
  filters::Belief InitialBelief(const std::vector<int>& robots) const override {
    return team_->InitialBelief(robots);
  }
  lie::BlockValue TruePose(int robot, double t) const override { return team_->TruePose(robot, t); }
  void ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const override {
    team_->ForEachEvent([&](const TeamEvent& event) {
      if (const auto* input = std::get_if<RobotInput>(&event.data)) {
        if (input->robot == 1) visit(event);
      } else if (const auto* measurement = std::get_if<RobotMeasurement>(&event.data)) {
        for (const factors::BlockSpec& block : measurement->factor->blocks()) {
          if (block.key.robot != 1) return;
        }
        visit({event.time, RobotMeasurement{measurement->factor, {1}}});
      }
    });
  }

 private:
  std::unique_ptr<Trial> team_;
};

TEST(SlidingWindowTrialTest, AWindowAsLongAsTheTrialIsTheBatchAtItsEnd) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", 2);
  config.duration_s = 4.0;
  const OwnMeasurements trial(SimulatedTrials(config, 3)(0));
  // At the GPS times, where the batch and the window have their nodes.
  const std::vector<double> times = EvaluationTimes(config.duration_s, 100.0, config.gps_rate_hz);
  filters::EkfOptions ungated;
  ungated.default_gate_probability = 1.0;
  const EstimatorOutput windowed = Window({100000, 50.0, 50}, ungated)->Run(trial, times);
  const EstimatorOutput batch = CentralizedBatch(CentralizedBatch::Gated(1.0)).Run(trial, times);
  ASSERT_EQ(windowed.beliefs.size(), 1u);
  ASSERT_EQ(batch.beliefs.size(), 1u);
  const auto& w = std::get<lie::GroupValue<lie::SE2>>(windowed.beliefs[0].mean.back()).element;
  const auto& b = std::get<lie::GroupValue<lie::SE2>>(batch.beliefs[0].mean.back()).element;
  const Eigen::MatrixXd& pw = windowed.beliefs[0].covariance.back();
  const Eigen::MatrixXd& pb = batch.beliefs[0].covariance.back();
  std::cout << "window vs batch at t = " << times.back() << ": mean "
            << lie::SE2::Minus(w, b).norm() << ", covariance "
            << (pw - pb).cwiseAbs().maxCoeff() / pb.cwiseAbs().maxCoeff() << "\n";
  EXPECT_LT(lie::SE2::Minus(w, b).norm(), 1e-6);
  EXPECT_LT((pw - pb).cwiseAbs().maxCoeff(), 1e-6 * pb.cwiseAbs().maxCoeff());
  // Before the end the window is a filter: the batch has smoothed with
  // later fixes.
  const auto& w0 =
      std::get<lie::GroupValue<lie::SE2>>(windowed.beliefs[0].mean[times.size() / 2]).element;
  const auto& b0 =
      std::get<lie::GroupValue<lie::SE2>>(batch.beliefs[0].mean[times.size() / 2]).element;
  EXPECT_GT(lie::SE2::Minus(w0, b0).norm(), 1e-6);
}

// Every (observer, target) NEES of proposed_window within the 99% bounds,
// with the EKF's beside it in the report; for the targets in
// `conservative_targets`, whose estimates the consensus itself makes
// conservative, below the upper bound and the EKF's to 5%.
void ExpectConsistent(const std::string& scenario, StudyOptions options, int pose_dof,
                      const std::vector<int>& conservative_targets = {}) {
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(std::make_unique<CentralizedEkf>());
  estimators.push_back(DistributedEstimator::Make("proposed", consensus::CiOptions{}, {}));
  estimators.push_back(Window({10, 50.0, 10}));
  const StudyResult result = RunStudy(options, estimators);
  std::ostringstream report;
  PrintReport(result, report);
  std::cout << scenario << ", " << options.trials << " trials\n" << report.str();
  const filters::NeesBounds bounds = filters::AverageNeesBounds(options.trials, pose_dof);
  const EstimatorSummary& ekf = FindEstimator(result, "proposed");
  const EstimatorSummary& window = FindEstimator(result, "proposed_window");
  ASSERT_EQ(ekf.estimates.size(), window.estimates.size());
  for (size_t k = 0; k < window.estimates.size(); ++k) {
    const EstimateSummary& e = window.estimates[k];
    const std::string pair = scenario + ", observer " + std::to_string(e.observer) + ", target " +
                             std::to_string(e.target);
    EXPECT_LT(e.nees, bounds.upper) << pair;
    if (std::count(conservative_targets.begin(), conservative_targets.end(), e.target) > 0) {
      EXPECT_NEAR(e.nees, ekf.estimates[k].nees, 0.05 * ekf.estimates[k].nees) << pair;
    } else {
      EXPECT_GT(e.nees, bounds.lower) << pair;
    }
  }
}

TEST(SlidingWindowTrialTest, IsConsistentOnS1) {
  for (int num_robots : {DCLIPSE_WINDOW_TEAM_SIZES}) {
    datasets::Sim2dConfig config = datasets::Scenario("S1", num_robots);
    config.duration_s = DCLIPSE_WINDOW_DURATION_S;
    const StudyOptions options = SimulatedStudy(config, 11, DCLIPSE_WINDOW_TRIALS, 0, 10.0);
    ExpectConsistent("S1, N = " + std::to_string(num_robots), options, 3);
  }
}

TEST(SlidingWindowTrialTest, IsConsistentOnThe3dScenario) {
  datasets::Sim3dConfig config = datasets::Scenario3d("miluv_0b");
  config.duration_s = DCLIPSE_WINDOW_3D_DURATION_S;
  StudyOptions options;
  options.make_trial = SimulatedTrials(config, 13);
  options.eval_times =
      EvaluationTimes(config.duration_s, config.imu_rate_hz, config.inter_robot_range_rate_hz);
  options.trials = DCLIPSE_WINDOW_3D_TRIALS;
  // Robot 1 sees no anchor: its global information comes through
  // covariance intersection alone, which is conservative (the EKF's NEES of
  // it is 0.76-0.80 over 100 trials of 30 s; experiment3d_test).
  ExpectConsistent("3D (miluv_0b)", options, 9, /*conservative_targets=*/{1});
}

}  // namespace
}  // namespace dclipse::experiments
