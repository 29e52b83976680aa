#include "factors/noise_model.h"

#include <cmath>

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
  return NoiseModel(symmetric, sqrt_information);
}

NoiseModel NoiseModel::FromVariance(double variance, std::string_view what) {
  // A 1x1 matrix is a covariance iff its entry is finite and positive; for
  // one that is not, the general path throws its message.
  if (!(std::isfinite(variance) && variance > 0.0)) {
    return FromCovariance(Eigen::MatrixXd::Constant(1, 1, variance), std::string(what));
  }
  // As the LLT's L = sqrt(variance) and its triangular solve of I: 1 / L.
  NoiseModel model;
  model.dim_ = 1;
  model.scalar_[0] = variance;
  model.scalar_[1] = 1.0 / std::sqrt(variance);
  return model;
}

NoiseModel::NoiseModel(const Eigen::MatrixXd& covariance, const Eigen::MatrixXd& sqrt_information)
    : dim_(static_cast<int>(covariance.rows())) {
  const Eigen::Index size = covariance.size();
  double* out = scalar_;
  if (dim_ > 1) {
    dense_.resize(2 * size);
    out = dense_.data();
  }
  Eigen::Map<Eigen::MatrixXd>(out, dim_, dim_) = covariance;
  Eigen::Map<Eigen::MatrixXd>(out + size, dim_, dim_) = sqrt_information;
}

void NoiseModel::Whiten(double* residual) const {
  if (dim() == 1) {  // the product's one multiplication, without its temporary
    residual[0] *= scalar_[1];
    return;
  }
  Eigen::Map<Eigen::VectorXd> r(residual, dim());
  r = sqrt_information() * r;
}

void NoiseModel::WhitenJacobian(double* jacobian, int cols) const {
  if (dim() == 1) {  // a scalar measurement's: no product to form
    const double s = scalar_[1];
    for (int c = 0; c < cols; ++c) jacobian[c] *= s;
    return;
  }
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(jacobian,
                                                                                       dim(), cols);
  j = sqrt_information() * j;
}

}  // namespace dclipse::factors
