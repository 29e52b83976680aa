#include "datasets/sim2d.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <variant>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "factors/global_position.h"
#include "factors/inter_robot_range.h"

namespace dclipse::datasets {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;

Sim2dConfig ShortS1(int n, double duration_s) {
  Sim2dConfig config = Scenario("S1", n);
  config.duration_s = duration_s;
  return config;
}

Sim2dConfig Noiseless(Sim2dConfig config) {
  config.gyro_std = config.speed_std = config.lateral_std = 0.0;
  config.range_std = config.gps_std = 0.0;
  return config;
}

template <class T>
int Count(const Sim2dTrial& trial) {
  return static_cast<int>(
      std::count_if(trial.events.begin(), trial.events.end(),
                    [](const Event& e) { return std::holds_alternative<T>(e.data); }));
}

// The residual of factors::InterRobotRange<SE2> for `range` at the truth.
double RangeResidualAtTruth(const Sim2dTrial& trial, double time, const RangeMeasurement& range) {
  const Sim2dConfig& config = trial.config;
  const factors::InterRobotRange<lie::SE2> factor(
      {range.robot_i, 0}, {range.robot_j, 0}, range.range, 1.0, config.tag_lever_arms[range.tag_a],
      config.tag_lever_arms[range.tag_b]);
  const double* parameters[] = {trial.Truth(range.robot_i, time).data(),
                                trial.Truth(range.robot_j, time).data()};
  double residual = 1.0;
  EXPECT_TRUE(factor.Evaluate(parameters, &residual, nullptr));
  return residual;
}

TEST(Sim2dTest, SensorRatesAndCountsAreAsConfigured) {
  const Sim2dTrial trial = Simulate(ShortS1(3, 2.0), 7, 0);
  EXPECT_EQ(trial.num_steps(), 200);
  EXPECT_EQ(Count<Odometry>(trial), 3 * 200);              // 100 Hz, every robot
  EXPECT_EQ(Count<RangeMeasurement>(trial), 100 * 3 * 4);  // 50 Hz, 3 pairs, 2x2 tags
  EXPECT_EQ(Count<GpsMeasurement>(trial), 20);             // 10 Hz, robot 1 only
  EXPECT_EQ(Count<ExchangeSlot>(trial), 20);               // 10 Hz
  // Sensor times on their grids, GPS on robot 1 only.
  for (const Event& event : trial.events) {
    const double steps = event.time * 100.0;
    EXPECT_NEAR(steps, std::round(steps), 1e-9);
    if (const auto* range = std::get_if<RangeMeasurement>(&event.data)) {
      EXPECT_NEAR(std::fmod(std::round(steps), 2.0), 0.0, 0.0);
      EXPECT_LT(range->robot_i, range->robot_j);
      EXPECT_TRUE(range->heard_by_j);
    }
    if (const auto* gps = std::get_if<GpsMeasurement>(&event.data)) {
      EXPECT_EQ(gps->robot, 1);
      EXPECT_NEAR(std::fmod(std::round(steps), 10.0), 0.0, 0.0);
    }
  }
}

TEST(Sim2dTest, ExchangeSlotsComeAtTheCommunicationRateAfterTheSensors) {
  Sim2dConfig config = Scenario("S2", 4);
  config.duration_s = 1.2;
  config.comm_rate_hz = 5.0;
  const Sim2dTrial trial = Simulate(config, 1, 0);
  std::vector<double> times;
  for (size_t e = 0; e < trial.events.size(); ++e) {
    const auto* slot = std::get_if<ExchangeSlot>(&trial.events[e].data);
    if (slot == nullptr) continue;
    EXPECT_EQ(slot->index, static_cast<long>(times.size()));
    times.push_back(trial.events[e].time);
    // The last event of its instant: the sensors of that time come first.
    if (e + 1 < trial.events.size()) {
      EXPECT_GT(trial.events[e + 1].time, times.back());
    }
  }
  ASSERT_EQ(times.size(), 6u);
  for (size_t k = 0; k < times.size(); ++k) EXPECT_NEAR(times[k], 0.2 * (k + 1), 1e-12);
}

TEST(Sim2dTest, EventsAreTimeOrderedWithOdometryFirstAtEachTime) {
  const Sim2dTrial trial = Simulate(ShortS1(5, 1.0), 3, 2);
  for (size_t k = 1; k < trial.events.size(); ++k) {
    const Event& a = trial.events[k - 1];
    const Event& b = trial.events[k];
    ASSERT_LE(a.time, b.time);
    if (a.time == b.time) {
      ASSERT_LE(a.data.index(), b.data.index()) << "at event " << k;
    }
  }
}

TEST(Sim2dTest, InitiatorOnlyRangesAreHeardByRobotIOnly) {
  Sim2dConfig config = ShortS1(3, 0.1);
  config.ranges_initiator_only = true;
  const Sim2dTrial trial = Simulate(config, 1, 0);
  ASSERT_GT(Count<RangeMeasurement>(trial), 0);
  for (const Event& event : trial.events) {
    if (const auto* range = std::get_if<RangeMeasurement>(&event.data)) {
      EXPECT_FALSE(range->heard_by_j);
    }
  }
}

// (initiator, tag a, responder, tag b) of a range.
using RangedPair = std::array<int, 4>;

// The ranges of each epoch of a noiseless 1 s trial of `n` robots.
std::vector<std::vector<RangedPair>> EpochsOf(RangePattern pattern, int n) {
  Sim2dConfig config = Noiseless(ShortS1(n, 1.0));
  config.range_pattern = pattern;
  const Sim2dTrial trial = Simulate(config, 5, 0);
  std::map<double, std::vector<RangedPair>> epochs;
  for (const Event& event : trial.events) {
    if (const auto* range = std::get_if<RangeMeasurement>(&event.data)) {
      EXPECT_NEAR(RangeResidualAtTruth(trial, event.time, *range), 0.0, 1e-12);
      epochs[event.time].push_back({range->robot_i, range->tag_a, range->robot_j, range->tag_b});
    }
  }
  std::vector<std::vector<RangedPair>> out;
  for (const auto& [time, pairs] : epochs) out.push_back(pairs);
  EXPECT_EQ(out.size(), 50u);  // 50 Hz
  return out;
}

TEST(Sim2dTest, RangePatternsRangeWhatTheyName) {
  const int n = 5;
  for (const std::vector<RangedPair>& epoch : EpochsOf(RangePattern::kAllPairs, n)) {
    std::vector<RangedPair> expected;
    for (int i = 1; i <= n; ++i) {
      for (int j = i + 1; j <= n; ++j) {
        for (int a = 0; a < 2; ++a) {
          for (int b = 0; b < 2; ++b) expected.push_back({i, a, j, b});
        }
      }
    }
    EXPECT_EQ(epoch, expected);
  }
  const std::vector<std::vector<RangedPair>> in_turn = EpochsOf(RangePattern::kTagPairInTurn, n);
  for (size_t k = 0; k < in_turn.size(); ++k) {
    ASSERT_EQ(in_turn[k].size(), 10u) << "epoch " << k;  // every robot pair once
    for (const RangedPair& pair : in_turn[k]) {
      EXPECT_LT(pair[0], pair[2]);
      EXPECT_EQ(2 * pair[1] + pair[3], static_cast<int>(k % 4)) << "epoch " << k;
    }
  }
  const std::vector<std::vector<RangedPair>> tdma = EpochsOf(RangePattern::kInitiatorInTurn, n);
  std::map<std::pair<int, int>, int> ranged_pairs;  // over the first n epochs
  for (size_t k = 0; k < tdma.size(); ++k) {
    ASSERT_EQ(tdma[k].size(), 4u * (n - 1)) << "epoch " << k;
    for (const RangedPair& pair : tdma[k]) {
      EXPECT_EQ(pair[0], static_cast<int>(k % n) + 1) << "epoch " << k;
      EXPECT_NE(pair[2], pair[0]);
      if (k < static_cast<size_t>(n)) {
        ++ranged_pairs[{std::min(pair[0], pair[2]), std::max(pair[0], pair[2])}];
      }
    }
  }
  EXPECT_EQ(ranged_pairs.size(), static_cast<size_t>(n * (n - 1) / 2));
  for (const auto& [pair, count] : ranged_pairs) {
    EXPECT_EQ(count, 2 * 4) << pair.first << "-" << pair.second;  // twice, every tag pair
  }
}

TEST(Sim2dTest, RangePatternNamesRoundTripAndUnknownOnesAreRejected) {
  for (RangePattern pattern :
       {RangePattern::kAllPairs, RangePattern::kTagPairInTurn, RangePattern::kInitiatorInTurn}) {
    EXPECT_EQ(ParseRangePattern(ToString(pattern)), pattern);
  }
  try {
    ParseRangePattern("pairs");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("'pairs'"));
    EXPECT_THAT(e.what(), HasSubstr("initiator_in_turn"));
  }
}

