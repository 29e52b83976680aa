// The Monte Carlo study on the 2D simulator: thread-count independence,
// result files, and the centralized baselines' consistency (issue: S1,
// N = 3, 50 trials).
#include "experiments/study.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "experiments/centralized.h"
#include "experiments/distributed.h"
#include "experiments/monte_carlo.h"
#include "experiments/results.h"
#include "experiments/simulated_trial.h"
#include "filters/chi_square.h"
#include "test/experiments/simulated_study.h"

namespace dclipse::experiments {
namespace {

using ::testing::HasSubstr;

StudyOptions ShortS1(int trials, double duration_s, int threads, std::uint64_t seed = 42) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", 3);
  config.duration_s = duration_s;
  return SimulatedStudy(config, seed, trials, threads);
}

std::vector<std::unique_ptr<Estimator>> Centralized(bool with_batch) {
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(std::make_unique<CentralizedEkf>());
  if (with_batch) estimators.push_back(std::make_unique<CentralizedBatch>());
  return estimators;
}

TEST(EvaluationTimesTest, CoverTheTrialOnTheDataGrid) {
  const std::vector<double> times = EvaluationTimes(1.0, 100.0, 10.0);
  ASSERT_EQ(times.size(), 11u);
  EXPECT_EQ(times.front(), 0.0);
  EXPECT_NEAR(times.back(), 1.0, 1e-12);
  EXPECT_THROW(EvaluationTimes(1.0, 100.0, 30.0), std::invalid_argument);
  EXPECT_THROW(EvaluationTimes(1.0, 100.0, 0.0), std::invalid_argument);
}

TEST(ReplayTest, EvaluatesAfterEveryEventUpToEachTime) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", 2);
  config.duration_s = 0.1;
  const Sim2dTeamTrial trial(datasets::Simulate(config, 1, 0));
  const std::vector<double> times = EvaluationTimes(0.1, config.odometry_rate_hz, 50.0);
  std::vector<double> last_event_before(times.size(), -1.0);
  double last = 0.0;
  int evaluations = 0;
  Replay(
      trial, times, [&](const TeamEvent& event) { last = event.time; },
      [&](int k) {
        EXPECT_EQ(k, evaluations++);
        EXPECT_LE(last, times[k] + 1e-12);
        last_event_before[k] = last;
      });
  EXPECT_EQ(evaluations, static_cast<int>(times.size()));
  for (size_t k = 1; k < times.size(); ++k) EXPECT_NEAR(last_event_before[k], times[k], 1e-12);
}

// The 2D adapter: every simulator event once, ranges observed by the robots
// that heard them, GPS by its robot.
TEST(Sim2dTeamTrialTest, MapsEverySimulatorEvent) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", 3);
  config.duration_s = 0.2;
  config.ranges_initiator_only = true;
  const datasets::Sim2dTrial data = datasets::Simulate(config, 4, 0);
  const Sim2dTeamTrial trial(data);
  const std::vector<TeamEvent> events = AllEvents(trial);
  ASSERT_EQ(events.size(), data.events.size());
  for (size_t k = 0; k < events.size(); ++k) {
    EXPECT_EQ(events[k].time, data.events[k].time);
    if (const auto* range = std::get_if<datasets::RangeMeasurement>(&data.events[k].data)) {
      const auto& measurement = std::get<RobotMeasurement>(events[k].data);
      EXPECT_EQ(measurement.observers, std::vector<int>{range->robot_i});
      EXPECT_EQ(measurement.factor->type(), "inter_robot_range");
    } else if (const auto* gps = std::get_if<datasets::GpsMeasurement>(&data.events[k].data)) {
      EXPECT_EQ(std::get<RobotMeasurement>(events[k].data).observers, std::vector<int>{gps->robot});
    } else if (const auto* odometry = std::get_if<datasets::Odometry>(&data.events[k].data)) {
      const auto& input = std::get<RobotInput>(events[k].data);
      EXPECT_EQ(input.robot, odometry->robot);
      EXPECT_EQ(Eigen::Vector2d(input.u), odometry->input);
      EXPECT_EQ(input.dt, odometry->dt);
    } else {
      EXPECT_EQ(std::get<ExchangeSlot>(events[k].data).index,
                std::get<datasets::ExchangeSlot>(data.events[k].data).index);
    }
  }
  EXPECT_EQ(std::get<lie::GroupValue<lie::SE2>>(trial.TruePose(2, 0.1)).element,
            data.Truth(2, 0.1));
}

