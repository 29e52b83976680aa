#include "factors/bias_random_walk.h"

#include <cmath>
#include <stdexcept>

#include "factors/jacobian.h"
#include "factors/validation.h"

namespace dclipse::factors {

namespace {

int CheckedDim(const Eigen::MatrixXd& covariance) {
  if (covariance.rows() == 0 || covariance.rows() != covariance.cols()) {
    throw std::invalid_argument("bias_random_walk: covariance must be square and non-empty, got " +
                                std::to_string(covariance.rows()) + "x" +
                                std::to_string(covariance.cols()));
  }
  return static_cast<int>(covariance.rows());
}

}  // namespace

BiasRandomWalk::BiasRandomWalk(const lie::BlockKey& previous, const lie::BlockKey& next,
                               const Eigen::MatrixXd& covariance)
    : CopyableFactor({BlockSpec::Euclidean(previous, CheckedDim(covariance)),
                      BlockSpec::Euclidean(next, CheckedDim(covariance))},
                     internal::MakeNoise(covariance, CheckedDim(covariance), "bias_random_walk")) {
  internal::RequireDistinct(previous, next, "bias_random_walk", "previous and next");
}

BiasRandomWalk BiasRandomWalk::FromContinuous(const lie::BlockKey& previous,
                                              const lie::BlockKey& next,
                                              const Eigen::MatrixXd& power_spectral_density,
                                              double dt) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    throw std::invalid_argument("bias_random_walk: dt must be finite and positive, got " +
                                std::to_string(dt));
  }
  return BiasRandomWalk(previous, next, power_spectral_density * dt);
}

bool BiasRandomWalk::Evaluate(double const* const* parameters, double* residual,
                              double** jacobians) const {
  const int n = num_residuals();
  const Eigen::Map<const Eigen::VectorXd> previous(parameters[0], n);
  const Eigen::Map<const Eigen::VectorXd> next(parameters[1], n);
  Eigen::Map<Eigen::VectorXd>(residual, n) = next - previous;
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) MapJacobian(jacobians[0], n, n) = -Eigen::MatrixXd::Identity(n, n);
  if (jacobians[1] != nullptr) MapJacobian(jacobians[1], n, n).setIdentity();
  return true;
}

}  // namespace dclipse::factors
