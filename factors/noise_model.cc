#include "factors/noise_model.h"

#include <Eigen/Cholesky>

namespace dclipse::factors {

NoiseModel NoiseModel::FromCovariance(const Eigen::MatrixXd& covariance, const std::string& what,
                                      Eigen::Index dim) {
  lie::RequireCovariance(covariance, dim, what, "covariance");
  // The check factored this very matrix, so the factorization succeeds.
  const Eigen::MatrixXd symmetric = 0.5 * (covariance + covariance.transpose());
  const Eigen::LLT<Eigen::MatrixXd> llt(symmetric);
  const int n = static_cast<int>(symmetric.rows());
  Eigen::MatrixXd sqrt_information = llt.matrixL().solve(Eigen::MatrixXd::Identity(n, n));
  return NoiseModel(symmetric, std::move(sqrt_information));
}

void NoiseModel::Whiten(double* residual) const {
  Eigen::Map<Eigen::VectorXd> r(residual, dim());
  r = sqrt_information_ * r;
}

}  // namespace dclipse::factors