// A pass builds each factor in the storage of the previous one of its type
// when no consumer kept that one: what a consumer sees, kept or not, is the
// event as delivered, and a kept factor does not change afterwards. Against
// AllEvents, which keeps every factor (so nothing is reused for it).
TEST(Sim2dTeamTrialTest, AKeptFactorStaysAsDeliveredAndEveryEventIsAsIfNoneWasReused) {
  datasets::Sim2dConfig config = datasets::Scenario("S1", 3);
  config.duration_s = 0.3;
  const Sim2dTeamTrial trial(datasets::Simulate(config, 5, 0));
  const std::vector<TeamEvent> all = AllEvents(trial);
  struct Kept {
    std::shared_ptr<const factors::Factor> factor;
    Eigen::VectorXd measurement;
    std::vector<lie::BlockKey> keys;
  };
  std::vector<Kept> kept;
  // The last factor not kept: the next factor is built in its storage,
  // which the pass's own hold keeps alive.
  std::weak_ptr<const factors::Factor> last_not_kept;
  size_t reused = 0;
  size_t k = 0, measurements = 0, two_observers = 0;
  trial.ForEachEvent([&](const TeamEvent& event) {
    ASSERT_LT(k, all.size());
    const TeamEvent& want = all[k++];
    EXPECT_EQ(event.time, want.time);
    ASSERT_EQ(event.data.index(), want.data.index());
    const auto* measurement = std::get_if<RobotMeasurement>(&event.data);
    if (measurement == nullptr) return;
    const auto& expected = std::get<RobotMeasurement>(want.data);
    EXPECT_EQ(measurement->observers, expected.observers);
    EXPECT_EQ(measurement->factor->type(), expected.factor->type());
    EXPECT_EQ(measurement->factor->measurement(), expected.factor->measurement());
    ASSERT_EQ(measurement->factor->blocks().size(), expected.factor->blocks().size());
    std::vector<lie::BlockKey> keys;
    for (const factors::BlockSpec& block : measurement->factor->blocks()) keys.push_back(block.key);
    for (size_t b = 0; b < keys.size(); ++b) {
      EXPECT_EQ(keys[b], expected.factor->blocks()[b].key);
    }
    two_observers += measurement->observers.size() == 2;
    const std::shared_ptr<const factors::Factor> last = last_not_kept.lock();
    reused += last != nullptr && last.get() == measurement->factor.get();
    if (measurements++ % 3 == 0) {
      kept.push_back({measurement->factor, measurement->factor->measurement(), keys});
      last_not_kept.reset();
    } else {
      last_not_kept = measurement->factor;
    }
  });
  EXPECT_EQ(k, all.size());
  EXPECT_GT(measurements, 100u);
  EXPECT_GT(two_observers, 0u);
  // Every factor that follows one not kept (of the same type) is built in its
  // storage: about a third of them here.
  EXPECT_GT(reused, measurements / 5);
  for (const Kept& factor : kept) {
    EXPECT_EQ(factor.factor->measurement(), factor.measurement);
    for (size_t b = 0; b < factor.keys.size(); ++b) {
      EXPECT_EQ(factor.factor->blocks()[b].key, factor.keys[b]);
    }
  }
}

TEST(RunTrialsTest, ReducesInTrialOrderAndRethrowsAFailure) {
  std::vector<int> order;
  RunTrials<int>(
      40, 2, [](int m) { return m * m; },
      [&](int m, int&& value) {
        EXPECT_EQ(value, m * m);
        order.push_back(m);
      },
      nullptr);
  ASSERT_EQ(order.size(), 40u);
  for (int m = 0; m < 40; ++m) EXPECT_EQ(order[m], m);
  EXPECT_THROW(RunTrials<int>(
                   10, 2,
                   [](int m) -> int {
                     if (m == 3) throw std::runtime_error("trial 3 failed");
                     return m;
                   },
                   [](int, int&&) {}, nullptr),
               std::runtime_error);
}

