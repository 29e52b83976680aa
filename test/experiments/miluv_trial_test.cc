// MiluvTrial (experiments/miluv_trial.h): a MILUV experiment as the
// estimators see it. A simulated experiment exported in MILUV's layout gives
// the simulator's own events and truth; unsynchronized IMUs are cut at every
// event; the paper's set-up drops what it does not use and counts it; and the
// paper's experiment runs end to end through the files.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <tuple>

#include <gtest/gtest.h>

#include "consensus/ci.h"
#include "datasets/miluv.h"
#include "datasets/sim3d.h"
#include "experiments/centralized.h"
#include "experiments/estimators.h"
#include "experiments/miluv_trial.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"
#include "filters/chi_square.h"

namespace dclipse::experiments {
namespace {

datasets::Sim3dTrial SimulatedExperiment(double duration_s, double comm_rate_hz, std::uint64_t seed,
                                         int trial = 0) {
  datasets::Sim3dConfig config = datasets::Scenario3d("miluv_0b", comm_rate_hz);
  config.duration_s = duration_s;
  return datasets::Simulate(config, seed, trial);
}

MiluvTrialOptions OptionsAt(double comm_rate_hz) {
  MiluvTrialOptions options;
  options.comm_rate_hz = comm_rate_hz;
  return options;
}

// A measurement's residual at the truth of the reference trial, with its
// type and keys: what identifies it independently of the order of equal-time
// events.
using MeasurementKey =
    std::tuple<double, std::string, std::vector<lie::BlockKey>, std::vector<int>, double>;

MeasurementKey KeyOf(const TeamEvent& event, const Trial& truth_source) {
  const RobotMeasurement& m = std::get<RobotMeasurement>(event.data);
  std::vector<lie::SE23::Element> poses;
  std::vector<lie::BlockKey> keys;
  for (const factors::BlockSpec& block : m.factor->blocks()) {
    keys.push_back(block.key);
    poses.push_back(
        std::get<lie::GroupValue<lie::SE23>>(truth_source.TruePose(block.key.robot, event.time))
            .element);
  }
  std::vector<const double*> parameters;
  for (const lie::SE23::Element& pose : poses) parameters.push_back(pose.data());
  double residual = 0.0;
  EXPECT_TRUE(m.factor->Evaluate(parameters.data(), &residual, nullptr));
  return {event.time, m.factor->type(), keys, m.observers, residual};
}

struct Split {
  std::vector<TeamEvent> inputs;
  std::vector<MeasurementKey> measurements;
  std::vector<std::pair<double, long>> slots;
};

Split SplitEvents(const Trial& trial, const Trial& truth_source) {
  Split split;
  for (const TeamEvent& event : AllEvents(trial)) {
    if (std::holds_alternative<RobotInput>(event.data)) split.inputs.push_back(event);
    if (std::holds_alternative<RobotMeasurement>(event.data)) {
      split.measurements.push_back(KeyOf(event, truth_source));
    }
    if (const auto* slot = std::get_if<ExchangeSlot>(&event.data)) {
      split.slots.emplace_back(event.time, slot->index);
    }
  }
  std::sort(split.measurements.begin(), split.measurements.end());
  return split;
}

TEST(MiluvTrialTest, ASimulatedExperimentGivesTheSimulatorsEventsAndTruth) {
  const datasets::Sim3dTrial simulated = SimulatedExperiment(3.0, 4.0, 5);
  const Sim3dTeamTrial reference(simulated);
  const MiluvTrial trial(datasets::FromSimulation(simulated, "sim"), OptionsAt(4.0));
  EXPECT_TRUE(trial.dropped().empty());
  EXPECT_DOUBLE_EQ(trial.duration_s(), 3.0);

  const Split expected = SplitEvents(reference, reference);
  const Split actual = SplitEvents(trial, reference);
  ASSERT_EQ(actual.inputs.size(), expected.inputs.size());
  for (size_t k = 0; k < expected.inputs.size(); ++k) {
    const auto& a = std::get<RobotInput>(actual.inputs[k].data);
    const auto& e = std::get<RobotInput>(expected.inputs[k].data);
    ASSERT_EQ(actual.inputs[k].time, expected.inputs[k].time) << k;
    ASSERT_EQ(a.robot, e.robot) << k;
    ASSERT_EQ(a.u, e.u) << k;
    ASSERT_NEAR(a.dt, e.dt, 1e-12) << k;
  }
  ASSERT_EQ(actual.measurements.size(), expected.measurements.size());
  for (size_t k = 0; k < expected.measurements.size(); ++k) {
    const auto& [t, type, keys, observers, residual] = actual.measurements[k];
    EXPECT_EQ(t, std::get<0>(expected.measurements[k])) << k;
    EXPECT_EQ(type, std::get<1>(expected.measurements[k])) << k;
    EXPECT_EQ(keys, std::get<2>(expected.measurements[k])) << k;
    EXPECT_EQ(observers, std::get<3>(expected.measurements[k])) << k;
    EXPECT_NEAR(residual, std::get<4>(expected.measurements[k]), 1e-9) << k << " " << type;
  }
  EXPECT_EQ(actual.slots, expected.slots);

  // The truth: pose exactly as simulated, velocity from the motion capture's
  // central differences (the simulator's accelerations are below 10 m/s^2,
  // so over 2 x 5 ms they differ from the true velocity by well under 1 cm/s).
  for (int r = 1; r <= 3; ++r) {
    for (double t : trial.EvaluationTimes(4.0)) {
      const auto truth = std::get<lie::GroupValue<lie::SE23>>(trial.TruePose(r, t)).element;
      const auto simulated_truth = simulated.Truth(r, t).pose;
      EXPECT_LT((truth.topLeftCorner<3, 3>() - simulated_truth.topLeftCorner<3, 3>()).norm(), 1e-9);
      EXPECT_LT((truth.col(4) - simulated_truth.col(4)).norm(), 1e-12);
      EXPECT_LT((truth.col(3) - simulated_truth.col(3)).norm(), 1e-2) << r << " " << t;
    }
  }
}

// A hand-made experiment: two robots whose IMUs tick at 200 Hz with
// different phases, motion capture at 100 Hz, robot 1 without anchors.
datasets::MiluvExperiment HandMadeExperiment() {
  datasets::MiluvExperiment x;
  x.info = {"hand", 2, 1, 1, "c", "still"};
  x.anchors[0] = Eigen::Vector3d(0.0, 0.0, 2.0);
  for (int r = 1; r <= 2; ++r) {
    datasets::MiluvRobot robot;
    robot.id = r;
    robot.name = "ifo00" + std::to_string(r);
    robot.tags[10 * r] = Eigen::Vector3d(0.1 * r, 0.0, 0.0);
    robot.height_bias = 0.01 * r;
    robot.imu_config = {1e-3, 2e-3, 1e-5, 1e-4, 200.0};
    for (int k = 0; k < 40; ++k) {
      const double t = (r == 1 ? 0.004 : 0.001) + 0.005 * k;
      robot.imu.push_back({t, Eigen::Vector3d(0.01 * k, 0.0, r), Eigen::Vector3d(0.0, 0.0, 9.8)});
    }
    for (int k = 0; k <= 20; ++k) {
      robot.mocap.push_back(
          {0.01 * k, Eigen::Vector3d(r, 0.02 * k, 1.0),
           Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ()))});
    }
    robot.height.push_back({0.0111 * r, 1.0});
    x.robots.push_back(robot);
  }
  x.ranges.push_back({0.0072, 1.0, 10, 20, 0.1, std::nullopt, std::nullopt, {1, 2}});
  x.ranges.push_back({0.0123, 2.0, 20, 0, 0.1, std::nullopt, std::nullopt, {2}});
  x.ranges.push_back({0.0150, 2.0, 10, 0, 0.1, std::nullopt, std::nullopt, {1}});
  x.ranges.push_back({0.0170, 1.0, 20, 10, 0.1, std::nullopt, std::nullopt, {1}});
  return x;
}

