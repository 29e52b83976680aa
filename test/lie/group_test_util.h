// Test helpers shared by the Lie group suites: references computed in long
// double from power series (independent of the closed forms under test), the
// matrix representation of any group, sampled tangents with a chosen rotation
// angle, and tangent-space central differences.
#ifndef DCLIPSE_TEST_LIE_GROUP_TEST_UTIL_H_
#define DCLIPSE_TEST_LIE_GROUP_TEST_UTIL_H_

#include <cmath>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Dense>

#include "lie/lie.h"

namespace dclipse::lie::testing {

using LongMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

// The matrix of a group element; a Euclidean vector x is [[I, x], [0, 1]].
template <class G>
Eigen::MatrixXd ToMatrix(const typename G::Element& x) {
  if constexpr (G::kIsVectorSpace) {
    const int n = static_cast<int>(x.size());
    Eigen::MatrixXd m = Eigen::MatrixXd::Identity(n + 1, n + 1);
    m.topRightCorner(n, 1) = x;
    return m;
  } else {
    return x;
  }
}

// The algebra's adjoint ad(xi), eta -> vee([Hat(xi), Hat(eta)]), built from
// Hat and Vee only. Its entries are signed copies of xi's entries, so it is
// exact in double.
template <class G>
Eigen::MatrixXd SmallAdjoint(const typename G::Tangent& xi) {
  const int n = static_cast<int>(xi.size());
  Eigen::MatrixXd ad(n, n);
  const Eigen::MatrixXd hat = G::Hat(xi);
  for (int j = 0; j < n; ++j) {
    const typename G::Tangent e = G::Tangent::Unit(n, j);
    const Eigen::MatrixXd he = G::Hat(e);
    const typename G::Algebra bracket = hat * he - he * hat;
    ad.col(j) = G::Vee(bracket);
  }
  return ad;
}

// sum_k a^k / (k + offset)!, summed in long double until the terms vanish.
inline LongMatrix PowerSeries(const LongMatrix& a, int offset) {
  const int n = static_cast<int>(a.rows());
  LongMatrix term = LongMatrix::Identity(n, n);
  long double factorial = 1.0L;
  for (int k = 2; k <= offset; ++k) factorial *= k;
  term /= factorial;
  LongMatrix sum = term;
  for (int k = 1; k < 200; ++k) {
    term = (term * a) / static_cast<long double>(k + offset);
    sum += term;
    if (term.cwiseAbs().maxCoeff() < 1e-40L) break;
  }
  return sum;
}

// Exp(xi) as a matrix, from the series of exp(Hat(xi)).
template <class G>
Eigen::MatrixXd ReferenceExp(const typename G::Tangent& xi) {
  const Eigen::MatrixXd hat = G::Hat(xi);
  return PowerSeries(hat.cast<long double>(), 0).template cast<double>();
}

// Jl(xi) = sum_k ad(xi)^k / (k+1)!; JlInv as its long double inverse.
template <class G>
LongMatrix ReferenceJlLong(const typename G::Tangent& xi) {
  return PowerSeries(SmallAdjoint<G>(xi).template cast<long double>(), 1);
}
template <class G>
Eigen::MatrixXd ReferenceJl(const typename G::Tangent& xi) {
  return ReferenceJlLong<G>(xi).template cast<double>();
}
template <class G>
Eigen::MatrixXd ReferenceJr(const typename G::Tangent& xi) {
  return ReferenceJl<G>(-xi);
}
template <class G>
Eigen::MatrixXd ReferenceJlInv(const typename G::Tangent& xi) {
  return ReferenceJlLong<G>(xi).inverse().template cast<double>();
}
template <class G>
Eigen::MatrixXd ReferenceJrInv(const typename G::Tangent& xi) {
  return ReferenceJlInv<G>(-xi);
}

// A tangent vector whose rotation part has angle theta (a random axis or
// sign) and whose other entries are normal with standard deviation `scale`.
// For a Euclidean group the whole vector has norm theta * scale.
template <class G, class Rng>
typename G::Tangent TangentWithAngle(double theta, double scale, Rng& rng) {
  std::normal_distribution<double> normal;
  typename G::Tangent xi;
  for (int i = 0; i < xi.size(); ++i) xi(i) = scale * normal(rng);
  if constexpr (G::kIsVectorSpace) {
    xi *= theta / xi.norm();
  } else if constexpr (std::is_same_v<G, SO2> || std::is_same_v<G, SE2>) {
    xi(0) = normal(rng) < 0.0 ? -theta : theta;
  } else {
    xi.template head<3>() *= theta / xi.template head<3>().norm();
  }
  return xi;
}

// Names typed tests after the group ("SE2", "SE23", ...).
class GroupNames {
 public:
  template <class G>
  static std::string GetName(int) {
    return G::kName;
  }
};

// Central differences of f: R^n -> R^m (given as Eigen vectors) at x.
template <class F>
Eigen::MatrixXd CentralDifference(const F& f, const Eigen::VectorXd& x, double step) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd j(f0.size(), x.size());
  for (int k = 0; k < x.size(); ++k) {
    Eigen::VectorXd xp = x, xm = x;
    xp(k) += step;
    xm(k) -= step;
    j.col(k) = (f(xp) - f(xm)) / (2.0 * step);
  }
  return j;
}

inline double RelativeError(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected) {
  const double scale = expected.norm();
  return (actual - expected).norm() / (scale > 0.0 ? scale : 1.0);
}

// Rotation angles of the sweep: 1e-10 .. pi, with points on both sides of
// every Taylor threshold.
inline std::vector<double> AngleSweep() {
  return {1e-10, 1e-9, 1e-8, 1e-7, 1e-6,        1e-5,        1e-4,        9.99e-4, 1.001e-3, 3e-3,
          1e-2,  0.05, 0.1,  0.3,  0.499,       0.501,       0.7,         0.999,   1.001,    1.5,
          2.0,   2.5,  3.0,  3.1,  M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-9, M_PI};
}

}  // namespace dclipse::lie::testing

#endif  // DCLIPSE_TEST_LIE_GROUP_TEST_UTIL_H_
