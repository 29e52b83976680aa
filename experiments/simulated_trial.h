// The simulators' trials (datasets/sim2d.h, datasets/sim3d.h) as the
// estimators see them (experiments/trial.h):
//
//   2D                                  3D
//   odometry  -> robot r's input        IMU sample -> robot r's input [gyro; accel]
//   range     -> InterRobotRange<SE2>   anchor range -> RangeToAnchor<SE23>, its robot
//   GPS       -> GlobalPosition<SE2>    inter-robot range -> InterRobotRange<SE23>
//                                       altimeter -> Altitude<SE23>, its robot
//   exchange slot k -> exchange slot k (both)
//
// An inter-robot range is observed by robot i and, if it heard it, robot j;
// the factors are the simulators' own models (datasets/sim2d_models.h,
// datasets/sim3d_models.h). Every robot of a 2D trial is a
// consensus::PlanarUnicycleRobot, of a 3D trial a consensus::ImuRobot, each
// with the configuration's noise and, for its zero RMI, the simulator's
// motion envelope as the variance rate.
#ifndef DCLIPSE_EXPERIMENTS_SIMULATED_TRIAL_H_
#define DCLIPSE_EXPERIMENTS_SIMULATED_TRIAL_H_

#include <cstdint>
#include <functional>
#include <memory>

#include "datasets/sim2d.h"
#include "datasets/sim3d.h"
#include "experiments/trial.h"

namespace dclipse::experiments {

// Data: datasets::Sim2dTrial or datasets::Sim3dTrial.
template <class Data>
class SimulatedTrial final : public Trial {
 public:
  explicit SimulatedTrial(Data data);

  int num_robots() const override { return data_.config.num_robots; }
  consensus::TeamModels robot_models() const override {
    return consensus::SameModel(model_, num_robots());
  }
  std::vector<std::pair<int, int>> edges() const override { return data_.config.edges; }
  filters::Belief InitialBelief(const std::vector<int>& robots) const override;
  lie::BlockValue TruePose(int robot, double t) const override;
  void ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const override;

  const Data& data() const { return data_; }

 private:
  Data data_;
  std::shared_ptr<const consensus::RobotModel> model_;
};

using Sim2dTeamTrial = SimulatedTrial<datasets::Sim2dTrial>;
using Sim3dTeamTrial = SimulatedTrial<datasets::Sim3dTrial>;

// Trial m of a study, datasets::Simulate(config, seed, m); throws
// std::invalid_argument naming the field if the configuration is invalid.
std::function<std::unique_ptr<Trial>(int)> SimulatedTrials(const datasets::Sim2dConfig& config,
                                                           std::uint64_t seed);
std::function<std::unique_ptr<Trial>(int)> SimulatedTrials(const datasets::Sim3dConfig& config,
                                                           std::uint64_t seed);

// The robot model of a configuration (shared by its trials). The zero RMI's
// variance rate per second: 2D, the squared turn-rate and speed bounds;
// 3D over [phi; v; r; b_g; b_a], (twice the yaw-rate bound)^2 for the
// attitude (roll and pitch follow the acceleration), (max speed * 2 pi /
// 4 s)^2 for the velocity, the squared speed bound for the position, the
// bias random walks' densities squared.
std::shared_ptr<const consensus::RobotModel> MakeRobotModel(const datasets::Sim2dConfig& config);
std::shared_ptr<const consensus::RobotModel> MakeRobotModel(const datasets::Sim3dConfig& config);
// The 3D one for any IMU and motion bounds (also the MILUV trials').
std::shared_ptr<const consensus::RobotModel> MakeImuRobotModel(const filters::ImuModel& imu,
                                                               double max_speed_mps,
                                                               double max_yaw_rate);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_SIMULATED_TRIAL_H_
