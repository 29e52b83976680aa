#include "datasets/sim2d_models.h"

namespace dclipse::datasets {

filters::UnicycleModel MakeUnicycleModel(const Sim2dConfig& config) {
  return filters::UnicycleModel(
      filters::UnicycleNoise{config.gyro_std, config.speed_std, config.lateral_std});
}

factors::InterRobotRange<lie::SE2> MakeRangeFactor(const RangeMeasurement& range,
                                                   const Sim2dConfig& config) {
  return factors::InterRobotRange<lie::SE2>(
      PoseKey(range.robot_i), PoseKey(range.robot_j), range.range, range.variance,
      config.tag_lever_arms.at(range.tag_a), config.tag_lever_arms.at(range.tag_b));
}

factors::GlobalPosition<lie::SE2> MakeGpsFactor(const GpsMeasurement& gps) {
  return factors::GlobalPosition<lie::SE2>(PoseKey(gps.robot), gps.position, gps.covariance);
}

filters::Belief MakeInitialBelief(const Sim2dTrial& trial, const std::vector<int>& robots) {
  filters::Belief belief;
  belief.covariance = Eigen::MatrixXd::Zero(3 * robots.size(), 3 * robots.size());
  for (size_t k = 0; k < robots.size(); ++k) {
    belief.mean.Add<lie::SE2>(PoseKey(robots[k]), trial.initial_mean.at(robots[k] - 1));
    belief.covariance.block<3, 3>(3 * k, 3 * k) = trial.initial_covariance;
  }
  return belief;
}

}  // namespace dclipse::datasets
