// The estimators' models of the 2D simulator's data: the factors of
// factors/ for its measurements and the unicycle process model with its
// noise, built once here so that the centralized EKF, the batch estimator
// and the distributed agents use exactly the same ones. Robot r's pose is
// the block (r, 0).
#ifndef DCLIPSE_EXPERIMENTS_SIM2D_MODELS_H_
#define DCLIPSE_EXPERIMENTS_SIM2D_MODELS_H_

#include "datasets/sim2d.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "filters/unicycle.h"
#include "lie/composite.h"

namespace dclipse::experiments {

inline lie::BlockKey PoseKey(int robot) { return lie::BlockKey{robot, 0}; }

filters::UnicycleModel MakeUnicycleModel(const datasets::Sim2dConfig& config);

factors::InterRobotRange<lie::SE2> MakeRangeFactor(const datasets::RangeMeasurement& range,
                                                   const datasets::Sim2dConfig& config);

factors::GlobalPosition<lie::SE2> MakeGpsFactor(const datasets::GpsMeasurement& gps);

// The shared initial belief of the given robots (ascending ids): their
// initial means, block-diagonal covariance.
struct InitialBelief {
  lie::CompositeState mean;
  Eigen::MatrixXd covariance;
};
InitialBelief MakeInitialBelief(const datasets::Sim2dTrial& trial, const std::vector<int>& robots);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_SIM2D_MODELS_H_
