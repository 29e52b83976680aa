#include "datasets/sim3d.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "datasets/miluv.h"
#include "datasets/sim3d_models.h"

namespace dclipse::datasets {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;

Sim3dConfig Short(double duration_s) {
  Sim3dConfig config = Scenario3d("miluv_0b");
  config.duration_s = duration_s;
  return config;
}

Sim3dConfig NoiseFree(Sim3dConfig config) {
  config.imu_noise = filters::ImuNoise{};
  config.gyro_bias_std = config.accel_bias_std = 0.0;
  config.anchor_range_noise = config.inter_robot_range_noise = UwbRangeNoise{};
  config.altimeter_std = 0.0;
  return config;
}

template <class T>
std::vector<std::pair<double, T>> All(const Sim3dTrial& trial) {
  std::vector<std::pair<double, T>> out;
  for (const Sim3dEvent& event : trial.events) {
    if (const auto* data = std::get_if<T>(&event.data)) out.emplace_back(event.time, *data);
  }
  return out;
}

Eigen::Vector3d Position(const filters::ImuState& x) { return x.pose.block<3, 1>(0, 4); }
Eigen::Vector3d Velocity(const filters::ImuState& x) { return x.pose.block<3, 1>(0, 3); }

Eigen::Vector3d TagPosition(const Sim3dConfig& config, const filters::ImuState& x, int robot,
                            int tag) {
  return Position(x) + x.pose.topLeftCorner<3, 3>() * config.tag_lever_arms[robot - 1][tag];
}

// ---------------------------------------------------------------------------
// The truth is the estimators' model.

// One step from the true state with the true input (and the true bias added
// to it, as the IMU measures it) gives the next true pose; and the true
// inputs alone, from the true initial pose, give every later one.
TEST(Sim3dTest, TheTruthIsTheImuModelsIntegrationOfTheTrueInputs) {
  const Sim3dTrial trial = Simulate(Short(30.0), 3, 1);
  const filters::ImuModel model = MakeImuModel(trial.config);
  const double dt = trial.truth_dt;
  for (int r = 0; r < 3; ++r) {
    const std::vector<filters::ImuState>& truth = trial.truth[r];
    double step_error = 0.0, open_loop_error = 0.0;
    filters::ImuState open_loop{truth[0].pose, filters::ImuModel::Bias::Zero()};
    for (int k = 0; k < trial.num_steps(); ++k) {
      const filters::ImuModel::Input u = trial.true_input[r][k];
      const filters::ImuState next = model.Predict(truth[k], u + truth[k].bias, dt);
      step_error = std::max(step_error, (next.pose - truth[k + 1].pose).cwiseAbs().maxCoeff());
      open_loop = model.Predict(open_loop, u, dt);
      open_loop_error =
          std::max(open_loop_error, (open_loop.pose - truth[k + 1].pose).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(step_error, 1e-9) << "robot " << r + 1;
    EXPECT_LT(open_loop_error, 1e-9) << "robot " << r + 1;
  }
}

// With a perfect IMU the samples are the true inputs: the estimators'
// propagation (ImuModel::Propagate on a composite state) from the true
// initial state dead-reckons the truth.
TEST(Sim3dTest, DeadReckoningPerfectImuSamplesReproducesTheTruth) {
  const Sim3dTrial trial = Simulate(NoiseFree(Short(30.0)), 8, 0);
  const filters::ImuModel model = MakeImuModel(trial.config);
  std::vector<lie::CompositeState> states(3);
  for (int r = 1; r <= 3; ++r) {
    states[r - 1].Add<lie::SE23>(ImuPoseKey(r), trial.truth[r - 1][0].pose);
    states[r - 1].Add<lie::EuclideanX>(ImuBiasKey(r), Eigen::VectorXd::Zero(6));
  }
  filters::Propagation propagation;
  double max_error = 0.0;
  int samples = 0;
  for (const auto& [t, imu] : All<ImuSample>(trial)) {
    lie::CompositeState& state = states[imu.robot - 1];
    model.Propagate(state, imu.robot, imu.input(), imu.dt, &propagation);
    state.Set<lie::SE23>(ImuPoseKey(imu.robot),
                         std::get<lie::GroupValue<lie::SE23>>(propagation.values[0]).element);
    const lie::SE23::Element& truth = trial.Truth(imu.robot, t).pose;
    max_error = std::max(
        max_error, (state.Get<lie::SE23>(ImuPoseKey(imu.robot)) - truth).cwiseAbs().maxCoeff());
    ++samples;
  }
  EXPECT_EQ(samples, 3 * 6000);
  EXPECT_LT(max_error, 1e-9);
}

// ---------------------------------------------------------------------------
// Motion.

struct FlightStats {
  double min_separation = 1e9;
  double max_speed = 0.0;
  double max_tilt = 0.0;
  double max_body_rate = 0.0;
  double max_gyro_change = 0.0;   // per IMU step, rad/s
  double max_accel_change = 0.0;  // per IMU step, m/s^2
  Eigen::Vector3d min_position = Eigen::Vector3d::Constant(1e9);
  Eigen::Vector3d max_position = Eigen::Vector3d::Constant(-1e9);
};

void AddFlight(const Sim3dTrial& trial, FlightStats* stats) {
  const int n = trial.config.num_robots;
  for (int k = 0; k <= trial.num_steps(); ++k) {
    for (int i = 0; i < n; ++i) {
      const filters::ImuState& x = trial.truth[i][k];
      const Eigen::Matrix3d c = x.pose.topLeftCorner<3, 3>();
      ASSERT_LT((c.transpose() * c - Eigen::Matrix3d::Identity()).norm(), 1e-9);
      stats->min_position = stats->min_position.cwiseMin(Position(x));
      stats->max_position = stats->max_position.cwiseMax(Position(x));
      stats->max_speed = std::max(stats->max_speed, Velocity(x).norm());
      stats->max_tilt = std::max(stats->max_tilt, std::acos(std::min(1.0, c(2, 2))));
      for (int j = 0; j < i; ++j) {
        stats->min_separation =
            std::min(stats->min_separation, (Position(x) - Position(trial.truth[j][k])).norm());
      }
      if (k == 0 || k == trial.num_steps()) continue;
      const filters::ImuModel::Input& u = trial.true_input[i][k];
      const filters::ImuModel::Input du = u - trial.true_input[i][k - 1];
      stats->max_body_rate = std::max(stats->max_body_rate, u.head<3>().norm());
      stats->max_gyro_change = std::max(stats->max_gyro_change, du.head<3>().norm());
      stats->max_accel_change = std::max(stats->max_accel_change, du.tail<3>().norm());
    }
  }
}

// Over several seeds: the flight stays in the volume at heights of 0.5 to
// 2 m, at most max_speed_mps, gently tilted, with smooth inputs, and the
// robots keep at least twice the cell margin apart.
TEST(Sim3dTest, FlightStaysInTheRoomAtQuadrotorSpeedsAndNeverCollides) {
  const Sim3dConfig config = Short(120.0);
  FlightStats stats;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) AddFlight(Simulate(config, seed, 0), &stats);
  std::cout << "flight: positions [" << stats.min_position.transpose() << "] to ["
            << stats.max_position.transpose() << "], max speed " << stats.max_speed
            << " m/s, max tilt " << stats.max_tilt << " rad, max body rate " << stats.max_body_rate
            << " rad/s, min separation " << stats.min_separation
            << " m; largest input change per step: gyro " << stats.max_gyro_change << ", accel "
            << stats.max_accel_change << "\n";
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(stats.min_position(a), config.flight_volume_min(a) - 1e-6);
    EXPECT_LT(stats.max_position(a), config.flight_volume_max(a) + 1e-6);
  }
  EXPECT_GE(stats.min_position.z(), 0.5);
  EXPECT_LE(stats.max_position.z(), 2.0);
  EXPECT_LE(stats.max_speed, config.max_speed_mps + 1e-6);
  EXPECT_GT(stats.max_speed, 0.5 * config.max_speed_mps);  // they fly
  EXPECT_LT(stats.max_tilt, 0.35);                         // 20 degrees
  EXPECT_LT(stats.max_body_rate, 1.5);
  EXPECT_LT(stats.max_gyro_change, 0.01);
  EXPECT_LT(stats.max_accel_change, 0.05);
  EXPECT_GT(stats.min_separation, 2.0 * config.cell_margin_m - 1e-6);
}

TEST(Sim3dTest, LargerTeamsGetCellsOfTheirOwn) {
  Sim3dConfig config = Short(60.0);
  config.num_robots = 5;
  config.tag_lever_arms.resize(5, config.tag_lever_arms[0]);
  config.altimeter_biases.resize(5, 0.0);
  FlightStats stats;
  AddFlight(Simulate(config, 2, 0), &stats);
  EXPECT_GT(stats.min_separation, 2.0 * config.cell_margin_m - 1e-6);
  EXPECT_GT(stats.min_position.x(), config.flight_volume_min.x() - 1e-6);
  EXPECT_LT(stats.max_position.y(), config.flight_volume_max.y() + 1e-6);
}

// ---------------------------------------------------------------------------
// Sensors.

// Sample standard deviation of the IMU's white noise (u_true + b - u) and
// of the bias increments, per axis kind, against ImuModel's conventions
// s / sqrt(dt) and s sqrt(dt).
TEST(Sim3dTest, ImuNoiseAndBiasWalkHaveTheConfiguredDensities) {
  const Sim3dTrial trial = Simulate(Short(100.0), 12, 0);
  const filters::ImuNoise& noise = trial.config.imu_noise;
  const double dt = trial.truth_dt;
  Eigen::Matrix<double, 12, 1> sum = Eigen::Matrix<double, 12, 1>::Zero();
  Eigen::Matrix<double, 12, 1> sum_squares = sum;
  long count = 0;
  for (const auto& [t, imu] : All<ImuSample>(trial)) {
    const int k = trial.StepAt(t) - 1;
    const std::vector<filters::ImuState>& truth = trial.truth[imu.robot - 1];
    Eigen::Matrix<double, 12, 1> w;
    w.head<6>() = trial.true_input[imu.robot - 1][k] + truth[k].bias - imu.input();
    w.tail<6>() = truth[k + 1].bias - truth[k].bias;
    sum += w;
    sum_squares += w.cwiseAbs2();
    ++count;
  }
  const double expected[4] = {
      noise.gyro_density / std::sqrt(dt), noise.accel_density / std::sqrt(dt),
      noise.gyro_bias_walk * std::sqrt(dt), noise.accel_bias_walk * std::sqrt(dt)};
  for (int kind = 0; kind < 4; ++kind) {
    const double n = 3.0 * count;
    const double mean = sum.segment<3>(3 * kind).sum() / n;
    const double std_dev = std::sqrt(sum_squares.segment<3>(3 * kind).sum() / n - mean * mean);
    std::cout << "IMU noise kind " << kind << ": std " << std_dev << ", expected " << expected[kind]
              << " (" << n << " samples)\n";
    EXPECT_NEAR(std_dev / expected[kind], 1.0, 0.02);  // 7 sigma of 90000 samples
    EXPECT_NEAR(mean, 0.0, 5.0 * expected[kind] / std::sqrt(n));
  }
}

struct RangeErrorStats {
  long count = 0;
  long outliers = 0;
  double core_sum_squares = 0.0;
  double excess_sum = 0.0;

