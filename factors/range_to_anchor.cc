#include "factors/range_to_anchor.h"

#include "factors/jacobian.h"
#include "factors/validation.h"

namespace dclipse::factors {

template <class G>
RangeToAnchor<G>::RangeToAnchor(const lie::BlockKey& key, double range, const Vector& anchor,
                                double variance, const Vector& lever_arm)
    : CopyableFactor<RangeToAnchor>(
          {BlockSpec::Of<G>(key)}, NoiseModel::FromVariance(variance, "range_to_anchor: variance")),
      range_(range),
      anchor_(anchor),
      lever_arm_(lever_arm) {
  internal::RequireFinite(range_, "range_to_anchor", "range");
  internal::RequireFinite(anchor_, "range_to_anchor", "anchor");
  internal::RequireFinite(lever_arm_, "range_to_anchor", "lever_arm");
}

template <class G>
bool RangeToAnchor<G>::Evaluate(double const* const* parameters, double* residual,
                                double** jacobians) const {
  const typename G::Element x = Eigen::Map<const typename G::Element>(parameters[0]);
  const Vector d = Traits::BodyPoint(x, lever_arm_) - anchor_;
  const double distance = d.norm();
  if (!(distance >= kMinDistance)) return false;
  residual[0] = distance - range_;
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    const Vector u = d / distance;
    MapJacobian<1, G::kDof>(jacobians[0]) =
        u.transpose() * Traits::BodyPointJacobian(x, lever_arm_);
  }
  return true;
}

template class RangeToAnchor<lie::SE2>;
template class RangeToAnchor<lie::SE3>;
template class RangeToAnchor<lie::SE23>;

}  // namespace dclipse::factors