TEST(MiluvTrialTest, EveryRobotsInputIsCutAtEveryEvent) {
  MiluvTrialOptions options;
  options.edges = {{1, 2}};
  options.anchor_robots = {2};
  options.comm_rate_hz = 100.0;
  options.duration_s = 0.15;
  const MiluvTrial trial(HandMadeExperiment(), options);
  std::map<int, double> block_time = {{1, 0.0}, {2, 0.0}};
  std::map<int, double> held = {{1, 0.0}, {2, 0.0}};
  int measurements = 0;
  for (const TeamEvent& event : AllEvents(trial)) {
    if (const auto* input = std::get_if<RobotInput>(&event.data)) {
      EXPECT_NEAR(event.time - input->dt, block_time[input->robot], 1e-12);
      EXPECT_GT(input->dt, 0.0);
      // The sample held is the first row at or after the input's end.
      const auto& imu = trial.experiment().robots[input->robot - 1].imu;
      const auto row = std::find_if(imu.begin(), imu.end(), [&](const auto& r) {
        return r.time >= event.time - consensus::kSameInstant;
      });
      ASSERT_NE(row, imu.end());
      EXPECT_EQ(input->u.head<3>(), row->gyro) << event.time;
      block_time[input->robot] = event.time;
      held[input->robot] += input->dt;
    } else {
      measurements += std::holds_alternative<RobotMeasurement>(event.data);
      for (int r = 1; r <= 2; ++r) EXPECT_EQ(block_time[r], event.time) << "robot " << r;
    }
  }
  EXPECT_NEAR(held[1], 0.15, 1e-12);
  EXPECT_NEAR(held[2], 0.15, 1e-12);
  // 2 heights, the inter-robot range, robot 2's anchor range and the
  // second inter-robot range; robot 1's anchor range is dropped.
  EXPECT_EQ(measurements, 5);
  EXPECT_EQ(trial.dropped().at("anchor range of a robot that ranges only to robots"), 1);
  EXPECT_EQ(trial.EvaluationTimes(100.0), (std::vector<double>{0.0, 0.0170}));
}

