// RangeToAnchor<G>: the range from a tag at body-frame lever arm l on the
// robot to an anchor at a known world position a (UWB robot-to-anchor
// ranging), for G in {SE2, SE3, SE23}:
//
//   p = Position(X) + C l,   r = |p - a| - y,
//   dr/dxi = u^T BodyPointJacobian(X, l),   u = (p - a) / |p - a|.
//
// One block: the robot's pose.
//
// Contract: the constructor throws std::invalid_argument if the measured
// range, the anchor or the lever arm is not finite, or if the variance is
// not positive (through NoiseModel). Evaluate returns false (the range is
// not differentiable there) when |p - a| < kMinDistance.
#ifndef DCLIPSE_FACTORS_RANGE_TO_ANCHOR_H_
#define DCLIPSE_FACTORS_RANGE_TO_ANCHOR_H_

#include <Eigen/Core>

#include "factors/factor.h"
#include "factors/pose.h"

namespace dclipse::factors {

template <class G>
class RangeToAnchor final : public CopyableFactor<RangeToAnchor<G>> {
 public:
  using Traits = PoseTraits<G>;
  using Vector = typename Traits::Vector;
  static constexpr double kMinDistance = 1e-9;
  static constexpr char kType[] = "range_to_anchor";

  // `variance` in m^2.
  RangeToAnchor(const lie::BlockKey& key, double range, const Vector& anchor, double variance,
                const Vector& lever_arm = Vector::Zero());

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;
  Eigen::Map<const Eigen::VectorXd> measurement() const override { return {&range_, 1}; }

  const Vector& anchor() const { return anchor_; }
  const Vector& lever_arm() const { return lever_arm_; }

 private:
  double range_;
  Vector anchor_;
  Vector lever_arm_;
};

extern template class RangeToAnchor<lie::SE2>;
extern template class RangeToAnchor<lie::SE3>;
extern template class RangeToAnchor<lie::SE23>;

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_RANGE_TO_ANCHOR_H_
