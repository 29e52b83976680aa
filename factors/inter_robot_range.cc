#include "factors/inter_robot_range.h"

#include "factors/jacobian.h"
#include "factors/validation.h"

namespace dclipse::factors {

template <class G>
InterRobotRange<G>::InterRobotRange(const lie::BlockKey& key_i, const lie::BlockKey& key_j,
                                    double range, double variance, const Vector& lever_arm_a,
                                    const Vector& lever_arm_b)
    : CopyableFactor<InterRobotRange>(
          {BlockSpec::Of<G>(key_i), BlockSpec::Of<G>(key_j)},
          NoiseModel::FromVariance(variance, "inter_robot_range: variance")),
      range_(range),
      lever_arm_a_(lever_arm_a),
      lever_arm_b_(lever_arm_b) {
  internal::RequireFinite(range_, "inter_robot_range", "range");
  internal::RequireFinite(lever_arm_a_, "inter_robot_range", "lever_arm_a");
  internal::RequireFinite(lever_arm_b_, "inter_robot_range", "lever_arm_b");
  internal::RequireDistinct(key_i, key_j, "inter_robot_range", "key_i and key_j");
}

template <class G>
bool InterRobotRange<G>::Evaluate(double const* const* parameters, double* residual,
                                  double** jacobians) const {
  const typename G::Element x_i = Eigen::Map<const typename G::Element>(parameters[0]);
  const typename G::Element x_j = Eigen::Map<const typename G::Element>(parameters[1]);
  const Vector d = Traits::BodyPoint(x_i, lever_arm_a_) - Traits::BodyPoint(x_j, lever_arm_b_);
  const double distance = d.norm();
  if (!(distance >= kMinDistance)) return false;
  residual[0] = distance - range_;
  if (jacobians == nullptr) return true;
  const Vector u = d / distance;
  if (jacobians[0] != nullptr) {
    MapJacobian<1, G::kDof>(jacobians[0]) =
        u.transpose() * Traits::BodyPointJacobian(x_i, lever_arm_a_);
  }
  if (jacobians[1] != nullptr) {
    MapJacobian<1, G::kDof>(jacobians[1]) =
        -u.transpose() * Traits::BodyPointJacobian(x_j, lever_arm_b_);
  }
  return true;
}

template class InterRobotRange<lie::SE2>;
template class InterRobotRange<lie::SE3>;
template class InterRobotRange<lie::SE23>;

}  // namespace dclipse::factors
