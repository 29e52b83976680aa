// Helpers for the motion-model suites: tangent-space central differences,
// random covariances and inputs, and an independent long-double matrix
// exponential.
#ifndef DCLIPSE_TEST_FILTERS_MOTION_TEST_UTIL_H_
#define DCLIPSE_TEST_FILTERS_MOTION_TEST_UTIL_H_

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "filters/imu.h"
#include "filters/propagation.h"
#include "lie/lie.h"

namespace dclipse::filters::testing {

// Column j of the result is (f(x + h e_j) - f(x - h e_j)) / 2h for a map
// f: R^n -> R^m given as a lambda on Eigen::VectorXd.
template <class F>
Eigen::MatrixXd CentralDifference(const F& f, int n, double h = 1e-6) {
  Eigen::MatrixXd jacobian;
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
    e(j) = h;
    const Eigen::VectorXd column = (f(e) - f(-e)) / (2.0 * h);
    if (j == 0) jacobian.resize(column.size(), n);
    jacobian.col(j) = column;
  }
  return jacobian;
}

// max |a - b| / max(1, max |b|).
inline double ScaledError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// The worst relative error over the 3x3 blocks of a Jacobian, each block
// measured against its own largest entry (or `floor`, if larger), so that
// small blocks (dt^3 terms) are tested too.
inline double BlockwiseError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                             double floor = 1e-12) {
  double worst = 0.0;
  for (int i = 0; i < b.rows(); i += 3) {
    for (int j = 0; j < b.cols(); j += 3) {
      const int rows = std::min<int>(3, static_cast<int>(b.rows()) - i);
      const int cols = std::min<int>(3, static_cast<int>(b.cols()) - j);
      const double scale = b.block(i, j, rows, cols).cwiseAbs().maxCoeff();
      const double error =
          (a.block(i, j, rows, cols) - b.block(i, j, rows, cols)).cwiseAbs().maxCoeff();
      worst = std::max(worst, error / std::max(scale, floor));
    }
  }
  return worst;
}

// A random symmetric positive-definite matrix with eigenvalues in
// scale * [0.1, 1].
template <class Rng>
Eigen::MatrixXd RandomCovariance(int n, double scale, Rng& rng) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.1, 1.0);
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m(i, j) = normal(rng);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(m);
  const Eigen::MatrixXd q = qr.householderQ();
  Eigen::VectorXd eigenvalues(n);
  for (int i = 0; i < n; ++i) eigenvalues(i) = scale * uniform(rng);
  const Eigen::MatrixXd p = q * eigenvalues.asDiagonal() * q.transpose();
  return 0.5 * (p + p.transpose());
}

// A vector with standard normal entries.
template <int N, class Rng>
Eigen::Matrix<double, N, 1> RandomVector(Rng& rng, double scale = 1.0) {
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = scale * normal(rng);
  return v;
}

// A unit vector uniform on the sphere.
template <class Rng>
Eigen::Vector3d RandomUnitVector(Rng& rng) {
  return RandomVector<3>(rng).normalized();
}

// exp(m) by its power series in long double (for small matrices of
// moderate norm only).
inline Eigen::MatrixXd ReferenceMatrixExp(const Eigen::MatrixXd& m) {
  using LongMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const LongMatrix a = m.cast<long double>();
  LongMatrix term = LongMatrix::Identity(m.rows(), m.cols());
  LongMatrix sum = term;
  for (int k = 1; k < 200; ++k) {
    term = (term * a) / static_cast<long double>(k);
    sum += term;
    if (term.cwiseAbs().maxCoeff() < 1e-40L) break;
  }
  return sum.cast<double>();
}

// The 5x5 Galilean matrix D(tau) Delta of an SE_2(3) increment.
inline Eigen::Matrix<double, 5, 5> GalileanMatrix(const lie::SE23::Element& delta, double tau) {
  Eigen::Matrix<double, 5, 5> m = delta;
  m(3, 4) = tau;
  return m;
}

// Stacked tangent difference of two IMU states: [T_a (-) T_b; b_a - b_b].
inline Eigen::Matrix<double, 15, 1> ImuMinus(const ImuState& a, const ImuState& b) {
  Eigen::Matrix<double, 15, 1> d;
  d.head<9>() = lie::SE23::Minus(a.pose, b.pose);
  d.tail<6>() = a.bias - b.bias;
  return d;
}

// (T Exp(xi.head(9)), b + xi.tail(6)).
inline ImuState ImuPlus(const ImuState& x, const Eigen::VectorXd& xi) {
  ImuState out;
  out.pose = lie::SE23::Plus(x.pose, xi.head<9>());
  out.bias = x.bias + xi.tail<6>();
  return out;
}

// A propagation written into a reused one (the models' Propagation*
// overloads) against the one returned: the same keys, and values, A and Q of
// the same sizes with equal entries.
inline void ExpectSamePropagation(const Propagation& actual, const Propagation& expected) {
  using View = Eigen::Map<const Eigen::MatrixXd>;
  const auto expect_same = [](View a, View b, const char* what) {
    ASSERT_EQ(a.rows(), b.rows()) << what;
    ASSERT_EQ(a.cols(), b.cols()) << what;
    EXPECT_EQ(a, b) << what;
  };
  const auto view = [](const Eigen::MatrixXd& m) { return View(m.data(), m.rows(), m.cols()); };
  const auto ambient = [](const lie::BlockValue& v) {
    return View(lie::AmbientData(v), lie::AmbientSize(v), 1);
  };
  EXPECT_EQ(actual.keys, expected.keys);
  ASSERT_EQ(actual.values.size(), expected.values.size());
  for (size_t i = 0; i < actual.values.size(); ++i) {
    ASSERT_EQ(actual.values[i].index(), expected.values[i].index()) << "value " << i;
    expect_same(ambient(actual.values[i]), ambient(expected.values[i]), "value");
  }
  expect_same(view(actual.jacobian), view(expected.jacobian), "A");
  expect_same(view(actual.noise), view(expected.noise), "Q");
}

}  // namespace dclipse::filters::testing

#endif  // DCLIPSE_TEST_FILTERS_MOTION_TEST_UTIL_H_
