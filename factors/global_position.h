// GlobalPosition<G>: a GPS-like measurement of the world position of a point
// at a body-frame lever arm l (the antenna), for G in {SE2, SE3, SE23}:
//
//   r = Position(X) + C l - y,        (d = 2 for SE2, 3 otherwise)
//   dr/dxi = PoseTraits<G>::BodyPointJacobian(X, l)   (d x kDof)
//
// One block: the robot's pose. The covariance is d x d (world frame).
//
// Contract: the constructor throws std::invalid_argument if the measurement
// or the lever arm has non-finite entries, or if the covariance is not a
// d x d symmetric positive-definite matrix (through NoiseModel). Evaluate
// always succeeds.
#ifndef DCLIPSE_FACTORS_GLOBAL_POSITION_H_
#define DCLIPSE_FACTORS_GLOBAL_POSITION_H_

#include <Eigen/Core>

#include "factors/factor.h"
#include "factors/pose.h"

namespace dclipse::factors {

template <class G>
class GlobalPosition final : public CopyableFactor<GlobalPosition<G>> {
 public:
  using Traits = PoseTraits<G>;
  using Vector = typename Traits::Vector;
  static constexpr int kDim = Traits::kSpaceDim;
  static constexpr char kType[] = "global_position";

  GlobalPosition(const lie::BlockKey& key, const Vector& measurement,
                 const Eigen::MatrixXd& covariance, const Vector& lever_arm = Vector::Zero());

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;
  Eigen::Map<const Eigen::VectorXd> measurement() const override {
    return {measurement_.data(), kDim};
  }

  const Vector& lever_arm() const { return lever_arm_; }

 private:
  Vector measurement_;
  Vector lever_arm_;
};

extern template class GlobalPosition<lie::SE2>;
extern template class GlobalPosition<lie::SE3>;
extern template class GlobalPosition<lie::SE23>;

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_GLOBAL_POSITION_H_
