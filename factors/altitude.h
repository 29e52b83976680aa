// Altitude measurements (altimeter, barometer, downward range finder) of a
// 3D pose, G in {SE3, SE23}, with the world z axis up:
//
//   Altitude<G>:          r = z(X) + b - y,  b a known constant bias
//   AltitudeWithBias<G>:  r = z(X) + b - y,  b an estimated R^1 block
//
// where z(X) = e_3^T Position(X). The altimeter reads y = z + b (as MILUV's
// height bias, which is subtracted from the readings). The Jacobian w.r.t.
// the pose is e_3^T C in the position columns, e_3^T PositionJacobian(X);
// w.r.t. the bias block it is 1.
//
// Contract: the constructors throw std::invalid_argument if the measurement
// or the bias is not finite, if the variance is not positive (through
// NoiseModel), or, for AltitudeWithBias, if the two keys coincide.
// Evaluate always succeeds.
#ifndef DCLIPSE_FACTORS_ALTITUDE_H_
#define DCLIPSE_FACTORS_ALTITUDE_H_

#include <Eigen/Core>

#include "factors/factor.h"
#include "factors/pose.h"

namespace dclipse::factors {

template <class G>
class Altitude final : public CopyableFactor<Altitude<G>> {
 public:
  using Traits = PoseTraits<G>;
  static_assert(Traits::kSpaceDim == 3, "Altitude needs a 3D pose group (SE3 or SE23)");
  static constexpr char kType[] = "altitude";

  // `variance` in m^2.
  Altitude(const lie::BlockKey& key, double measurement, double variance, double bias = 0.0);

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;
  Eigen::Map<const Eigen::VectorXd> measurement() const override { return {&measurement_, 1}; }

  double bias() const { return bias_; }

 private:
  double measurement_;
  double bias_;
};

// Blocks: (pose, bias), the bias an lie::EuclideanX block of size 1.
template <class G>
class AltitudeWithBias final : public CopyableFactor<AltitudeWithBias<G>> {
 public:
  using Traits = PoseTraits<G>;
  static_assert(Traits::kSpaceDim == 3, "AltitudeWithBias needs a 3D pose group (SE3 or SE23)");
  static constexpr char kType[] = "altitude";

  AltitudeWithBias(const lie::BlockKey& pose_key, const lie::BlockKey& bias_key, double measurement,
                   double variance);

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;
  Eigen::Map<const Eigen::VectorXd> measurement() const override { return {&measurement_, 1}; }

 private:
  double measurement_;
};

extern template class Altitude<lie::SE3>;
extern template class Altitude<lie::SE23>;
extern template class AltitudeWithBias<lie::SE3>;
extern template class AltitudeWithBias<lie::SE23>;

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_ALTITUDE_H_
