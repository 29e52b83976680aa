#include "experiments/simulated_trial.h"

#include <cmath>
#include <variant>

#include "datasets/sim2d_models.h"
#include "datasets/sim3d_models.h"

namespace dclipse::experiments {
namespace {

// The measurement of an inter-robot range (either dimension).
template <class FactorType, class Range>
RobotMeasurement InterRobot(const Range& range, FactorType factor) {
  RobotMeasurement measurement;
  measurement.factor = std::make_shared<FactorType>(std::move(factor));
  // Built at its size: one allocation, not two.
  measurement.observers = range.heard_by_j ? std::vector<int>{range.robot_i, range.robot_j}
                                           : std::vector<int>{range.robot_i};
  return measurement;
}

// A measurement that only its robot has.
template <class FactorType>
RobotMeasurement Local(int robot, FactorType factor) {
  return RobotMeasurement{std::make_shared<FactorType>(std::move(factor)), {robot}};
}

TeamEvent::Data Convert(const datasets::Event& event, const datasets::Sim2dConfig& config) {
  return std::visit(Overloaded{
                        [&](const datasets::Odometry& odometry) -> TeamEvent::Data {
                          return RobotInput{odometry.robot, odometry.input, odometry.dt};
                        },
                        [&](const datasets::RangeMeasurement& range) -> TeamEvent::Data {
                          return InterRobot(range, datasets::MakeRangeFactor(range, config));
                        },
                        [&](const datasets::GpsMeasurement& gps) -> TeamEvent::Data {
                          return Local(gps.robot, datasets::MakeGpsFactor(gps));
                        },
                        [&](const datasets::ExchangeSlot& slot) -> TeamEvent::Data {
                          return ExchangeSlot{slot.index};
                        },
                    },
                    event.data);
}

TeamEvent::Data Convert(const datasets::Sim3dEvent& event, const datasets::Sim3dConfig& config) {
  return std::visit(Overloaded{
                        [&](const datasets::ImuSample& imu) -> TeamEvent::Data {
                          return RobotInput{imu.robot, imu.input(), imu.dt};
                        },
                        [&](const datasets::AnchorRange& range) -> TeamEvent::Data {
                          return Local(range.robot, datasets::MakeRangeFactor(range, config));
                        },
                        [&](const datasets::RangeMeasurement& range) -> TeamEvent::Data {
                          return InterRobot(range, datasets::MakeRangeFactor(range, config));
                        },
                        [&](const datasets::AltimeterReading& reading) -> TeamEvent::Data {
                          return Local(reading.robot,
                                       datasets::MakeAltitudeFactor(reading, config));
                        },
                        [&](const datasets::ExchangeSlot& slot) -> TeamEvent::Data {
                          return ExchangeSlot{slot.index};
                        },
                    },
                    event.data);
}

lie::BlockValue PoseOf(const lie::SE2::Element& truth) { return lie::GroupValue<lie::SE2>{truth}; }
lie::BlockValue PoseOf(const filters::ImuState& truth) {
  return lie::GroupValue<lie::SE23>{truth.pose};
}

template <class Config>
std::function<std::unique_ptr<Trial>(int)> TrialsOf(const Config& config, std::uint64_t seed) {
  datasets::Validate(config);
  return [config, seed](int m) -> std::unique_ptr<Trial> {
    auto trial = std::make_unique<SimulatedTrial<decltype(datasets::Simulate(config, seed, m))>>(
        datasets::Simulate(config, seed, m));
    trial->set_key({seed, m});
    return trial;
  };
}

}  // namespace

template <class Data>
SimulatedTrial<Data>::SimulatedTrial(Data data)
    : data_(std::move(data)), model_(MakeRobotModel(data_.config)) {}

template <class Data>
filters::Belief SimulatedTrial<Data>::InitialBelief(const std::vector<int>& robots) const {
  return datasets::MakeInitialBelief(data_, robots);
}

template <class Data>
lie::BlockValue SimulatedTrial<Data>::TruePose(int robot, double t) const {
  return PoseOf(data_.Truth(robot, t));
}

template <class Data>
void SimulatedTrial<Data>::ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const {
  TeamEvent out;
  for (const auto& event : data_.events) {
    out.time = event.time;
    out.data = Convert(event, data_.config);
    visit(out);
  }
}

template class SimulatedTrial<datasets::Sim2dTrial>;
template class SimulatedTrial<datasets::Sim3dTrial>;

std::function<std::unique_ptr<Trial>(int)> SimulatedTrials(const datasets::Sim2dConfig& config,
                                                           std::uint64_t seed) {
  return TrialsOf(config, seed);
}

std::function<std::unique_ptr<Trial>(int)> SimulatedTrials(const datasets::Sim3dConfig& config,
                                                           std::uint64_t seed) {
  return TrialsOf(config, seed);
}

std::shared_ptr<const consensus::RobotModel> MakeRobotModel(const datasets::Sim2dConfig& config) {
  const double max_speed = config.mean_speed_mps * (1.0 + config.speed_variation);
  return std::make_shared<consensus::PlanarUnicycleRobot>(
      datasets::MakeUnicycleModel(config),
      Eigen::Vector3d(config.max_turn_rate * config.max_turn_rate, max_speed * max_speed,
                      max_speed * max_speed));
}

std::shared_ptr<const consensus::RobotModel> MakeRobotModel(const datasets::Sim3dConfig& config) {
  return MakeImuRobotModel(datasets::MakeImuModel(config), config.max_speed_mps,
                           config.max_yaw_rate);
}

std::shared_ptr<const consensus::RobotModel> MakeImuRobotModel(const filters::ImuModel& imu,
                                                               double max_speed_mps,
                                                               double max_yaw_rate) {
  const double attitude_rate = 2.0 * max_yaw_rate;
  const double acceleration = max_speed_mps * 2.0 * M_PI / 4.0;
  const double gyro_walk = imu.noise().gyro_bias_walk;
  const double accel_walk = imu.noise().accel_bias_walk;
  filters::ImuPreintegrator::VarianceRate rate;
  rate << Eigen::Vector3d::Constant(attitude_rate * attitude_rate),
      Eigen::Vector3d::Constant(acceleration * acceleration),
      Eigen::Vector3d::Constant(max_speed_mps * max_speed_mps),
      Eigen::Vector3d::Constant(gyro_walk * gyro_walk),
      Eigen::Vector3d::Constant(accel_walk * accel_walk);
  return std::make_shared<consensus::ImuRobot>(imu, rate);
}

}  // namespace dclipse::experiments
