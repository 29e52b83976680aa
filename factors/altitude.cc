#include "factors/altitude.h"

#include "factors/jacobian.h"
#include "factors/validation.h"

namespace dclipse::factors {

namespace {

// z(X) and its 1 x kDof Jacobian.
template <class G>
double Height(const typename G::Element& x, double* jacobian) {
  using Traits = PoseTraits<G>;
  if (jacobian != nullptr) {
    MapJacobian<1, G::kDof>(jacobian) = Traits::PositionJacobian(x).row(2);
  }
  return Traits::Position(x).z();
}

}  // namespace

template <class G>
Altitude<G>::Altitude(const lie::BlockKey& key, double measurement, double variance, double bias)
    : CopyableFactor<Altitude>({BlockSpec::Of<G>(key)},
                               NoiseModel::FromVariance(variance, "altitude: variance")),
      measurement_(measurement),
      bias_(bias) {
  internal::RequireFinite(measurement_, "altitude", "measurement");
  internal::RequireFinite(bias_, "altitude", "bias");
}

template <class G>
bool Altitude<G>::Evaluate(double const* const* parameters, double* residual,
                           double** jacobians) const {
  const typename G::Element x = Eigen::Map<const typename G::Element>(parameters[0]);
  residual[0] = Height<G>(x, jacobians != nullptr ? jacobians[0] : nullptr) + bias_ - measurement_;
  return true;
}

template <class G>
AltitudeWithBias<G>::AltitudeWithBias(const lie::BlockKey& pose_key, const lie::BlockKey& bias_key,
                                      double measurement, double variance)
    : CopyableFactor<AltitudeWithBias>(
          {BlockSpec::Of<G>(pose_key), BlockSpec::Euclidean(bias_key, 1)},
          NoiseModel::FromVariance(variance, "altitude: variance")),
      measurement_(measurement) {
  internal::RequireFinite(measurement_, "altitude", "measurement");
  internal::RequireDistinct(pose_key, bias_key, "altitude", "pose and bias");
}

template <class G>
bool AltitudeWithBias<G>::Evaluate(double const* const* parameters, double* residual,
                                   double** jacobians) const {
  const typename G::Element x = Eigen::Map<const typename G::Element>(parameters[0]);
  const double bias = parameters[1][0];
  residual[0] = Height<G>(x, jacobians != nullptr ? jacobians[0] : nullptr) + bias - measurement_;
  if (jacobians != nullptr && jacobians[1] != nullptr) jacobians[1][0] = 1.0;
  return true;
}

template class Altitude<lie::SE3>;
template class Altitude<lie::SE23>;
template class AltitudeWithBias<lie::SE3>;
template class AltitudeWithBias<lie::SE23>;

}  // namespace dclipse::factors