  void Add(double error, const UwbRangeNoise& noise) {
    ++count;
    if (error >= noise.outlier_min_m) {
      ++outliers;
      excess_sum += error - noise.outlier_min_m;
    } else {
      core_sum_squares += error * error;
    }
  }
  void Check(const UwbRangeNoise& noise, const std::string& what) const {
    const double fraction = static_cast<double>(outliers) / count;
    const double core_std = std::sqrt(core_sum_squares / (count - outliers));
    const double excess = excess_sum / outliers;
    std::cout << what << ": " << count << " ranges, outlier fraction " << fraction << ", core std "
              << core_std << ", mean excess " << excess << "\n";
    const double p = noise.outlier_fraction;
    EXPECT_NEAR(fraction, p, 5.0 * std::sqrt(p * (1.0 - p) / count)) << what;
    EXPECT_NEAR(core_std / noise.core_std, 1.0, 0.03) << what;
    EXPECT_NEAR(excess, noise.outlier_mean_excess_m,
                5.0 * noise.outlier_mean_excess_m / std::sqrt(outliers))
        << what;
  }
};

TEST(Sim3dTest, RangeErrorsHaveTheConfiguredCoreAndOutliers) {
  Sim3dConfig config = Short(60.0);
  config.anchor_range_rate_hz = 20.0;       // 28800 anchor ranges
  config.inter_robot_range_rate_hz = 40.0;  // 19200 inter-robot ranges
  const Sim3dTrial trial = Simulate(config, 21, 0);
  RangeErrorStats anchor, inter;
  for (const auto& [t, range] : All<AnchorRange>(trial)) {
    const Eigen::Vector3d tag =
        TagPosition(config, trial.Truth(range.robot, t), range.robot, range.tag);
    anchor.Add(range.range - (tag - config.anchors[range.anchor]).norm(),
               config.anchor_range_noise);
    EXPECT_EQ(range.variance,
              config.anchor_range_noise.core_std * config.anchor_range_noise.core_std);
  }
  for (const auto& [t, range] : All<RangeMeasurement>(trial)) {
    const Eigen::Vector3d a =
        TagPosition(config, trial.Truth(range.robot_i, t), range.robot_i, range.tag_a);
    const Eigen::Vector3d b =
        TagPosition(config, trial.Truth(range.robot_j, t), range.robot_j, range.tag_b);
    inter.Add(range.range - (a - b).norm(), config.inter_robot_range_noise);
  }
  anchor.Check(config.anchor_range_noise, "anchor ranges");
  inter.Check(config.inter_robot_range_noise, "inter-robot ranges");
}

// Counts per sensor from the rates, robots and pairs; every time on the IMU
// grid; robot 1 has no anchor ranges; ranges only on the ranging pairs,
// heard by both; the altimeter's error statistics.
TEST(Sim3dTest, SensorsSampleAtTheirRatesOnTheImuGrid) {
  const Sim3dConfig config = Short(30.0);
  const Sim3dTrial trial = Simulate(config, 4, 0);
  EXPECT_EQ(trial.num_steps(), 6000);
  EXPECT_EQ(All<ImuSample>(trial).size(), 3u * 6000);
  // One stream per (robot, tag, anchor), each with floor or ceil of rate *
  // duration samples; the 8 (pair, tag, tag) ranges at every 4 Hz epoch.
  const auto anchors = All<AnchorRange>(trial);
  const auto inter = All<RangeMeasurement>(trial);
  EXPECT_NEAR(anchors.size(), 24 * 1.41 * 30.0, 24.0);
  EXPECT_EQ(inter.size(), 8u * 4 * 30);
  for (const Sim3dEvent& event : trial.events) {
    if (std::holds_alternative<RangeMeasurement>(event.data)) {
      EXPECT_NEAR(event.time * 4.0, std::round(event.time * 4.0), 1e-9) << "not an epoch";
    }
  }
  EXPECT_EQ(All<AltimeterReading>(trial).size(), 3u * 300);
  for (const Sim3dEvent& event : trial.events) {
    EXPECT_NEAR(event.time * 200.0, std::round(event.time * 200.0), 1e-9);
  }
  for (const auto& [t, range] : anchors) {
    EXPECT_NE(range.robot, 1);
    EXPECT_TRUE(range.tag == 0 || range.tag == 1);
  }
  for (const auto& [t, range] : inter) {
    EXPECT_EQ(range.robot_i, 1);
    EXPECT_TRUE(range.robot_j == 2 || range.robot_j == 3);
    EXPECT_TRUE(range.heard_by_j);
  }
  double sum = 0.0, sum_squares = 0.0;
  for (const auto& [t, reading] : All<AltimeterReading>(trial)) {
    const double error = reading.height - Position(trial.Truth(reading.robot, t)).z() -
                         config.altimeter_biases[reading.robot - 1];
    sum += error / 900.0;
    sum_squares += error * error / 900.0;
    EXPECT_EQ(reading.variance, config.altimeter_std * config.altimeter_std);
  }
  EXPECT_NEAR(sum, 0.0, 5.0 * config.altimeter_std / 30.0);
  EXPECT_NEAR(std::sqrt(sum_squares) / config.altimeter_std, 1.0, 0.12);  // 5 sigma of 900
}

TEST(Sim3dTest, InitiatorOnlyRangesAreHeardByRobotIOnly) {
  Sim3dConfig config = Short(2.0);
  config.ranges_initiator_only = true;
  const Sim3dTrial trial = Simulate(config, 1, 0);
  const auto inter = All<RangeMeasurement>(trial);
  ASSERT_FALSE(inter.empty());
  for (const auto& [t, range] : inter) EXPECT_FALSE(range.heard_by_j);
}

// (That a slot is the last event of its instant, after that time's sensors,
// is the ordering test's: ExchangeSlot is the variant's last kind.)
TEST(Sim3dTest, ExchangeSlotsAreAtTheNearestImuStep) {
  const Sim3dTrial trial = Simulate(Short(2.0), 1, 0);  // 3 Hz
  std::vector<double> times;
  std::vector<long> indices;
  for (const auto& [t, slot] : All<ExchangeSlot>(trial)) {
    times.push_back(t);
    indices.push_back(slot.index);
  }
  EXPECT_THAT(times, ElementsAre(0.335, 0.665, 1.0, 1.335, 1.665, 2.0));
  EXPECT_THAT(indices, ElementsAre(0, 1, 2, 3, 4, 5));
}

TEST(Sim3dTest, EventsAreTimeOrderedWithImuSamplesFirstAtEachTime) {
  const Sim3dTrial trial = Simulate(Short(5.0), 3, 2);
  const auto time_then_kind = [](const Sim3dEvent& e) {
    return std::make_pair(e.time, e.data.index());
  };
  EXPECT_TRUE(std::is_sorted(trial.events.begin(), trial.events.end(),
                             [&](const Sim3dEvent& a, const Sim3dEvent& b) {
                               return time_then_kind(a) < time_then_kind(b);
                             }));
}

// ---------------------------------------------------------------------------
// Models.

// Noise-free measurements make every factor of sim3d_models vanish at the
// truth (given unit variance: a noise-free measurement's is 0, which a
// factor refuses).
TEST(Sim3dTest, FactorsOfNoiseFreeMeasurementsVanishAtTheTruth) {
  const Sim3dConfig config = NoiseFree(Short(10.0));
  const Sim3dTrial trial = Simulate(config, 5, 0);
  const auto residual = [&](const factors::Factor& factor, double t) {
    std::vector<const double*> parameters;
    for (const factors::BlockSpec& block : factor.blocks()) {
      EXPECT_EQ(block.key.part, 0);  // the pose
      parameters.push_back(trial.Truth(block.key.robot, t).pose.data());
    }
    double r = 1.0;
    EXPECT_TRUE(factor.Evaluate(parameters.data(), &r, nullptr));
    return std::abs(r);
  };
  double max_residual = 0.0;
  int checked = 0;
  for (const Sim3dEvent& event : trial.events) {
    if (auto range = std::get_if<AnchorRange>(&event.data)) {
      AnchorRange unit = *range;
      unit.variance = 1.0;
      max_residual = std::max(max_residual, residual(MakeRangeFactor(unit, config), event.time));
      EXPECT_THROW(MakeRangeFactor(*range, config), std::invalid_argument);
      ++checked;
    } else if (auto pair = std::get_if<RangeMeasurement>(&event.data)) {
      RangeMeasurement unit = *pair;
      unit.variance = 1.0;
      max_residual = std::max(max_residual, residual(MakeRangeFactor(unit, config), event.time));
      ++checked;
    } else if (auto reading = std::get_if<AltimeterReading>(&event.data)) {
      AltimeterReading unit = *reading;
      unit.variance = 1.0;
      max_residual = std::max(max_residual, residual(MakeAltitudeFactor(unit, config), event.time));
      ++checked;
    }
  }
  EXPECT_GT(checked, 300 + 200 + 300);
  EXPECT_LT(max_residual, 1e-9);
}

TEST(Sim3dTest, ModelsRejectMeasurementsOfUnknownSensors) {
  const Sim3dConfig config = Short(1.0);
  AnchorRange range;
  range.robot = 2;
  range.variance = 0.01;
  range.anchor = 6;
  EXPECT_THROW(MakeRangeFactor(range, config), std::invalid_argument);
  range.anchor = 0;
  range.tag = 2;
  EXPECT_THROW(MakeRangeFactor(range, config), std::invalid_argument);
  AltimeterReading reading;
  reading.robot = 4;
  reading.variance = 0.01;
  EXPECT_THROW(MakeAltitudeFactor(reading, config), std::invalid_argument);
  EXPECT_EQ(MakeImuModel(config).gravity(), factors::DefaultGravity());
  EXPECT_EQ(MakeImuModel(config).noise().accel_bias_walk, config.imu_noise.accel_bias_walk);
}

// X_0 (-) X_hat_0 ~ N(0, P_0) across trials, and MakeInitialBelief's layout.
TEST(Sim3dTest, TheInitialBeliefErrorHasTheInitialCovariance) {
  const Sim3dConfig config = Short(0.01);
  const int trials = 1000;
  Eigen::Matrix<double, 15, 1> mean = Eigen::Matrix<double, 15, 1>::Zero();
  Eigen::Matrix<double, 15, 1> second_moment = mean;
  Eigen::Matrix<double, 15, 15> p0;
  for (int m = 0; m < trials; ++m) {
    const Sim3dTrial trial = Simulate(config, 4, m);
    p0 = trial.initial_covariance;
    const filters::Belief belief = MakeInitialBelief(trial, {3});
    const filters::ImuState& x0 = trial.truth[2].front();
    lie::CompositeState truth;
    truth.Add<lie::SE23>(ImuPoseKey(3), x0.pose);
    truth.Add<lie::EuclideanX>(ImuBiasKey(3), Eigen::VectorXd(x0.bias));
    const Eigen::VectorXd e = truth.Minus(belief.mean);
    mean += e / trials;
    second_moment += e.cwiseAbs2() / trials;
  }
  for (int c = 0; c < 15; ++c) {
    const double sigma = std::sqrt(p0(c, c));
    EXPECT_NEAR(mean(c), 0.0, 4.0 * sigma / std::sqrt(trials)) << c;
    EXPECT_NEAR(second_moment(c) / p0(c, c), 1.0, 0.2) << c;  // 4.5 sigma of 1000 samples
  }
  const filters::Belief belief = MakeInitialBelief(Simulate(config, 4, 0), {1, 3});
  EXPECT_THAT(belief.mean.Keys(),
              ElementsAre(ImuPoseKey(1), ImuBiasKey(1), ImuPoseKey(3), ImuBiasKey(3)));
  EXPECT_EQ(belief.covariance.bottomRightCorner(15, 15), p0);
  EXPECT_TRUE(belief.covariance.topRightCorner(15, 15).isZero());
}

// ---------------------------------------------------------------------------
// Determinism.

bool SameEvents(const Sim3dTrial& a, const Sim3dTrial& b) {
  if (a.events.size() != b.events.size()) return false;
  for (size_t k = 0; k < a.events.size(); ++k) {
    const Sim3dEvent& x = a.events[k];
    const Sim3dEvent& y = b.events[k];
    if (x.time != y.time || x.data.index() != y.data.index()) return false;
    if (const auto* imu = std::get_if<ImuSample>(&x.data)) {
      if (imu->input() != std::get<ImuSample>(y.data).input()) return false;
    } else if (const auto* range = std::get_if<AnchorRange>(&x.data)) {
      if (range->range != std::get<AnchorRange>(y.data).range) return false;
    } else if (const auto* pair = std::get_if<RangeMeasurement>(&x.data)) {
      if (pair->range != std::get<RangeMeasurement>(y.data).range) return false;
    } else if (const auto* reading = std::get_if<AltimeterReading>(&x.data)) {
      if (reading->height != std::get<AltimeterReading>(y.data).height) return false;
    }
  }
  for (size_t r = 0; r < a.initial_mean.size(); ++r) {
    if (a.initial_mean[r].pose != b.initial_mean[r].pose) return false;
    if (a.initial_mean[r].bias != b.initial_mean[r].bias) return false;
  }
  return true;
}

TEST(Sim3dTest, SameSeedAndTrialGiveTheSameDataOthersDiffer) {
  const Sim3dConfig config = Short(2.0);
  const Sim3dTrial a = Simulate(config, 5, 3);
  EXPECT_TRUE(SameEvents(a, Simulate(config, 5, 3)));
  EXPECT_FALSE(SameEvents(a, Simulate(config, 5, 4)));
  EXPECT_FALSE(SameEvents(a, Simulate(config, 6, 3)));
}

TEST(Sim3dTest, TheTruthAndTheImuDoNotDependOnTheOtherSensors) {
  const Sim3dConfig config = Short(2.0);
  Sim3dConfig other = config;
  other.anchor_range_noise.core_std = 0.0;
  other.inter_robot_range_noise.outlier_fraction = 0.5;
  other.altimeter_std = 1.0;
  other.anchor_robots = {1, 2, 3};  // more range draws
  other.altimeter_rate_hz = 5.0;    // fewer altimeter draws
  const Sim3dTrial a = Simulate(config, 9, 1);
  const Sim3dTrial b = Simulate(other, 9, 1);
  for (int r = 0; r < 3; ++r) {
    for (size_t k = 0; k < a.truth[r].size(); ++k) {
      ASSERT_EQ(a.truth[r][k].pose, b.truth[r][k].pose);
      ASSERT_EQ(a.truth[r][k].bias, b.truth[r][k].bias);
    }
    EXPECT_EQ(a.initial_mean[r].pose, b.initial_mean[r].pose);
  }
  const auto imu_a = All<ImuSample>(a);
  const auto imu_b = All<ImuSample>(b);
  ASSERT_EQ(imu_a.size(), imu_b.size());
  for (size_t k = 0; k < imu_a.size(); ++k) {
    ASSERT_EQ(imu_a[k].second.input(), imu_b[k].second.input());
  }
}

// ---------------------------------------------------------------------------
// Configuration.

TEST(Sim3dTest, BadConfigurationsAreRejectedNamingTheField) {
  const auto message = [](const Sim3dConfig& config) {
    try {
      Validate(config);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const Sim3dConfig good = Short(1.0);
  EXPECT_EQ(message(good), "accepted");
  // (field named in the message, how the configuration is spoiled)
  const std::vector<std::pair<std::string, std::function<void(Sim3dConfig*)>>> cases = {
      {"comm_rate_hz", [](Sim3dConfig* c) { c->comm_rate_hz = 400.0; }},
      {"anchor_range_rate_hz", [](Sim3dConfig* c) { c->anchor_range_rate_hz = 0.0; }},
      {"duration_s", [](Sim3dConfig* c) { c->duration_s = std::nan(""); }},
      {"anchor_robots", [](Sim3dConfig* c) { c->anchor_robots = {4}; }},
      {"ranging_pairs",
       [](Sim3dConfig* c) {
         c->ranging_pairs = {{1, 2}, {2, 1}};
       }},
      {"ranging_pairs",
       [](Sim3dConfig* c) {
         c->ranging_pairs = {{2, 2}};
       }},
      {"tag_lever_arms", [](Sim3dConfig* c) { c->num_robots = 4; }},
      {"altimeter_biases", [](Sim3dConfig* c) { c->altimeter_biases.pop_back(); }},
      {"imu_noise.accel_bias_walk", [](Sim3dConfig* c) { c->imu_noise.accel_bias_walk = -1.0; }},
      {"inter_robot_range_noise.outlier_fraction",
       [](Sim3dConfig* c) { c->inter_robot_range_noise.outlier_fraction = 1.5; }},
      {"anchor_range_noise.core_std",
       [](Sim3dConfig* c) { c->anchor_range_noise.core_std = -0.1; }},
      {"initial_position_std", [](Sim3dConfig* c) { c->initial_position_std = INFINITY; }},
      {"cell_margin_m", [](Sim3dConfig* c) { c->cell_margin_m = 2.0; }},
      {"height_margin_m", [](Sim3dConfig* c) { c->height_margin_m = 0.8; }},
      {"max_speed_mps", [](Sim3dConfig* c) { c->max_speed_mps = 0.0; }},
      {"num_robots", [](Sim3dConfig* c) { c->num_robots = 0; }},
  };
  for (const auto& [field, spoil] : cases) {
    Sim3dConfig config = good;
    spoil(&config);
    EXPECT_THAT(message(config), HasSubstr("Sim3dConfig." + field));
    EXPECT_THROW(Simulate(config, 1, 0), std::invalid_argument) << field;
  }
}

TEST(Sim3dTest, ScenarioIsThePapersExperiment) {
  const Sim3dConfig config = Scenario3d("miluv_0b", 2.0);
  EXPECT_EQ(config.num_robots, 3);
  EXPECT_EQ(config.comm_rate_hz, 2.0);
  EXPECT_THAT(config.edges, ElementsAre(Pair(1, 2), Pair(1, 3)));
  EXPECT_THAT(config.anchor_robots, ElementsAre(2, 3));
  EXPECT_THAT(config.ranging_pairs, ElementsAre(Pair(1, 2), Pair(1, 3)));
  EXPECT_FALSE(config.ranges_initiator_only);
  EXPECT_EQ(config.anchors.size(), 6u);
  EXPECT_EQ(Scenario3d("miluv_0b").comm_rate_hz, 3.0);
  EXPECT_THROW(Scenario3d("S1"), std::invalid_argument);
  try {
    Scenario3d("miluv_0b", -2.0);
    ADD_FAILURE() << "a negative rate was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("comm_rate_hz"));
  }
}

TEST(Sim3dTest, TruthLookupRejectsTimesOffTheGrid) {
  const Sim3dTrial trial = Simulate(Short(0.5), 1, 0);
  EXPECT_NO_THROW(trial.Truth(3, 0.5));
  EXPECT_EQ(&trial.Truth(2, 0.25), &trial.truth[1][50]);
  EXPECT_EQ(trial.StepAt(0.25), 50);
  EXPECT_THROW(trial.StepAt(-0.005), std::out_of_range);
  EXPECT_THROW(trial.Truth(2, 0.5025), std::out_of_range);
  EXPECT_THROW(trial.Truth(2, 0.505), std::out_of_range);
  EXPECT_THROW(trial.Truth(4, 0.1), std::out_of_range);
}

// ---------------------------------------------------------------------------
// The defaults are MILUV's configuration files.

const std::string kMiluvRoot = DCLIPSE_SHARED_DIR "/datasets/miluv";

TEST(Sim3dMiluvTest, TheDefaultsAreMiluvsConfiguration) {
  if (!std::filesystem::exists(kMiluvRoot + "/config")) {
    GTEST_SKIP() << "MILUV configuration not found: " << kMiluvRoot
                 << "/config is absent, so the defaults cannot be compared with it";
  }
  const MiluvConfig miluv = ReadMiluvConfig(kMiluvRoot);
  const Sim3dConfig config;
  const std::map<int, Eigen::Vector3d>& anchors = miluv.anchors.at("0b");
  ASSERT_EQ(anchors.size(), config.anchors.size());
  for (size_t m = 0; m < config.anchors.size(); ++m) {
    EXPECT_EQ(anchors.at(static_cast<int>(m)), config.anchors[m]) << "anchor " << m;
  }
  for (int k = 1; k <= 3; ++k) {
    const std::string robot = "ifo00" + std::to_string(k);
    const std::map<int, Eigen::Vector3d>& tags = miluv.tags.at(robot);
    ASSERT_EQ(tags.size(), 2u) << robot;
    for (int a = 0; a < 2; ++a) {
      EXPECT_EQ(tags.at(10 * k + a), config.tag_lever_arms[k - 1][a]) << robot << " tag " << a;
    }
    EXPECT_EQ(miluv.height_bias.at(robot), config.altimeter_biases[k - 1]) << robot;
  }
  const MiluvImuConfig& imu = miluv.imu.at("ifo001");
  EXPECT_EQ(imu.gyro_noise_density, config.imu_noise.gyro_density);
  EXPECT_EQ(imu.accel_noise_density, config.imu_noise.accel_density);
  EXPECT_EQ(imu.gyro_random_walk, config.imu_noise.gyro_bias_walk);
  EXPECT_EQ(imu.accel_random_walk, config.imu_noise.accel_bias_walk);
  EXPECT_EQ(imu.update_rate_hz, config.imu_rate_hz);
}

}  // namespace
}  // namespace dclipse::datasets
