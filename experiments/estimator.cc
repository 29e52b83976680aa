#include "experiments/estimator.h"

namespace dclipse::experiments {

void Record(const lie::CompositeState& mean, const Eigen::MatrixXd& covariance,
            TrackedBelief& belief) {
  const lie::CompositeState::Block& pose = mean.GetBlock(lie::BlockKey{belief.target, 0});
  belief.mean.push_back(pose.value);
  belief.covariance.push_back(covariance.block(pose.offset, pose.offset, pose.dim, pose.dim));
}

std::vector<TrackedBelief> EmptyBeliefs(int observer, const std::vector<int>& targets,
                                        size_t num_times) {
  std::vector<TrackedBelief> beliefs;
  for (int target : targets) {
    TrackedBelief belief;
    belief.observer = observer;
    belief.target = target;
    belief.mean.reserve(num_times);
    belief.covariance.reserve(num_times);
    beliefs.push_back(std::move(belief));
  }
  return beliefs;
}

}  // namespace dclipse::experiments