// Each robot has its own IMU's model (MILUV's px4_imu.yaml differ between
// robots): the zero RMI's bias block grows with each robot's random walks.
TEST(MiluvTrialTest, EachRobotHasItsOwnImusModel) {
  datasets::MiluvExperiment x = HandMadeExperiment();
  x.robots[1].imu_config.gyro_random_walk = 4e-5;
  x.robots[1].imu_config.accel_random_walk = 8e-4;
  MiluvTrialOptions options;
  options.edges = {{1, 2}};
  options.anchor_robots = {2};
  const MiluvTrial trial(x, options);
  const consensus::TeamModels models = trial.robot_models();
  ASSERT_EQ(models.size(), 2u);
  for (int r = 1; r <= 2; ++r) {
    const datasets::MiluvImuConfig& imu = x.robots[r - 1].imu_config;
    const Eigen::MatrixXd bias_block = std::get<factors::ImuRmi>(models[r - 1]->ZeroRmi(0.0, 2.0))
                                           .covariance.bottomRightCorner(6, 6);
    EXPECT_NEAR(bias_block(0, 0), 2.0 * imu.gyro_random_walk * imu.gyro_random_walk, 1e-15) << r;
    EXPECT_NEAR(bias_block(5, 5), 2.0 * imu.accel_random_walk * imu.accel_random_walk, 1e-15) << r;
  }
}

