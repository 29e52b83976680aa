// The estimators' models of the 3D simulator's data (datasets/sim3d.h): the
// IMU process model with its noise densities, the factors of factors/ for its
// measurements, and the shared initial belief, built once here so that the
// centralized EKF, the batch estimator and the distributed agents use exactly
// the same ones. Robot r's state is two blocks, as consensus::ImuRobot's:
// the extended pose (r, 0) on SE_2(3) and the biases [b_g; b_a] (r, 1) in R^6.
//
//   anchor range:  factors::RangeToAnchor<SE23>, the tag's lever arm, the
//                  anchor's position, variance core_std^2;
//   inter-robot:   factors::InterRobotRange<SE23> over (robot_i, robot_j) with
//                  both tags' lever arms;
//   altimeter:     factors::Altitude<SE23> with the robot's known bias.
//
// Contract: the factories throw std::invalid_argument if a measurement names a
// robot, tag or anchor the configuration does not have, and as the factors'
// constructors do (e.g. a variance that is not positive: a noise-free
// configuration's measurements have variance 0).
#ifndef DCLIPSE_DATASETS_SIM3D_MODELS_H_
#define DCLIPSE_DATASETS_SIM3D_MODELS_H_

#include <functional>
#include <vector>

#include "datasets/sim3d.h"
#include "factors/altitude.h"
#include "factors/inter_robot_range.h"
#include "factors/range_to_anchor.h"
#include "filters/ekf.h"
#include "filters/imu.h"
#include "lie/composite.h"

namespace dclipse::datasets {

inline lie::BlockKey ImuPoseKey(int robot) { return lie::BlockKey{robot, 0}; }
inline lie::BlockKey ImuBiasKey(int robot) { return lie::BlockKey{robot, 1}; }

// The IMU model of every robot: the configured densities, gravity along -z.
filters::ImuModel MakeImuModel(const Sim3dConfig& config);

factors::RangeToAnchor<lie::SE23> MakeRangeFactor(const AnchorRange& range,
                                                  const Sim3dConfig& config);

factors::InterRobotRange<lie::SE23> MakeRangeFactor(const RangeMeasurement& range,
                                                    const Sim3dConfig& config);

factors::Altitude<lie::SE23> MakeAltitudeFactor(const AltimeterReading& reading,
                                                const Sim3dConfig& config);

// A belief of the given robots (ascending ids): for each, its pose block
// then its bias block from mean_of(robot), block-diagonal covariance p0.
filters::Belief MakeImuBelief(const std::vector<int>& robots,
                              const std::function<filters::ImuState(int)>& mean_of,
                              const Eigen::Matrix<double, 15, 15>& p0);

// The shared initial belief of the given robots: MakeImuBelief with the
// trial's initial means and P_0.
filters::Belief MakeInitialBelief(const Sim3dTrial& trial, const std::vector<int>& robots);

}  // namespace dclipse::datasets

#endif  // DCLIPSE_DATASETS_SIM3D_MODELS_H_
