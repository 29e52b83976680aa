// BiasRandomWalk: the random-walk process factor between two consecutive
// Euclidean bias blocks of size n (e.g. an IMU's gyro and accel biases),
//
//   r = b_k - b_{k-1} ~ N(0, Q),   dr/db_{k-1} = -I,   dr/db_k = I,
//
// with Q the n x n covariance of the increment, e.g. Q_c * dt for a
// continuous-time random walk with power spectral density Q_c.
//
// Blocks: (b_{k-1}, b_k), both lie::EuclideanX of size n = Q.rows().
//
// Contract: the constructors throw std::invalid_argument if the covariance
// is not symmetric positive definite (through NoiseModel), if the two keys
// coincide, or (FromContinuous) if dt is not finite and positive. Evaluate
// always succeeds.
#ifndef DCLIPSE_FACTORS_BIAS_RANDOM_WALK_H_
#define DCLIPSE_FACTORS_BIAS_RANDOM_WALK_H_

#include <Eigen/Core>

#include "factors/factor.h"

namespace dclipse::factors {

class BiasRandomWalk final : public CopyableFactor<BiasRandomWalk> {
 public:
  static constexpr char kType[] = "bias_random_walk";

  BiasRandomWalk(const lie::BlockKey& previous, const lie::BlockKey& next,
                 const Eigen::MatrixXd& covariance);

  // Q = Q_c * dt.
  static BiasRandomWalk FromContinuous(const lie::BlockKey& previous, const lie::BlockKey& next,
                                       const Eigen::MatrixXd& power_spectral_density, double dt);

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;

  int bias_dim() const { return num_residuals(); }
};

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_BIAS_RANDOM_WALK_H_
