// The paper's experiment on the 3D simulator (miluv_0b: three quadrotors,
// edges (1,2), (1,3), robots 2 and 3 ranging to six anchors, robot 1 only
// to the others; MILUV-like UWB errors with outliers; the proposed method
// with the fixed CI weight 0.5 of the paper's experiments): the centralized
// EKF is consistent, the proposed method is never overconfident and closer
// to the centralized estimate than the SoTA, passive listening keeps every
// robot's estimate of robot 1 consistent at 2 Hz consensus, and outliers
// are gated and counted.
#include <cmath>
#include <iostream>
#include <sstream>

#include <gtest/gtest.h>

#include "consensus/ci.h"
#include "datasets/sim3d.h"
#include "experiments/centralized.h"
#include "experiments/estimators.h"
#include "experiments/results.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"
#include "filters/chi_square.h"

// The default run: 100 trials of 10 s (the batch: 30); the `montecarlo`
// build of this file (experiment3d_montecarlo_test): 200 trials of 30 s.
#ifndef DCLIPSE_3D_TRIALS
#define DCLIPSE_3D_TRIALS 100
#define DCLIPSE_3D_BATCH_TRIALS 30
#define DCLIPSE_3D_DURATION_S 10.0
#endif

namespace dclipse::experiments {
namespace {

constexpr int kTrials = DCLIPSE_3D_TRIALS;
constexpr double kDuration = DCLIPSE_3D_DURATION_S;
constexpr int kPoseDof = 9;  // SE_2(3)

// The centralized EKF and the named estimators ("batch", distributed ones
// with the paper's experimental w = 0.5) on the same trials.
StudyResult Run3d(double comm_rate_hz, const std::vector<std::string>& names,
                  int trials = kTrials) {
  datasets::Sim3dConfig config = datasets::Scenario3d("miluv_0b", comm_rate_hz);
  config.duration_s = kDuration;
  StudyOptions options;
  options.make_trial = SimulatedTrials(config, 11);
  options.eval_times =
      EvaluationTimes(kDuration, config.imu_rate_hz, config.inter_robot_range_rate_hz);
  options.trials = trials;
  EstimatorSettings settings;
  settings.ci = consensus::ParseCiOptions("0.5");  // the paper's experiments
  std::vector<std::string> all = {"centralized"};
  all.insert(all.end(), names.begin(), names.end());
  const std::vector<std::unique_ptr<Estimator>> estimators = MakeEstimators(all, settings);
  StudyResult result = RunStudy(options, estimators);
  std::ostringstream report;
  PrintReport(result, report);
  std::cout << "miluv_0b at " << comm_rate_hz << " Hz, " << trials << " trials of " << kDuration
            << " s\n"
            << report.str();
  return result;
}

std::string Pair(const EstimateSummary& e) {
  return "observer " + std::to_string(e.observer) + ", target " + std::to_string(e.target);
}

void ExpectCentralizedEkfConsistent(const StudyResult& result, const filters::NeesBounds& bounds) {
  for (const EstimateSummary& e : FindEstimator(result, "centralized").estimates) {
    EXPECT_GT(e.nees, bounds.lower) << Pair(e);
    EXPECT_LT(e.nees, bounds.upper) << Pair(e);
  }
}

// The NIS gate drops the outliers (about 3% of the ranges, all above
// 0.5 m) and counts them: at least 80% of the outliers' count, at most the
// outliers and 2% of the rest.
void ExpectOutliersGated(const StudyResult& result) {
  const datasets::Sim3dConfig config = datasets::Scenario3d("miluv_0b");
  // Every tag pair of every ranging pair at each epoch; one stream per
  // (anchor robot, tag, anchor).
  const double tag_pairs = 4.0 * config.ranging_pairs.size();
  const double streams = 2.0 * config.anchor_robots.size() * config.anchors.size();
  const double inter = tag_pairs * config.inter_robot_range_rate_hz * kDuration * kTrials;
  const double anchor = streams * config.anchor_range_rate_hz * kDuration * kTrials;
  const double share = config.inter_robot_range_noise.outlier_fraction;
  const auto& rejected = FindEstimator(result, "centralized").rejected;
  EXPECT_GT(rejected.at("inter_robot_range/gated"), 0.8 * share * inter);
  EXPECT_LT(rejected.at("inter_robot_range/gated"), (share + 0.02) * inter);
  EXPECT_GT(rejected.at("range_to_anchor/gated"), 0.8 * share * anchor);
  EXPECT_LT(rejected.at("range_to_anchor/gated"), (share + 0.02) * anchor);
}

// At the paper's 3 Hz: the centralized EKF is consistent on data with
// outliers, which its gate drops and counts. Covariance intersection with
// w = 0.5 is conservative (robot 1, which sees no anchor, gets its global
// information through it alone): the proposed method's NEES stays below
// the upper bound for every pair, and its estimates of robot 1 are closer
// to the centralized ones, and more accurate, than the SoTA's.
TEST(Experiment3dTest, At3HzProposedIsNeverOverconfidentAndCloserToCentralizedThanSota) {
  const StudyResult result = Run3d(3.0, {"proposed", "sota"});
  const filters::NeesBounds bounds = filters::AverageNeesBounds(kTrials, kPoseDof);
  ExpectCentralizedEkfConsistent(result, bounds);
  ExpectOutliersGated(result);
  const EstimatorSummary& proposed = FindEstimator(result, "proposed");
  const EstimatorSummary& sota = FindEstimator(result, "sota");
  ASSERT_EQ(proposed.estimates.size(), sota.estimates.size());
  for (size_t k = 0; k < proposed.estimates.size(); ++k) {
    const EstimateSummary& p = proposed.estimates[k];
    const EstimateSummary& s = sota.estimates[k];
    ASSERT_EQ(Pair(p), Pair(s));
    std::cout << Pair(p) << ": NEES proposed " << p.nees << ", SoTA " << s.nees << "; 99% bounds ["
              << bounds.lower << ", " << bounds.upper << "]\n";
    EXPECT_LT(p.nees, bounds.upper) << Pair(p);
    if (p.target == 1) {
      EXPECT_LT(*p.w2_mean, *s.w2_mean) << Pair(p);
      EXPECT_LT(*p.w2_cov, *s.w2_cov) << Pair(p);
      EXPECT_LT(p.position_armse_m, s.position_armse_m) << Pair(p);
    }
  }
}

// At 2 Hz consensus (on MILUV's data the paper saw every distributed
// estimate diverge without passive listening): with it, every robot's
// estimate of robot 1 is never overconfident, and its neighbours' estimates
// of it are more accurate than without.
TEST(Experiment3dTest, At2HzPassiveListeningKeepsRobot1Consistent) {
  const StudyResult result = Run3d(2.0, {"proposed", "proposed_no_passive"});
  const filters::NeesBounds bounds = filters::AverageNeesBounds(kTrials, kPoseDof);
  ExpectCentralizedEkfConsistent(result, bounds);
  const EstimatorSummary& with = FindEstimator(result, "proposed");
  const EstimatorSummary& without = FindEstimator(result, "proposed_no_passive");
  for (size_t k = 0; k < with.estimates.size(); ++k) {
    const EstimateSummary& p = with.estimates[k];
    const EstimateSummary& q = without.estimates[k];
    if (p.target != 1) continue;
    std::cout << Pair(p) << ": NEES with passive listening " << p.nees << ", without " << q.nees
              << "; position aRMSE " << p.position_armse_m << " m, without " << q.position_armse_m
              << " m\n";
    EXPECT_LT(p.nees, bounds.upper) << Pair(p);
    if (p.observer != 1) {
      EXPECT_LT(p.position_armse_m, q.position_armse_m) << Pair(p);
    }
  }
}

// The batch (MAP over whole trajectories, IMU RMIs with bias correction and
// the bias random walk) is at least as accurate as the EKF in position, the
// part the ranges observe, and not overconfident.
TEST(Experiment3dTest, BatchIsAtLeastAsAccurateAsTheEkf) {
  constexpr int kBatchTrials = DCLIPSE_3D_BATCH_TRIALS;
  const StudyResult result = Run3d(3.0, {"batch"}, kBatchTrials);
  const filters::NeesBounds bounds = filters::AverageNeesBounds(kBatchTrials, kPoseDof);
  for (const BatchVsFilterRow& row : BatchVsFilter(result)) {
    EXPECT_LE(row.batch->position_armse_m, row.centralized->position_armse_m)
        << "robot " << row.robot;
    EXPECT_LT(row.batch->nees, bounds.upper) << "robot " << row.robot;
  }
}

}  // namespace
}  // namespace dclipse::experiments
