// The 2D simulator's trial (datasets/sim2d.h) as the estimators see it
// (experiments/trial.h):
//   odometry          -> robot r's input [omega, v];
//   range             -> an InterRobotRange<SE2> factor, observed by robot i
//                        and, if it heard it, robot j;
//   GPS               -> a GlobalPosition<SE2> factor, observed by its robot;
//   exchange slot k   -> exchange slot k.
// Every robot is a consensus::PlanarUnicycleRobot with the configuration's
// noise, whose zero RMI's variance rate is the simulator's motion envelope.
#ifndef DCLIPSE_EXPERIMENTS_SIM2D_TRIAL_H_
#define DCLIPSE_EXPERIMENTS_SIM2D_TRIAL_H_

#include <cstdint>
#include <functional>
#include <memory>

#include "datasets/sim2d.h"
#include "experiments/trial.h"

namespace dclipse::experiments {

class Sim2dTeamTrial final : public Trial {
 public:
  explicit Sim2dTeamTrial(datasets::Sim2dTrial trial);

  int num_robots() const override { return trial_.config.num_robots; }
  std::shared_ptr<const consensus::RobotModel> robot_model() const override { return model_; }
  std::vector<std::pair<int, int>> edges() const override { return trial_.config.edges; }
  filters::Belief InitialBelief(const std::vector<int>& robots) const override;
  lie::BlockValue TruePose(int robot, double t) const override;
  void ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const override;

  const datasets::Sim2dTrial& data() const { return trial_; }

 private:
  datasets::Sim2dTrial trial_;
  std::shared_ptr<const consensus::RobotModel> model_;
};

// Trial m of a 2D study, datasets::Simulate(config, seed, m); throws
// std::invalid_argument naming the field if the configuration is invalid.
std::function<std::unique_ptr<Trial>(int)> Sim2dTrials(const datasets::Sim2dConfig& config,
                                                       std::uint64_t seed);

// The planar robot model of a 2D configuration (shared by its trials).
std::shared_ptr<const consensus::RobotModel> MakePlanarRobot(const datasets::Sim2dConfig& config);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_SIM2D_TRIAL_H_
