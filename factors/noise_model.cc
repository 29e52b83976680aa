#include "factors/noise_model.h"

#include <stdexcept>

#include <Eigen/Cholesky>

namespace dclipse::factors {

NoiseModel NoiseModel::FromCovariance(const Eigen::MatrixXd& covariance, const std::string& what) {
  if (covariance.rows() != covariance.cols() || covariance.rows() == 0) {
    throw std::invalid_argument(what + ": covariance must be square and non-empty, got " +
                                std::to_string(covariance.rows()) + "x" +
                                std::to_string(covariance.cols()));
  }
  if (!covariance.allFinite()) {
    throw std::invalid_argument(what + ": covariance has non-finite entries");
  }
  const double scale = covariance.cwiseAbs().maxCoeff();
  if ((covariance - covariance.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    throw std::invalid_argument(what + ": covariance is not symmetric");
  }
  const Eigen::MatrixXd symmetric = 0.5 * (covariance + covariance.transpose());
  const Eigen::LLT<Eigen::MatrixXd> llt(symmetric);
  if (llt.info() != Eigen::Success || llt.matrixL().toDenseMatrix().diagonal().minCoeff() <= 0.0) {
    throw std::invalid_argument(what + ": covariance is not positive definite");
  }
  const int n = static_cast<int>(symmetric.rows());
  Eigen::MatrixXd sqrt_information = llt.matrixL().solve(Eigen::MatrixXd::Identity(n, n));
  return NoiseModel(symmetric, std::move(sqrt_information));
}

void NoiseModel::Whiten(double* residual) const {
  Eigen::Map<Eigen::VectorXd> r(residual, dim());
  r = sqrt_information_ * r;
}

}  // namespace dclipse::factors