// Noiseless measurements are the factors' models evaluated at the truth.
TEST(Sim2dTest, NoiselessMeasurementsEqualTheFactorModelsAtTheTruth) {
  const Sim2dConfig config = Noiseless(ShortS1(3, 2.0));
  const Sim2dTrial trial = Simulate(config, 11, 0);
  int checked = 0;
  for (const Event& event : trial.events) {
    if (const auto* range = std::get_if<RangeMeasurement>(&event.data)) {
      EXPECT_NEAR(RangeResidualAtTruth(trial, event.time, *range), 0.0, 1e-12);
      ++checked;
    } else if (const auto* gps = std::get_if<GpsMeasurement>(&event.data)) {
      const factors::GlobalPosition<lie::SE2> factor({gps->robot, 0}, gps->position,
                                                     Eigen::Matrix2d::Identity());
      const double* parameters[] = {trial.Truth(gps->robot, event.time).data()};
      Eigen::Vector2d residual = Eigen::Vector2d::Ones();
      ASSERT_TRUE(factor.Evaluate(parameters, residual.data(), nullptr));
      EXPECT_LT(residual.norm(), 1e-12);
      ++checked;
    } else if (const auto* odometry = std::get_if<Odometry>(&event.data)) {
      // X(t) = X(t - dt) Exp(dt [omega, v, 0]) without slip.
      const lie::SE2::Element predicted =
          trial.Truth(odometry->robot, event.time - odometry->dt) *
          lie::SE2::Exp(odometry->dt *
                        Eigen::Vector3d(odometry->input(0), odometry->input(1), 0.0));
      EXPECT_LT((predicted - trial.Truth(odometry->robot, event.time)).norm(), 1e-12);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 600 + 1200 + 20);
}

bool SameEvents(const Sim2dTrial& a, const Sim2dTrial& b) {
  if (a.events.size() != b.events.size()) return false;
  for (size_t k = 0; k < a.events.size(); ++k) {
    const Event& x = a.events[k];
    const Event& y = b.events[k];
    if (x.time != y.time || x.data.index() != y.data.index()) return false;
    if (const auto* r = std::get_if<RangeMeasurement>(&x.data)) {
      if (r->range != std::get<RangeMeasurement>(y.data).range) return false;
    } else if (const auto* o = std::get_if<Odometry>(&x.data)) {
      if (o->input != std::get<Odometry>(y.data).input) return false;
    } else if (const auto* g = std::get_if<GpsMeasurement>(&x.data)) {
      if (g->position != std::get<GpsMeasurement>(y.data).position) return false;
    }
  }
  for (size_t r = 0; r < a.initial_mean.size(); ++r) {
    if (a.initial_mean[r] != b.initial_mean[r]) return false;
  }
  return true;
}

TEST(Sim2dTest, SameSeedAndTrialGiveTheSameDataOthersDiffer) {
  const Sim2dConfig config = ShortS1(3, 1.0);
  const Sim2dTrial a = Simulate(config, 5, 3);
  EXPECT_TRUE(SameEvents(a, Simulate(config, 5, 3)));
  EXPECT_FALSE(SameEvents(a, Simulate(config, 5, 4)));
  EXPECT_FALSE(SameEvents(a, Simulate(config, 6, 3)));
}

TEST(Sim2dTest, TheTruthDoesNotDependOnTheMeasurements) {
  const Sim2dConfig config = ShortS1(3, 1.0);
  Sim2dConfig other = config;
  other.range_std = 0.0;
  other.gyro_std = 0.0;
  other.gps_robots = {1, 2, 3};  // more noise draws
  other.range_rate_hz = 20.0;    // fewer
  const Sim2dTrial a = Simulate(config, 9, 1);
  const Sim2dTrial b = Simulate(other, 9, 1);
  for (int r = 0; r < 3; ++r) {
    for (size_t k = 0; k < a.truth[r].size(); ++k) ASSERT_EQ(a.truth[r][k], b.truth[r][k]);
    EXPECT_EQ(a.initial_mean[r], b.initial_mean[r]);
  }
}

// Robots stay in their cells (so they never collide) on long runs, move,
// and stay on SE(2).
TEST(Sim2dTest, RobotsStayInTheirCellsAndNeverCollide) {
  const Sim2dConfig config = ShortS1(9, 120.0);
  double min_separation = 1e9;
  for (int trial = 0; trial < 5; ++trial) {
    const Sim2dTrial data = Simulate(config, 2, trial);
    for (int k = 0; k <= data.num_steps(); k += 10) {
      for (int i = 0; i < 9; ++i) {
        const Eigen::Vector2d p = data.truth[i][k].block<2, 1>(0, 2);
        const Eigen::Matrix2d c = data.truth[i][k].topLeftCorner<2, 2>();
        ASSERT_LT((c.transpose() * c - Eigen::Matrix2d::Identity()).norm(), 1e-12);
        const int column = i % 3;
        const int row = i / 3;
        ASSERT_GT(p.x(), column * config.cell_size_m);
        ASSERT_LT(p.x(), (column + 1) * config.cell_size_m);
        ASSERT_GT(p.y(), row * config.cell_size_m);
        ASSERT_LT(p.y(), (row + 1) * config.cell_size_m);
        for (int j = 0; j < i; ++j) {
          min_separation =
              std::min(min_separation, (p - data.truth[j][k].block<2, 1>(0, 2)).norm());
        }
      }
    }
    // They drive: the path length is the mean speed times the duration
    // (the speed's sinusoid averages out to within its amplitude).
    double path = 0.0;
    for (int k = 1; k <= data.num_steps(); ++k) {
      path += (data.truth[0][k].block<2, 1>(0, 2) - data.truth[0][k - 1].block<2, 1>(0, 2)).norm();
    }
    EXPECT_NEAR(path, config.mean_speed_mps * config.duration_s,
                config.speed_variation * config.mean_speed_mps * config.duration_s);
  }
  EXPECT_GT(min_separation, 1.0);
}

// X_0 (-) X_hat_0 ~ N(0, P_0) across trials.
TEST(Sim2dTest, TheInitialBeliefErrorHasTheInitialCovariance) {
  const Sim2dConfig config = ShortS1(2, 0.01);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const int trials = 2000;
  Eigen::Matrix3d p0;
  for (int m = 0; m < trials; ++m) {
    const Sim2dTrial trial = Simulate(config, 4, m);
    p0 = trial.initial_covariance;
    const Eigen::Vector3d e = lie::SE2::Minus(trial.truth[0].front(), trial.initial_mean[0]);
    mean += e / trials;
    scatter += e * e.transpose() / trials;
  }
  for (int c = 0; c < 3; ++c) {
    const double sigma = std::sqrt(p0(c, c));
    EXPECT_NEAR(mean(c), 0.0, 4.0 * sigma / std::sqrt(trials));
    EXPECT_NEAR(scatter(c, c) / p0(c, c), 1.0, 0.1);  // 4.5 sigma of a 2000-sample variance
  }
}

TEST(Sim2dTest, ScenariosHaveThePapersGraphs) {
  const Sim2dConfig s1 = Scenario("S1", 5);
  EXPECT_THAT(s1.gps_robots, ElementsAre(1));
  EXPECT_THAT(s1.edges, ElementsAre(Pair(1, 2), Pair(1, 3), Pair(1, 4), Pair(1, 5)));
  const Sim2dConfig s2 = Scenario("S2", 4);
  EXPECT_THAT(s2.gps_robots, ElementsAre(1, 4));
  EXPECT_THAT(s2.edges, ElementsAre(Pair(1, 2), Pair(1, 3), Pair(1, 4), Pair(2, 4), Pair(3, 4)));
}

TEST(Sim2dTest, BadConfigurationsAreRejectedNamingTheField) {
  const auto message = [](const Sim2dConfig& config) {
    try {
      Validate(config);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  Sim2dConfig config = ShortS1(3, 1.0);
  config.range_rate_hz = 30.0;
  EXPECT_THAT(message(config), HasSubstr("range_rate_hz"));
  config = ShortS1(3, 1.0);
  config.gps_robots = {4};
  EXPECT_THAT(message(config), HasSubstr("gps_robots"));
  config = ShortS1(3, 1.0);
  config.gyro_std = -1.0;
  EXPECT_THAT(message(config), HasSubstr("gyro_std"));
  config = ShortS1(3, 1.0);
  config.duration_s = std::nan("");
  EXPECT_THAT(message(config), HasSubstr("duration_s"));
  EXPECT_THROW(Scenario("S3", 3), std::invalid_argument);
  EXPECT_THROW(Scenario("S2", 5), std::invalid_argument);
  EXPECT_THROW(Scenario("S1", 1), std::invalid_argument);
}

TEST(Sim2dTest, TruthLookupRejectsTimesOffTheGrid) {
  const Sim2dTrial trial = Simulate(ShortS1(2, 0.5), 1, 0);
  EXPECT_NO_THROW(trial.Truth(2, 0.5));
  EXPECT_THROW(trial.Truth(2, 0.505), std::out_of_range);
  EXPECT_THROW(trial.Truth(2, 0.51), std::out_of_range);
  EXPECT_THROW(trial.Truth(3, 0.1), std::out_of_range);
}

}  // namespace
}  // namespace dclipse::datasets
