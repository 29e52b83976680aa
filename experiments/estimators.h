// The estimators by name, as the binaries and the tests choose them:
//   centralized          the centralized EKF (experiments/centralized.h)
//   batch                the centralized batch (MAP) estimator
//   proposed             D-CLIPSE with passive listening (experiments/distributed.h)
//   proposed_no_passive  D-CLIPSE without
//   sota                 the SoTA baseline with passive listening
//   sota_no_passive      the SoTA without
//   proposed_window      D-CLIPSE with passive listening, each robot's belief
//                        kept by a fixed-lag smoother (consensus/window_estimator.h)
#ifndef DCLIPSE_EXPERIMENTS_ESTIMATORS_H_
#define DCLIPSE_EXPERIMENTS_ESTIMATORS_H_

#include <memory>
#include <string>
#include <vector>

#include "consensus/ci.h"
#include "consensus/lossy_transport.h"
#include "consensus/strategy.h"
#include "experiments/centralized.h"
#include "experiments/distributed.h"
#include "experiments/estimator.h"
#include "filters/ekf.h"

namespace dclipse::experiments {

struct EstimatorSettings {
  consensus::CiOptions ci;            // the proposed method's CI weight
  consensus::PassiveOptions passive;  // how its listeners fuse
  filters::EkfOptions ekf;            // every filter's (gates)
  double batch_gate_probability = 0.9999;
  double batch_initializer_period_s = CentralizedBatch::kInitializerPeriodS;
  CentralizedUpdate centralized_update = CentralizedUpdate::kSequential;
  consensus::LossProbabilities message_loss;  // the distributed estimators' (DistributedOptions)
  consensus::DelayModel message_delay;
  TransportKind transport = TransportKind::kBus;
  consensus::WindowOptions window;  // proposed_window's smoother
};

// Every name above, in that order.
const std::vector<std::string>& EstimatorNames();

// Throws std::invalid_argument naming the known ones for another name.
std::unique_ptr<Estimator> MakeEstimator(const std::string& name,
                                         const EstimatorSettings& settings);

// The estimators of `names`, in order (MakeEstimator's errors).
std::vector<std::unique_ptr<Estimator>> MakeEstimators(const std::vector<std::string>& names,
                                                       const EstimatorSettings& settings);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_ESTIMATORS_H_
