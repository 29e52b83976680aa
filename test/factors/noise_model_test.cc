#include "factors/noise_model.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/LU>

namespace dclipse::factors {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// The message NoiseModel throws, or "" if it does not.
template <class Build>
std::string ErrorOf(const Build& build) {
  try {
    build();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// FromVariance is FromCovariance of the 1x1 matrix, to the bit: variances
// from 1e-300 to 1e300 (log-uniform, seeded), subnormal ones and round
// numbers. (Not above max/2, where FromCovariance's symmetrization
// (R + R^T) / 2 overflows.)
TEST(NoiseModelTest, FromVarianceEqualsTheOneByOneCovarianceBitForBit) {
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> exponent(-300.0, 300.0);
  std::vector<double> variances = {1.0,
                                   0.25,
                                   2.0,
                                   1e-4,
                                   0.05 * 0.05,
                                   std::numeric_limits<double>::denorm_min(),
                                   std::numeric_limits<double>::min() / 3.0};
  for (int k = 0; k < 2000; ++k) variances.push_back(std::pow(10.0, exponent(rng)));
  for (double variance : variances) {
    const NoiseModel scalar = NoiseModel::FromVariance(variance, "v");
    const NoiseModel general =
        NoiseModel::FromCovariance(Eigen::MatrixXd::Constant(1, 1, variance));
    ASSERT_EQ(scalar.dim(), 1);
    EXPECT_TRUE(SameBits(scalar.covariance()(0, 0), general.covariance()(0, 0))) << variance;
    EXPECT_TRUE(SameBits(scalar.sqrt_information()(0, 0), general.sqrt_information()(0, 0)))
        << variance << ": " << scalar.sqrt_information()(0, 0) << " vs "
        << general.sqrt_information()(0, 0);
  }
}

// A variance that is not finite and positive is rejected with the general
// path's message, naming what it was given.
TEST(NoiseModelTest, FromVarianceRejectsWhatFromCovarianceRejectsWithItsMessage) {
  const double inf = std::numeric_limits<double>::infinity();
  for (double variance : {0.0, -0.0, -1e-3, -inf, inf, std::nan("")}) {
    const std::string scalar =
        ErrorOf([&] { NoiseModel::FromVariance(variance, "range: variance"); });
    const std::string general = ErrorOf([&] {
      NoiseModel::FromCovariance(Eigen::MatrixXd::Constant(1, 1, variance), "range: variance");
    });
    EXPECT_FALSE(scalar.empty()) << variance;
    EXPECT_EQ(scalar, general) << variance;
    EXPECT_EQ(scalar.rfind("range: variance: covariance ", 0), 0u) << scalar;
  }
}

// A model's views are of its own storage: a copy keeps R and S = L^-1 (for
// the inline scalar and a dense model alike) after the original is gone,
// and whitens as the original did.
TEST(NoiseModelTest, ACopyKeepsItsCovarianceAndSquareRootInformation) {
  Eigen::MatrixXd r(3, 3);
  r << 4.0, 1.0, 0.5,  //
      1.0, 3.0, 0.25,  //
      0.5, 0.25, 2.0;
  for (const Eigen::MatrixXd& covariance :
       std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Constant(1, 1, 0.04), r}) {
    const int n = static_cast<int>(covariance.rows());
    auto original = std::make_unique<NoiseModel>(n == 1 ? NoiseModel::FromVariance(0.04, "v")
                                                        : NoiseModel::FromCovariance(covariance));
    const NoiseModel copy = *original;
    Eigen::VectorXd white = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
    original->Whiten(white.data());
    *original = NoiseModel::FromVariance(9.0, "v");  // overwritten before it goes
    original.reset();
    EXPECT_EQ(copy.dim(), n);
    EXPECT_EQ(Eigen::MatrixXd(copy.covariance()), covariance);
    const Eigen::MatrixXd s = copy.sqrt_information();
    EXPECT_TRUE(s.isLowerTriangular());
    EXPECT_LT((s.transpose() * s - covariance.inverse()).norm(), 1e-14);  // R^-1 = S^T S
    Eigen::VectorXd again = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
    copy.Whiten(again.data());
    EXPECT_EQ(again, white);
  }
}

// A move takes the model and leaves its source the empty model, whose views
// are empty, for the inline scalar and a dense model alike.
TEST(NoiseModelTest, AMoveLeavesTheEmptyModel) {
  for (const NoiseModel& model :
       {NoiseModel::FromVariance(0.25, "v"),
        NoiseModel::FromCovariance(Eigen::Matrix2d(Eigen::Vector2d(1.0, 4.0).asDiagonal()))}) {
    NoiseModel source = model;
    NoiseModel moved = std::move(source);
    EXPECT_EQ(Eigen::MatrixXd(moved.sqrt_information()), Eigen::MatrixXd(model.sqrt_information()));
    EXPECT_EQ(source.dim(), 0);  // the state a move leaves
    EXPECT_EQ(source.covariance().size(), 0);
    NoiseModel assigned = NoiseModel::FromVariance(1.0, "v");
    assigned = std::move(moved);
    EXPECT_EQ(Eigen::MatrixXd(assigned.covariance()), Eigen::MatrixXd(model.covariance()));
    EXPECT_EQ(moved.dim(), 0);
  }
}

}  // namespace
}  // namespace dclipse::factors
