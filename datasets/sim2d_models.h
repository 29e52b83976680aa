// The estimators' models of the 2D simulator's data: the factors of
// factors/ for its measurements and the unicycle process model with its
// noise, built once here so that the centralized EKF, the batch estimator
// and the distributed agents use exactly the same ones. Robot r's pose is
// the block (r, 0).
#ifndef DCLIPSE_DATASETS_SIM2D_MODELS_H_
#define DCLIPSE_DATASETS_SIM2D_MODELS_H_

#include "datasets/sim2d.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "filters/ekf.h"
#include "filters/unicycle.h"
#include "lie/composite.h"

namespace dclipse::datasets {

inline lie::BlockKey PoseKey(int robot) { return lie::BlockKey{robot, 0}; }

filters::UnicycleModel MakeUnicycleModel(const Sim2dConfig& config);

factors::InterRobotRange<lie::SE2> MakeRangeFactor(const RangeMeasurement& range,
                                                   const Sim2dConfig& config);

factors::GlobalPosition<lie::SE2> MakeGpsFactor(const GpsMeasurement& gps);

// The shared initial belief of the given robots (ascending ids): their
// initial means, block-diagonal covariance.
filters::Belief MakeInitialBelief(const Sim2dTrial& trial, const std::vector<int>& robots);

}  // namespace dclipse::datasets

#endif  // DCLIPSE_DATASETS_SIM2D_MODELS_H_