// A trial that runs for many intervals is shown, with what it runs, while
// no trial ends (the ticker redraws the line), and is gone once it ends.
TEST(ProgressLineTest, ShowsWhatARunningTrialDoesWhileNoTrialEnds) {
  std::ostringstream out;
  {
    ProgressLine line(2, &out, std::chrono::milliseconds(10));
    line.Running(0, "batch");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    line.TrialDone(0);
    line.Running(1, "proposed");
    line.TrialDone(1);
    line.Finish();
  }
  const std::string text = out.str();
  EXPECT_THAT(text, testing::HasSubstr("\rtrials 0/2 | 0.00 trials/s | trial 0: batch 0 s"));
  EXPECT_THAT(text, testing::HasSubstr("trials 2/2 | "));
  const std::string last = text.substr(text.rfind('\r'));
  EXPECT_THAT(last, testing::Not(testing::HasSubstr("trial 0:")));
  EXPECT_THAT(last, testing::Not(testing::HasSubstr("trial 1:")));
  EXPECT_EQ(text.back(), '\n');
}

// Trials are computed from (seed, trial) only and reduced in order: the
// study's numbers are bit-identical for any thread count.
TEST(StudyTest, ResultsDoNotDependOnTheThreadCount) {
  const auto estimators = Centralized(false);
  const StudyResult one = RunStudy(ShortS1(6, 2.0, 1), estimators);
  const StudyResult two = RunStudy(ShortS1(6, 2.0, 2), estimators);
  ASSERT_EQ(one.estimators.size(), 1u);
  const auto& a = one.estimators[0].estimates;
  const auto& b = two.estimators[0].estimates;
  ASSERT_EQ(a.size(), 3u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position_armse_m, b[i].position_armse_m);
    EXPECT_EQ(a[i].attitude_armse_rad, b[i].attitude_armse_rad);
    EXPECT_EQ(a[i].nees_trials, b[i].nees_trials);
    EXPECT_EQ(a[i].position_armse_series, b[i].position_armse_series);
  }
  // A different seed gives different numbers.
  const StudyOptions other = ShortS1(6, 2.0, 2, 43);
  EXPECT_NE(RunStudy(other, estimators).estimators[0].estimates[0].nees_trials, a[0].nees_trials);
}

// A neighbour's belief is current only at the RMIs of the ranging epochs:
// an evaluation between them is an error, not a comparison with the wrong
// truth.
TEST(StudyTest, DistributedEstimatesAreEvaluatedOnlyWhereTheyAreCurrent) {
  StudyOptions options = ShortS1(1, 0.2, 1);
  options.eval_times = EvaluationTimes(0.2, 100.0, 100.0);
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(DistributedEstimator::Make("proposed", consensus::CiOptions{}, {}));
  try {
    RunStudy(options, estimators);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("evaluation time 0.01"));
  }
}

TEST(StudyTest, RejectsBadStudies) {
  EXPECT_THROW(RunStudy(ShortS1(1, 1.0, 1), {}), std::invalid_argument);
  std::vector<std::unique_ptr<Estimator>> twice;
  twice.push_back(std::make_unique<CentralizedEkf>());
  twice.push_back(std::make_unique<CentralizedEkf>());
  EXPECT_THROW(RunStudy(ShortS1(1, 1.0, 1), twice), std::invalid_argument);
  EXPECT_THROW(RunStudy(ShortS1(0, 1.0, 1), Centralized(false)), std::invalid_argument);
  StudyOptions no_times = ShortS1(1, 1.0, 1);
  no_times.eval_times.clear();
  EXPECT_THROW(RunStudy(no_times, Centralized(false)), std::invalid_argument);
  StudyOptions no_trials = ShortS1(1, 1.0, 1);
  no_trials.make_trial = nullptr;
  EXPECT_THROW(RunStudy(no_trials, Centralized(false)), std::invalid_argument);
}

std::string ReadLine(const std::filesystem::path& path, int* lines) {
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  *lines = 0;
  while (std::getline(in, line)) ++*lines;
  return header;
}

