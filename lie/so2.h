// SO(2): rotations in the plane as 2x2 matrices. Tangent: [phi].
// The group is commutative: Adjoint = Jr = Jl = 1.
#ifndef DCLIPSE_LIE_SO2_H_
#define DCLIPSE_LIE_SO2_H_

#include <cmath>
#include <random>

#include <Eigen/Core>

#include "lie/coefficients.h"

namespace dclipse::lie {

// The 2x2 rotation by phi.
inline Eigen::Matrix2d Rotation2(double phi) {
  const double c = std::cos(phi);
  const double s = std::sin(phi);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

// The sine and cosine that a 2x2 matrix's angle is read from: its skew and
// symmetric parts, so that for a matrix that is not quite a rotation only the
// skew part matters to first order (the Ceres manifold's MinusJacobian relies
// on it). They are those of the angle times a positive scale.
inline internal::SineCosine SineCosineParts(const Eigen::Matrix2d& c) {
  return {0.5 * (c(1, 0) - c(0, 1)), 0.5 * (c(0, 0) + c(1, 1))};
}

// The angle of a 2x2 matrix, in [-pi, pi], from SineCosineParts.
inline double Angle2(const Eigen::Matrix2d& c) {
  const internal::SineCosine sc = SineCosineParts(c);
  return std::atan2(sc.sin, sc.cos);
}

struct SO2 {
  static constexpr int kDof = 1;
  static constexpr int kMatrixSize = 2;
  static constexpr bool kIsVectorSpace = false;
  static constexpr const char* kName = "SO2";
  using Element = Eigen::Matrix2d;
  using Tangent = Eigen::Matrix<double, 1, 1>;
  using Jacobian = Eigen::Matrix<double, 1, 1>;
  using Algebra = Eigen::Matrix2d;

  static Element Identity() { return Element::Identity(); }
  static Element Inverse(const Element& c) { return c.transpose(); }
  static Element Compose(const Element& a, const Element& b) { return a * b; }
  static Element Exp(const Tangent& phi) { return Rotation2(phi(0)); }
  static Tangent Log(const Element& c) { return Tangent(Angle2(c)); }
  static Algebra Hat(const Tangent& phi) {
    Algebra m;
    m << 0.0, -phi(0), phi(0), 0.0;
    return m;
  }
  static Tangent Vee(const Algebra& m) { return Tangent(m(1, 0)); }
  static Jacobian Adjoint(const Element&) { return Jacobian::Identity(); }
  static Jacobian Jr(const Tangent&) { return Jacobian::Identity(); }
  static Jacobian JrInv(const Tangent&) { return Jacobian::Identity(); }
  static Jacobian Jl(const Tangent&) { return Jacobian::Identity(); }
  static Jacobian JlInv(const Tangent&) { return Jacobian::Identity(); }
  static Element Plus(const Element& c, const Tangent& phi) { return c * Exp(phi); }
  static Tangent Minus(const Element& d, const Element& c) { return Log(c.transpose() * d); }
  static Element Project(const Element& c) { return Rotation2(Angle2(c)); }

  // Angle uniform in [-pi, pi).
  template <class Rng>
  static Element Random(Rng& rng) {
    std::uniform_real_distribution<double> angle(-M_PI, M_PI);
    return Rotation2(angle(rng));
  }
};

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_SO2_H_
