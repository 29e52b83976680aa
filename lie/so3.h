// SO(3): rotations in 3D as 3x3 direction cosine matrices.
//
// Tangent: phi in R^3 (rotation vector). Right perturbation:
// Plus(C, phi) = C Exp(phi), Minus(D, C) = Log(C^-1 D).
//
//   Exp(phi) = I + A phi^ + B phi^ phi^                      (Rodrigues)
//   Jl(phi)  = I + B phi^ + C phi^ phi^,   Jr(phi) = Jl(-phi)
//   JlInv    = I - phi^ / 2 + D phi^ phi^, JrInv(phi) = JlInv(-phi)
// with the coefficients A..D of lie/coefficients.h.
#ifndef DCLIPSE_LIE_SO3_H_
#define DCLIPSE_LIE_SO3_H_

#include <cmath>
#include <random>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "lie/coefficients.h"

namespace dclipse::lie {

// The skew-symmetric matrix with Skew(a) b = a x b.
inline Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

struct SO3 {
  static constexpr int kDof = 3;
  static constexpr int kMatrixSize = 3;
  static constexpr bool kIsVectorSpace = false;
  static constexpr const char* kName = "SO3";
  using Element = Eigen::Matrix3d;
  using Tangent = Eigen::Vector3d;
  using Jacobian = Eigen::Matrix3d;
  using Algebra = Eigen::Matrix3d;

  static Element Identity() { return Element::Identity(); }
  static Element Inverse(const Element& c) { return c.transpose(); }
  static Element Compose(const Element& a, const Element& b) { return a * b; }
  static Algebra Hat(const Tangent& phi) { return Skew(phi); }
  static Tangent Vee(const Algebra& m) { return Tangent(m(2, 1), m(0, 2), m(1, 0)); }
  static Jacobian Adjoint(const Element& c) { return c; }

  static Element Exp(const Tangent& phi) {
    const internal::RotationCoefficients k(phi.squaredNorm());
    return ExpWith(phi, k);
  }

  // Exp with precomputed coefficients, shared by SE(3) and SE_2(3).
  static Element ExpWith(const Tangent& phi, const internal::RotationCoefficients& k) {
    const Eigen::Matrix3d s = Skew(phi);
    // phi^ phi^ = phi phi^T - theta^2 I.
    Eigen::Matrix3d s2 = phi * phi.transpose();
    s2.diagonal().array() -= k.theta_squared();
    Element c = k.A() * s + k.B() * s2;
    c.diagonal().array() += 1.0;
    return c;
  }

  // Robust over the whole range: near 0 through atan2 of the skew part, near
  // pi with the axis taken from the symmetric part. Only the skew part of a
  // matrix that is not quite a rotation contributes to first order, which is
  // what makes the Ceres manifold's MinusJacobian the Plus pseudo-inverse.
  static Tangent Log(const Element& c) {
    const Eigen::Vector3d s =
        0.5 * Eigen::Vector3d(c(2, 1) - c(1, 2), c(0, 2) - c(2, 0), c(1, 0) - c(0, 1));
    const double cos_theta = 0.5 * (c.trace() - 1.0);
    const double sin_theta = s.norm();
    const double theta = std::atan2(sin_theta, cos_theta);
    if (cos_theta > kLogNearPiCosine) {
      // theta / sin(theta) = 1 + theta^2/6 + 7 theta^4/360 + 31 theta^6/15120.
      const double t = theta * theta;
      const double scale = theta < kLogTaylorThreshold
                               ? 1.0 + t * (1.0 / 6.0 + t * (7.0 / 360.0 + t * 31.0 / 15120.0))
                               : theta / sin_theta;
      return scale * s;
    }
    // (C + C^T)/2 - cos I = (1 - cos) a a^T: the column with the largest
    // diagonal entry is the best-conditioned multiple of the axis.
    Eigen::Matrix3d sym = 0.5 * (c + c.transpose());
    sym.diagonal().array() -= cos_theta;
    int k = 0;
    sym.diagonal().maxCoeff(&k);
    Eigen::Vector3d axis = sym.col(k).normalized();
    if (axis.dot(s) < 0.0) axis = -axis;
    return theta * axis;
  }

  static Jacobian Jl(const Tangent& phi) {
    const internal::RotationCoefficients k(phi.squaredNorm());
    return JlWith(phi, k);
  }
  static Jacobian Jr(const Tangent& phi) { return Jl(-phi); }

  static Jacobian JlWith(const Tangent& phi, const internal::RotationCoefficients& k) {
    const Eigen::Matrix3d s = Skew(phi);
    Eigen::Matrix3d s2 = phi * phi.transpose();
    s2.diagonal().array() -= k.theta_squared();
    Jacobian j = k.B() * s + k.C() * s2;
    j.diagonal().array() += 1.0;
    return j;
  }

  static Jacobian JlInv(const Tangent& phi) {
    const internal::RotationCoefficients k(phi.squaredNorm());
    return JlInvWith(phi, k);
  }
  static Jacobian JrInv(const Tangent& phi) { return JlInv(-phi); }

  static Jacobian JlInvWith(const Tangent& phi, const internal::RotationCoefficients& k) {
    const Eigen::Matrix3d s = Skew(phi);
    Eigen::Matrix3d s2 = phi * phi.transpose();
    s2.diagonal().array() -= k.theta_squared();
    Jacobian j = -0.5 * s + k.D() * s2;
    j.diagonal().array() += 1.0;
    return j;
  }

  static Element Plus(const Element& c, const Tangent& phi) { return c * Exp(phi); }
  static Tangent Minus(const Element& d, const Element& c) { return Log(c.transpose() * d); }

  // The nearest rotation in the Frobenius norm (polar decomposition).
  static Element Project(const Element& c) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(c, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    return svd.matrixU() * d * svd.matrixV().transpose();
  }

  // A rotation with axis uniform on the sphere and angle uniform in [0, pi].
  template <class Rng>
  static Element Random(Rng& rng) {
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> angle(0.0, M_PI);
    Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
    return Exp(angle(rng) * axis.normalized());
  }

  // Log switches to the symmetric-part axis below this cos(theta).
  static constexpr double kLogNearPiCosine = -0.5;
  static constexpr double kLogTaylorThreshold = 1e-3;
};

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_SO3_H_