// Between motion-capture rows: the hand-made robots turn at 10 rad/s about
// z (0.1 rad per 0.01 s row) and move at 2 m/s along y, so the truth has
// exact values halfway.
TEST(MiluvTrialTest, TheTruthIsInterpolatedBetweenMotionCaptureRows) {
  MiluvTrialOptions options;
  options.edges = {{1, 2}};
  options.anchor_robots = {2};
  options.start_s = 0.02;
  const MiluvTrial trial(HandMadeExperiment(), options);
  const double t = 0.025;  // data time 0.045, between the rows at 0.04 and 0.05
  const auto truth = std::get<lie::GroupValue<lie::SE23>>(trial.TruePose(2, t)).element;
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(0.45, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((truth.topLeftCorner<3, 3>() - expected).norm(), 1e-12);
  EXPECT_LT((truth.col(4).head<3>() - Eigen::Vector3d(2.0, 0.09, 1.0)).norm(), 1e-12);
  EXPECT_LT((truth.col(3).head<3>() - Eigen::Vector3d(0.0, 2.0, 0.0)).norm(), 1e-9);
  // The trial starts at start_s: the initial belief is the truth there.
  const filters::Belief initial = trial.InitialBelief({2});
  const auto start = std::get<lie::GroupValue<lie::SE23>>(trial.TruePose(2, 0.0)).element;
  EXPECT_LT((initial.mean.Get<lie::SE23>({2, 0}) - start).norm(), 1e-15);
  EXPECT_LT((start.col(4).head<3>() - Eigen::Vector3d(2.0, 0.04, 1.0)).norm(), 1e-12);
}

// An event a fraction of a nanosecond before an IMU row's time still finds
// every robot's state at its own time.
TEST(MiluvTrialTest, AnEventJustBeforeAnImuRowEndsTheHoldThere) {
  datasets::MiluvExperiment x = HandMadeExperiment();
  x.ranges.push_back({0.0290 - 5e-10, 1.0, 10, 20, 0.1, std::nullopt, std::nullopt, {1, 2}});
  std::sort(x.ranges.begin(), x.ranges.end(),
            [](const auto& a, const auto& b) { return a.time < b.time; });
  MiluvTrialOptions options;
  options.edges = {{1, 2}};
  options.anchor_robots = {2};
  options.duration_s = 0.05;
  const MiluvTrial trial(x, options);
  std::map<int, double> block_time;
  for (const TeamEvent& event : AllEvents(trial)) {
    if (std::holds_alternative<RobotInput>(event.data)) {
      block_time[std::get<RobotInput>(event.data).robot] = event.time;
    } else if (std::holds_alternative<RobotMeasurement>(event.data)) {
      for (int r = 1; r <= 2; ++r) EXPECT_EQ(block_time[r], event.time) << r << " " << event.time;
    }
  }
}

TEST(MiluvTrialTest, RangesOffTheGraphAreDroppedAndCounted) {
  MiluvTrialOptions options;
  options.edges = {{1, 2}};
  options.anchor_robots = {1, 2};
  datasets::MiluvExperiment x = HandMadeExperiment();
  x.robots.push_back(x.robots.back());
  x.robots.back().id = 3;
  x.robots.back().name = "ifo003";
  x.robots.back().tags = {{30, Eigen::Vector3d::Zero()}};
  x.ranges.push_back({0.0180, 1.0, 30, 10, 0.1, std::nullopt, std::nullopt, {1, 3}});
  const MiluvTrial trial(x, options);
  EXPECT_EQ(trial.dropped().size(), 1u);
  EXPECT_EQ(trial.dropped().at("inter-robot range off the communication graph"), 1);
}

TEST(MiluvTrialTest, BadOptionsNameTheOption) {
  const auto message = [](MiluvTrialOptions options) {
    try {
      MiluvTrial trial(HandMadeExperiment(), options);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  MiluvTrialOptions options;
  options.edges = {{1, 3}};
  EXPECT_NE(message(options).find("MiluvTrialOptions.edges"), std::string::npos);
  options = {};
  options.edges = {{1, 2}};
  options.anchor_robots = {2};
  options.start_s = 5.0;
  EXPECT_NE(message(options).find("MiluvTrialOptions.start_s"), std::string::npos);
  options.start_s = 0.0;
  options.comm_rate_hz = 0.0;
  EXPECT_NE(message(options).find("MiluvTrialOptions.comm_rate_hz"), std::string::npos);
  options.comm_rate_hz = 3.0;
  const MiluvTrial trial(HandMadeExperiment(), options);
  EXPECT_THROW(trial.TruePose(1, 1.0), std::out_of_range);
  EXPECT_THROW(trial.TruePose(3, 0.0), std::out_of_range);
  EXPECT_THROW(trial.EvaluationTimes(0.0), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// The paper's experiment end to end through MILUV's files: simulated
// experiments written in the layout, read back, and run with every
// estimator at 2 Hz consensus.

constexpr double kEndToEndDuration = 20.0;
constexpr int kEndToEndTrials = 6;

std::function<std::unique_ptr<Trial>(int)> ThroughTheFiles(double comm_rate_hz) {
  return [comm_rate_hz](int m) -> std::unique_ptr<Trial> {
    // ctest runs the tests of this file in parallel processes: one folder
    // per test and trial.
    const std::string root = ::testing::TempDir() + "/miluv_e2e_" +
                             ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                             std::to_string(m);
    datasets::WriteMiluv(
        datasets::FromSimulation(SimulatedExperiment(kEndToEndDuration, comm_rate_hz, 21, m),
                                 "default_3_random_0b"),
        root);
    std::unique_ptr<Trial> trial =
        LoadMiluvTrial(root, "default_3_random_0b", OptionsAt(comm_rate_hz));
    std::filesystem::remove_all(root);
    return trial;
  };
}

// Counts of error components inside +-3 sigma, over the evaluation times
// and the pose's components.
struct InsideCount {
  long inside = 0;
  long total = 0;
  double fraction() const { return static_cast<double>(inside) / static_cast<double>(total); }
};

void AddInside(const EstimateSummary& estimate, InsideCount& count) {
  for (const TimeseriesRow& row : estimate.trial0) {
    count.inside += (row.error.cwiseAbs().array() <= row.sigma3.array()).count();
    count.total += row.error.size();
  }
}

// The study over `trials` synthetic experiments, and per (estimator,
// estimate) the +-3 sigma counts over all of them (each trial is also run as
// a study of its own, whose trial 0 keeps its time series).
struct EndToEnd {
  StudyResult study;
  std::map<std::pair<std::string, size_t>, InsideCount> inside;
};

EndToEnd RunEndToEnd(const std::vector<std::string>& names, int trials) {
  constexpr double kRate = 2.0;
  const std::unique_ptr<Trial> first = ThroughTheFiles(kRate)(0);
  StudyOptions options;
  options.eval_times = dynamic_cast<const MiluvTrial&>(*first).EvaluationTimes(4.0);
  EstimatorSettings settings;
  settings.ci = consensus::ParseCiOptions("0.5");  // the paper's experiments
  std::vector<std::string> all = {"centralized"};
  all.insert(all.end(), names.begin(), names.end());
  const std::vector<std::unique_ptr<Estimator>> estimators = MakeEstimators(all, settings);
  EndToEnd out;
  options.make_trial = ThroughTheFiles(kRate);
  options.trials = trials;
  out.study = RunStudy(options, estimators);
  options.trials = 1;
  for (int m = 0; m < trials; ++m) {
    options.make_trial = [m](int) { return ThroughTheFiles(kRate)(m); };
    for (const EstimatorSummary& estimator : RunStudy(options, estimators).estimators) {
      for (size_t i = 0; i < estimator.estimates.size(); ++i) {
        AddInside(estimator.estimates[i], out.inside[{estimator.name, i}]);
      }
    }
  }
  return out;
}

// Every estimator's errors are inside its +-3 sigma at least 95% of the
// time; the SoTA without passive listening at least 80%: at 2 Hz its
// neighbours' belief of robot 1 can diverge (in one of the six trials here,
// robot 3's: 91% inside, NEES 9.6 over the trials), as the paper saw on
// MILUV's data.
void ExpectInsideThreeSigma(const EndToEnd& run) {
  for (const EstimatorSummary& estimator : run.study.estimators) {
    for (size_t i = 0; i < estimator.estimates.size(); ++i) {
      const EstimateSummary& estimate = estimator.estimates[i];
      const double inside = run.inside.at({estimator.name, i}).fraction();
      std::cout << estimator.name << " (" << estimate.observer << ", " << estimate.target
                << "): position aRMSE " << estimate.position_armse_m << " m, NEES " << estimate.nees
                << ", inside +-3 sigma " << inside << "\n";
      EXPECT_GT(inside, estimator.name == "sota_no_passive" ? 0.8 : 0.95)
          << estimator.name << " " << estimate.observer << " " << estimate.target;
    }
  }
}

TEST(MiluvEndToEndTest, ThePapersExperimentThroughTheFiles) {
  const EndToEnd run =
      RunEndToEnd({"proposed", "proposed_no_passive", "sota", "sota_no_passive"}, kEndToEndTrials);
  ExpectInsideThreeSigma(run);
  const EstimatorSummary& centralized = FindEstimator(run.study, "centralized");
  for (const EstimatorSummary& estimator : run.study.estimators) {
    if (estimator.name == "centralized") continue;
    // The centralized EKF is the most accurate: for every robot, its error
    // is below the mean over the robots that estimate it.
    for (const EstimateSummary& truth_of : centralized.estimates) {
      double sum = 0.0;
      int count = 0;
      for (const EstimateSummary& estimate : estimator.estimates) {
        if (estimate.target != truth_of.target) continue;
        sum += estimate.position_armse_m;
        ++count;
      }
      EXPECT_LT(truth_of.position_armse_m, sum / count)
          << estimator.name << " robot " << truth_of.target;
    }
  }
  // Passive listening at 2 Hz is at least as consistent as without: no
  // robot's estimate of robot 1 is more overconfident with it (NEES above
  // the upper 99% bound of the trial count, and above the NEES without).
  const filters::NeesBounds bounds = filters::AverageNeesBounds(kEndToEndTrials, 9);
  for (const std::string method : {"proposed", "sota"}) {
    const EstimatorSummary& with = FindEstimator(run.study, method);
    const EstimatorSummary& without = FindEstimator(run.study, method + "_no_passive");
    for (size_t k = 0; k < with.estimates.size(); ++k) {
      if (with.estimates[k].target != 1) continue;
      EXPECT_LE(with.estimates[k].nees, std::max(bounds.upper, without.estimates[k].nees))
          << method << " observer " << with.estimates[k].observer;
    }
  }
}

TEST(MiluvEndToEndTest, TheBatchThroughTheFiles) {
  const EndToEnd run = RunEndToEnd({"batch"}, 1);
  ExpectInsideThreeSigma(run);
  for (const BatchVsFilterRow& row : BatchVsFilter(run.study)) {
    EXPECT_LT(row.batch->position_armse_m, row.centralized->position_armse_m) << row.robot;
  }
}

}  // namespace
}  // namespace dclipse::experiments
