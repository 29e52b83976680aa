// R^N as a Lie group under addition, for biases and other vector states.
// Element and tangent are the same vector; every Jacobian is the identity.
// N may be Eigen::Dynamic (the composite's Euclidean blocks): sizes then come
// from the arguments, and Identity/Random take the dimension.
#ifndef DCLIPSE_LIE_EUCLIDEAN_H_
#define DCLIPSE_LIE_EUCLIDEAN_H_

#include <random>

#include <Eigen/Core>

namespace dclipse::lie {

template <int N>
struct Euclidean {
  static constexpr int kDof = N;
  static constexpr int kMatrixSize = N == Eigen::Dynamic ? Eigen::Dynamic : N + 1;
  static constexpr bool kIsVectorSpace = true;
  static constexpr const char* kName = "Euclidean";
  using Element = Eigen::Matrix<double, N, 1>;
  using Tangent = Eigen::Matrix<double, N, 1>;
  using Jacobian = Eigen::Matrix<double, N, N>;
  // The matrix representation [[0, x], [0, 0]] of the algebra.
  using Algebra = Eigen::Matrix<double, kMatrixSize, kMatrixSize>;

  static Element Identity(int n = N) { return Element::Zero(n); }
  static Element Inverse(const Element& x) { return -x; }
  static Element Compose(const Element& a, const Element& b) { return a + b; }
  static Element Exp(const Tangent& xi) { return xi; }
  static Tangent Log(const Element& x) { return x; }
  static Algebra Hat(const Tangent& xi) {
    const int n = static_cast<int>(xi.size());
    Algebra m = Algebra::Zero(n + 1, n + 1);
    m.topRightCorner(n, 1) = xi;
    return m;
  }
  static Tangent Vee(const Algebra& m) {
    const int n = static_cast<int>(m.rows()) - 1;
    return m.topRightCorner(n, 1);
  }
  static Jacobian Adjoint(const Element& x) { return Jacobian::Identity(x.size(), x.size()); }
  static Jacobian Jr(const Tangent& xi) { return Jacobian::Identity(xi.size(), xi.size()); }
  static Jacobian JrInv(const Tangent& xi) { return Jr(xi); }
  static Jacobian Jl(const Tangent& xi) { return Jr(xi); }
  static Jacobian JlInv(const Tangent& xi) { return Jr(xi); }
  static Element Plus(const Element& x, const Tangent& xi) { return x + xi; }
  static Tangent Minus(const Element& y, const Element& x) { return y - x; }
  static Element Project(const Element& x) { return x; }

  // Standard normal entries.
  template <class Rng>
  static Element Random(Rng& rng, int n = N) {
    std::normal_distribution<double> normal;
    Element x(n);
    for (int i = 0; i < n; ++i) x(i) = normal(rng);
    return x;
  }
};

using EuclideanX = Euclidean<Eigen::Dynamic>;

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_EUCLIDEAN_H_
