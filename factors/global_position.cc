#include "factors/global_position.h"

#include "factors/jacobian.h"
#include "factors/validation.h"

namespace dclipse::factors {

template <class G>
GlobalPosition<G>::GlobalPosition(const lie::BlockKey& key, const Vector& measurement,
                                  const Eigen::MatrixXd& covariance, const Vector& lever_arm)
    : CopyableFactor<GlobalPosition>({BlockSpec::Of<G>(key)},
                                     internal::MakeNoise(covariance, kDim, "global_position")),
      measurement_(measurement),
      lever_arm_(lever_arm) {
  internal::RequireFinite(measurement_, "global_position", "measurement");
  internal::RequireFinite(lever_arm_, "global_position", "lever_arm");
}

template <class G>
bool GlobalPosition<G>::Evaluate(double const* const* parameters, double* residual,
                                 double** jacobians) const {
  const Eigen::Map<const typename G::Element> x(parameters[0]);
  Eigen::Map<Vector> r(residual);
  r = Traits::BodyPoint(x, lever_arm_) - measurement_;
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    MapJacobian<kDim, G::kDof>(jacobians[0]) = Traits::BodyPointJacobian(x, lever_arm_);
  }
  return true;
}

template class GlobalPosition<lie::SE2>;
template class GlobalPosition<lie::SE3>;
template class GlobalPosition<lie::SE23>;

}  // namespace dclipse::factors
