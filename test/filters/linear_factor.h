// Linear-Gaussian test problems on Euclidean blocks, where the EKF and the
// batch estimator must reduce to the textbook formulas.
#ifndef DCLIPSE_TEST_FILTERS_LINEAR_FACTOR_H_
#define DCLIPSE_TEST_FILTERS_LINEAR_FACTOR_H_

#include <random>
#include <vector>

#include <Eigen/Core>

#include "factors/factor.h"

namespace dclipse::filters::testing {

using lie::BlockKey;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// r = sum_i H_i x_i - y over Euclidean blocks.
class LinearFactor final : public factors::CopyableFactor<LinearFactor> {
 public:
  static constexpr char kType[] = "linear";

  LinearFactor(std::vector<BlockKey> keys, std::vector<Eigen::MatrixXd> h, Eigen::VectorXd y,
               Eigen::MatrixXd r)
      : CopyableFactor(Specs(keys, h), factors::NoiseModel::FromCovariance(r)),
        h_(std::move(h)),
        y_(std::move(y)) {}

  Eigen::Map<const Eigen::VectorXd> measurement() const override { return {y_.data(), y_.size()}; }

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residual, y_.size());
    r = -y_;
    for (size_t i = 0; i < h_.size(); ++i) {
      const Eigen::Map<const Eigen::VectorXd> x(parameters[i], h_[i].cols());
      r += h_[i] * x;
      if (jacobians != nullptr && jacobians[i] != nullptr) {
        Eigen::Map<RowMajor> j(jacobians[i], h_[i].rows(), h_[i].cols());
        j = h_[i];
      }
    }
    return true;
  }

 private:
  static factors::BlockSpecs Specs(const std::vector<BlockKey>& keys,
                                   const std::vector<Eigen::MatrixXd>& h) {
    factors::BlockSpecs specs;
    for (size_t i = 0; i < keys.size(); ++i) {
      specs.push_back(factors::BlockSpec::Euclidean(keys[i], static_cast<int>(h[i].cols())));
    }
    return specs;
  }
  std::vector<Eigen::MatrixXd> h_;
  Eigen::VectorXd y_;
};

inline Eigen::MatrixXd RandomMatrix(int rows, int cols, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

inline Eigen::MatrixXd RandomSpd(int n, std::mt19937& rng) {
  const Eigen::MatrixXd a = RandomMatrix(n, n, rng);
  return a * a.transpose() / n + 0.5 * Eigen::MatrixXd::Identity(n, n);
}

}  // namespace dclipse::filters::testing

#endif  // DCLIPSE_TEST_FILTERS_LINEAR_FACTOR_H_
