#include "experiments/simulated_trial.h"

#include <cmath>
#include <variant>

#include "datasets/sim2d_models.h"
#include "datasets/sim3d_models.h"

namespace dclipse::experiments {
namespace {

// Where a pass over the events (ForEachEvent) builds each measurement's
// factor: in the storage of the previous factor of its type when no consumer
// kept that one (its use count is back to the slot's own), fresh otherwise.
// An estimator that only updates on a measurement (every EKF) then costs no
// heap allocation per range; one that keeps the factor (the batch, a window,
// the joint update's pending factors) keeps it unchanged, and the next factor
// gets storage of its own. A pass runs on one thread, and its consumers do
// not release a factor from another thread while it runs.
template <class FactorType>
class FactorSlot {
 public:
  std::shared_ptr<const factors::Factor> Hold(FactorType&& factor) {
    if (slot_ != nullptr && slot_.use_count() == 1) {
      *slot_ = std::move(factor);
    } else {
      slot_ = std::make_shared<FactorType>(std::move(factor));
    }
    return slot_;
  }

 private:
  std::shared_ptr<FactorType> slot_;
};

// Writes the events of one pass into one TeamEvent, reusing what it held: a
// measurement's observers go into the previous measurement's list.
class EventWriter {
 public:
  void Write(const datasets::Event& event, const datasets::Sim2dConfig& config, TeamEvent& out) {
    out.time = event.time;
    std::visit(Overloaded{
                   [&](const datasets::Odometry& odometry) {
                     out.data = RobotInput{odometry.robot, odometry.input, odometry.dt};
                   },
                   [&](const datasets::RangeMeasurement& range) {
                     InterRobot(range, datasets::MakeRangeFactor(range, config), range_2d_, out);
                   },
                   [&](const datasets::GpsMeasurement& gps) {
                     Local(gps.robot, datasets::MakeGpsFactor(gps), gps_2d_, out);
                   },
                   [&](const datasets::ExchangeSlot& slot) { out.data = ExchangeSlot{slot.index}; },
               },
               event.data);
  }

  void Write(const datasets::Sim3dEvent& event, const datasets::Sim3dConfig& config,
             TeamEvent& out) {
    out.time = event.time;
    std::visit(Overloaded{
                   [&](const datasets::ImuSample& imu) {
                     out.data = RobotInput{imu.robot, imu.input(), imu.dt};
                   },
                   [&](const datasets::AnchorRange& range) {
                     Local(range.robot, datasets::MakeRangeFactor(range, config), anchor_3d_, out);
                   },
                   [&](const datasets::RangeMeasurement& range) {
                     InterRobot(range, datasets::MakeRangeFactor(range, config), range_3d_, out);
                   },
                   [&](const datasets::AltimeterReading& reading) {
                     Local(reading.robot, datasets::MakeAltitudeFactor(reading, config),
                           altitude_3d_, out);
                   },
                   [&](const datasets::ExchangeSlot& slot) { out.data = ExchangeSlot{slot.index}; },
               },
               event.data);
  }

  // Drops the pass's hold on the factor it delivered last, so that its slot
  // can be reused once the consumer is done with it.
  static void Release(TeamEvent& out) {
    if (auto* measurement = std::get_if<RobotMeasurement>(&out.data)) measurement->factor.reset();
  }

 private:
  static RobotMeasurement& MeasurementIn(TeamEvent& out) {
    if (auto* measurement = std::get_if<RobotMeasurement>(&out.data)) return *measurement;
    return out.data.emplace<RobotMeasurement>();
  }

  // An inter-robot range (either dimension): robot i has it and, if it heard
  // it, robot j.
  template <class FactorType, class Range>
  static void InterRobot(const Range& range, FactorType factor, FactorSlot<FactorType>& slot,
                         TeamEvent& out) {
    RobotMeasurement& measurement = MeasurementIn(out);
    measurement.factor = slot.Hold(std::move(factor));
    measurement.observers.clear();
    measurement.observers.push_back(range.robot_i);
    if (range.heard_by_j) measurement.observers.push_back(range.robot_j);
  }

  // A measurement that only its robot has.
  template <class FactorType>
  static void Local(int robot, FactorType factor, FactorSlot<FactorType>& slot, TeamEvent& out) {
    RobotMeasurement& measurement = MeasurementIn(out);
    measurement.factor = slot.Hold(std::move(factor));
    measurement.observers.assign(1, robot);
  }

  FactorSlot<factors::InterRobotRange<lie::SE2>> range_2d_;
  FactorSlot<factors::GlobalPosition<lie::SE2>> gps_2d_;
  FactorSlot<factors::RangeToAnchor<lie::SE23>> anchor_3d_;
  FactorSlot<factors::InterRobotRange<lie::SE23>> range_3d_;
  FactorSlot<factors::Altitude<lie::SE23>> altitude_3d_;
};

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
  EventWriter writer;
  TeamEvent out;
  for (const auto& event : data_.events) {
    writer.Write(event, data_.config, out);
    visit(out);
    EventWriter::Release(out);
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
