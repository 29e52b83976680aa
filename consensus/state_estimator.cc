#include "consensus/state_estimator.h"

#include <algorithm>

namespace dclipse::consensus {

EkfEstimator::EkfEstimator(const filters::Belief& initial, double t0,
                           const filters::EkfOptions& options)
    : ekf_(initial.mean, initial.covariance, t0, options) {}

bool EkfEstimator::Propagate(const RobotModel& model, int robot, const Input& u, double dt,
                             double t) {
  model.Propagate(ekf_.state(), robot, u, dt, &propagation_);
  return ekf_.Predict(propagation_, t);
}

// The filter clock is the newest block's time: a neighbour block catching
// up does not move it back (Predict rejects an older time).
bool EkfEstimator::ApplyRmi(const RobotModel& model, int robot, const Rmi& rmi) {
  model.ApplyRmi(ekf_.state(), robot, rmi, &propagation_);
  return ekf_.Predict(propagation_, std::max(ekf_.time(), EndTime(rmi)));
}

filters::UpdateResult EkfEstimator::Update(const factors::Factor& factor, double t) {
  return ekf_.Update(factor, t);
}

filters::Belief EkfEstimator::Marginal(const std::vector<lie::BlockKey>& keys) const {
  return ekf_.Marginal(keys);
}

filters::Belief EkfEstimator::Full() const { return {ekf_.state(), ekf_.covariance()}; }

void EkfEstimator::SetBelief(const filters::Belief& belief) {
  ekf_.SetBelief(belief.mean, belief.covariance);
}

}  // namespace dclipse::consensus
