#include "datasets/sim3d_models.h"

#include <stdexcept>
#include <string>

namespace dclipse::datasets {
namespace {

const Eigen::Vector3d& LeverArm(const Sim3dConfig& config, int robot, int tag) {
  if (robot < 1 || robot > static_cast<int>(config.tag_lever_arms.size()) || tag < 0 || tag > 1) {
    throw std::invalid_argument("sim3d models: no tag " + std::to_string(tag) + " on robot " +
                                std::to_string(robot));
  }
  return config.tag_lever_arms[robot - 1][tag];
}

}  // namespace

filters::ImuModel MakeImuModel(const Sim3dConfig& config) {
  return filters::ImuModel(config.imu_noise, factors::DefaultGravity());
}

factors::RangeToAnchor<lie::SE23> MakeRangeFactor(const AnchorRange& range,
                                                  const Sim3dConfig& config) {
  if (range.anchor < 0 || range.anchor >= static_cast<int>(config.anchors.size())) {
    throw std::invalid_argument("sim3d models: no anchor " + std::to_string(range.anchor));
  }
  return factors::RangeToAnchor<lie::SE23>(ImuPoseKey(range.robot), range.range,
                                           config.anchors[range.anchor], range.variance,
                                           LeverArm(config, range.robot, range.tag));
}

factors::InterRobotRange<lie::SE23> MakeRangeFactor(const RangeMeasurement& range,
                                                    const Sim3dConfig& config) {
  return factors::InterRobotRange<lie::SE23>(
      ImuPoseKey(range.robot_i), ImuPoseKey(range.robot_j), range.range, range.variance,
      LeverArm(config, range.robot_i, range.tag_a), LeverArm(config, range.robot_j, range.tag_b));
}

factors::Altitude<lie::SE23> MakeAltitudeFactor(const AltimeterReading& reading,
                                                const Sim3dConfig& config) {
  if (reading.robot < 1 || reading.robot > static_cast<int>(config.altimeter_biases.size())) {
    throw std::invalid_argument("sim3d models: no altimeter on robot " +
                                std::to_string(reading.robot));
  }
  return factors::Altitude<lie::SE23>(ImuPoseKey(reading.robot), reading.height, reading.variance,
                                      config.altimeter_biases[reading.robot - 1]);
}

filters::Belief MakeImuBelief(const std::vector<int>& robots,
                              const std::function<filters::ImuState(int)>& mean_of,
                              const Eigen::Matrix<double, 15, 15>& p0) {
  filters::Belief belief;
  const Eigen::Index n = 15 * static_cast<Eigen::Index>(robots.size());
  belief.covariance = Eigen::MatrixXd::Zero(n, n);
  for (size_t k = 0; k < robots.size(); ++k) {
    const filters::ImuState mean = mean_of(robots[k]);
    belief.mean.Add<lie::SE23>(ImuPoseKey(robots[k]), mean.pose);
    belief.mean.Add<lie::EuclideanX>(ImuBiasKey(robots[k]), Eigen::VectorXd(mean.bias));
    belief.covariance.block<15, 15>(15 * k, 15 * k) = p0;
  }
  return belief;
}

filters::Belief MakeInitialBelief(const Sim3dTrial& trial, const std::vector<int>& robots) {
  return MakeImuBelief(
      robots, [&](int robot) { return trial.initial_mean.at(robot - 1); },
      trial.initial_covariance);
}

}  // namespace dclipse::datasets
