#include "experiments/sim2d_trial.h"

#include <variant>

#include "datasets/sim2d_models.h"

namespace dclipse::experiments {

std::shared_ptr<const consensus::RobotModel> MakePlanarRobot(const datasets::Sim2dConfig& config) {
  // The zero RMI's variance rate: the simulator's motion envelope.
  const double max_speed = config.mean_speed_mps * (1.0 + config.speed_variation);
  return std::make_shared<consensus::PlanarUnicycleRobot>(
      datasets::MakeUnicycleModel(config),
      Eigen::Vector3d(config.max_turn_rate * config.max_turn_rate, max_speed * max_speed,
                      max_speed * max_speed));
}

std::function<std::unique_ptr<Trial>(int)> Sim2dTrials(const datasets::Sim2dConfig& config,
                                                       std::uint64_t seed) {
  datasets::Validate(config);
  return [config, seed](int m) -> std::unique_ptr<Trial> {
    return std::make_unique<Sim2dTeamTrial>(datasets::Simulate(config, seed, m));
  };
}

Sim2dTeamTrial::Sim2dTeamTrial(datasets::Sim2dTrial trial)
    : trial_(std::move(trial)), model_(MakePlanarRobot(trial_.config)) {}

filters::Belief Sim2dTeamTrial::InitialBelief(const std::vector<int>& robots) const {
  return datasets::MakeInitialBelief(trial_, robots);
}

lie::BlockValue Sim2dTeamTrial::TruePose(int robot, double t) const {
  return lie::GroupValue<lie::SE2>{trial_.Truth(robot, t)};
}

void Sim2dTeamTrial::ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const {
  const datasets::Sim2dConfig& config = trial_.config;
  TeamEvent out;
  for (const datasets::Event& event : trial_.events) {
    out.time = event.time;
    std::visit(
        Overloaded{
            [&](const datasets::Odometry& odometry) {
              out.data = RobotInput{odometry.robot, odometry.input, odometry.dt};
            },
            [&](const datasets::RangeMeasurement& range) {
              RobotMeasurement measurement;
              measurement.factor = std::make_shared<factors::InterRobotRange<lie::SE2>>(
                  datasets::MakeRangeFactor(range, config));
              measurement.observers = {range.robot_i};
              if (range.heard_by_j) measurement.observers.push_back(range.robot_j);
              out.data = std::move(measurement);
            },
            [&](const datasets::GpsMeasurement& gps) {
              out.data = RobotMeasurement{
                  std::make_shared<factors::GlobalPosition<lie::SE2>>(datasets::MakeGpsFactor(gps)),
                  {gps.robot}};
            },
            [&](const datasets::ExchangeSlot& slot) { out.data = ExchangeSlot{slot.index}; },
        },
        event.data);
    visit(out);
  }
}

}  // namespace dclipse::experiments