TEST(ResultsTest, SummaryAndTimeSeriesFollowTheSchema) {
  const StudyResult result = RunStudy(ShortS1(3, 1.0, 2), Centralized(true));
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "dclipse_results_test";
  std::filesystem::remove_all(dir);
  RunInfo info;
  info.scenario = "S1";
  info.num_robots = 3;
  info.trials = 3;
  info.seed = 42;
  info.duration_s = 1.0;
  info.flags = {{"trials", "3"}};
  WriteResults(dir.string(), info, result);

  std::ifstream in(dir / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_EQ(summary["schema"], "dclipse.summary.v1");
  EXPECT_EQ(summary["scenario"], "S1");
  EXPECT_EQ(summary["flags"]["trials"], "3");
  ASSERT_EQ(summary["estimators"].size(), 2u);
  EXPECT_EQ(summary["estimators"][0]["name"], "centralized");
  EXPECT_EQ(summary["estimators"][1]["name"], "batch");
  EXPECT_TRUE(summary["estimators"][0]["messages"].is_null());
  for (const auto& estimator : summary["estimators"]) {
    ASSERT_EQ(estimator["estimates"].size(), 3u);
    for (const auto& estimate : estimator["estimates"]) {
      EXPECT_EQ(estimate["observer"], 0);
      EXPECT_EQ(estimate["nees_trials"].size(), 3u);
      EXPECT_TRUE(estimate["position_armse_m"].is_number());
      EXPECT_TRUE(estimate["attitude_armse_rad"].is_number());
      EXPECT_EQ(estimate["w2_mean"].is_null(), estimator["name"] == "centralized");
      int rows = 0;
      EXPECT_EQ(ReadLine(dir / estimate["timeseries"].get<std::string>(), &rows),
                "time_s,err_heading_rad,err_x_m,err_y_m,sigma3_heading_rad,sigma3_x_m,sigma3_y_m,"
                "nees,w2_mean,w2_cov");
      EXPECT_EQ(rows, 51);  // 0..1 s at 50 Hz
      EXPECT_EQ(ReadLine(dir / estimate["armse_timeseries"].get<std::string>(), &rows),
                "time_s,position_armse_m,attitude_armse_rad");
      EXPECT_EQ(rows, 51);
    }
  }
  ASSERT_EQ(summary["batch_vs_filter"].size(), 3u);
  EXPECT_EQ(summary["batch_vs_filter"][0]["robot"], 1);
  EXPECT_EQ(summary["batch_vs_filter"][0]["batch"]["nees"],
            summary["estimators"][1]["estimates"][0]["nees"]);
  std::ostringstream report;
  PrintReport(result, report);
  EXPECT_THAT(report.str(), HasSubstr("batch vs filter"));
  std::filesystem::remove_all(dir);
}

// The check: S1, N = 3, 50 trials. Every robot's centralized NEES is
// within the two-sided 99% bounds of the 50-trial average, the batch is
// consistent too, and its position aRMSE is no larger than the EKF's.
TEST(StudyTest, CentralizedEkfIsConsistentAndBatchIsNoWorse) {
  const StudyResult result = RunStudy(ShortS1(50, 15.0, 0), Centralized(true));
  const filters::NeesBounds bounds = filters::AverageNeesBounds(50, 3);
  std::ostringstream report;
  PrintReport(result, report);
  std::cout << report.str() << "99% bounds of the 50-trial average NEES: [" << bounds.lower << ", "
            << bounds.upper << "]\n";
  const auto& ekf = result.estimators[0].estimates;
  const auto& batch = result.estimators[1].estimates;
  for (size_t r = 0; r < 3; ++r) {
    EXPECT_GT(ekf[r].nees, bounds.lower) << "robot " << r + 1;
    EXPECT_LT(ekf[r].nees, bounds.upper) << "robot " << r + 1;
    EXPECT_GT(batch[r].nees, bounds.lower) << "robot " << r + 1;
    EXPECT_LT(batch[r].nees, bounds.upper) << "robot " << r + 1;
    EXPECT_LE(batch[r].position_armse_m, ekf[r].position_armse_m) << "robot " << r + 1;
  }
  // The scale of the paper's table: millimetres for robot 1.
  EXPECT_LT(ekf[0].position_armse_m, 0.02);
}

TEST(CentralizedUpdateTest, ParsesItsNamesAndRefusesOthers) {
  for (CentralizedUpdate update : {CentralizedUpdate::kSequential, CentralizedUpdate::kJoint}) {
    EXPECT_EQ(ParseCentralizedUpdate(ToString(update)), update);
  }
  try {
    ParseCentralizedUpdate("batch");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("'batch' (known: sequential, joint)"));
  }
}

}  // namespace
}  // namespace dclipse::experiments
