// InterRobotRange<G>: the range between tag a on robot i (body-frame lever
// arm l_a) and tag b on robot j (lever arm l_b), for G in {SE2, SE3, SE23}
// (attitude-coupled UWB inter-robot ranging):
//
//   d = (r_i + C_i l_a) - (r_j + C_j l_b),   r = |d| - y,
//   dr/dxi_i =  u^T BodyPointJacobian(X_i, l_a),
//   dr/dxi_j = -u^T BodyPointJacobian(X_j, l_b),   u = d / |d|.
//
// Two blocks, robot i's pose then robot j's, of the same group.
//
// Contract: the constructor throws std::invalid_argument if the measured
// range or a lever arm is not finite, if the variance is not positive
// (through NoiseModel), or if the two keys coincide. Evaluate returns false
// (the range is not differentiable there) when |d| < kMinDistance, i.e. the
// two tags coincide.
#ifndef DCLIPSE_FACTORS_INTER_ROBOT_RANGE_H_
#define DCLIPSE_FACTORS_INTER_ROBOT_RANGE_H_

#include <Eigen/Core>

#include "factors/factor.h"
#include "factors/pose.h"

namespace dclipse::factors {

template <class G>
class InterRobotRange final : public CopyableFactor<InterRobotRange<G>> {
 public:
  using Traits = PoseTraits<G>;
  using Vector = typename Traits::Vector;
  static constexpr double kMinDistance = 1e-9;
  static constexpr char kType[] = "inter_robot_range";

  // `variance` in m^2.
  InterRobotRange(const lie::BlockKey& key_i, const lie::BlockKey& key_j, double range,
                  double variance, const Vector& lever_arm_a = Vector::Zero(),
                  const Vector& lever_arm_b = Vector::Zero());

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;
  Eigen::Map<const Eigen::VectorXd> measurement() const override { return {&range_, 1}; }

  const Vector& lever_arm_a() const { return lever_arm_a_; }
  const Vector& lever_arm_b() const { return lever_arm_b_; }

 private:
  double range_;
  Vector lever_arm_a_;
  Vector lever_arm_b_;
};

extern template class InterRobotRange<lie::SE2>;
extern template class InterRobotRange<lie::SE3>;
extern template class InterRobotRange<lie::SE23>;

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_INTER_ROBOT_RANGE_H_
