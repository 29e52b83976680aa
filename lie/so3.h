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

namespace internal {

// a.b in a fixed order of fused operations (see MulAdd).
inline double Dot(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return MulAdd(a.z(), b.z(), MulAdd(a.y(), b.y(), a.x() * b.x()));
}

// alpha I + beta a^ + gamma a a^T: every rotation-block polynomial in a^ is
// of this form, as a^ a^ = a a^T - |a|^2 I.
inline Eigen::Matrix3d RotationPolynomial(double alpha, double beta, double gamma,
                                          const Eigen::Vector3d& a) {
  const Eigen::Vector3d ga = gamma * a;
  const Eigen::Vector3d ba = beta * a;
  // Element by element (not Eigen's comma initializer) so that the compiler
  // can keep a temporary in registers.
  Eigen::Matrix3d m;
  m(0, 0) = MulAdd(ga.x(), a.x(), alpha);
  m(1, 0) = MulAdd(ga.y(), a.x(), ba.z());
  m(2, 0) = MulAdd(ga.z(), a.x(), -ba.y());
  m(0, 1) = MulAdd(ga.x(), a.y(), -ba.z());
  m(1, 1) = MulAdd(ga.y(), a.y(), alpha);
  m(2, 1) = MulAdd(ga.z(), a.y(), ba.x());
  m(0, 2) = MulAdd(ga.x(), a.z(), ba.y());
  m(1, 2) = MulAdd(ga.y(), a.z(), -ba.x());
  m(2, 2) = MulAdd(ga.z(), a.z(), alpha);
  return m;
}

// SO3::Log with its angle theta in [0, pi] and the angle's sine and cosine
// up to a common positive factor (1 for an exact rotation), which lets
// SE_K(3)::Log evaluate its coefficients without another sin and cos.
struct RotationLog {
  Eigen::Vector3d phi;
  double theta;
  double scaled_sin;  // |skew part of C|
  double scaled_cos;  // (trace(C) - 1) / 2

  // The coefficients at theta, from the normalized sine and cosine.
  RotationCoefficients Coefficients() const {
    const double inv_norm = 1.0 / std::sqrt(scaled_sin * scaled_sin + scaled_cos * scaled_cos);
    return RotationCoefficients(theta, scaled_sin * inv_norm, scaled_cos * inv_norm);
  }
};

}  // namespace internal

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
    const internal::RotationCoefficients k(internal::Dot(phi, phi));
    return ExpWith(phi, k);
  }

  // Exp with precomputed coefficients, shared by SE(3) and SE_2(3).
  static Element ExpWith(const Tangent& phi, const internal::RotationCoefficients& k) {
    // phi^ phi^ = phi phi^T - theta^2 I.
    return internal::RotationPolynomial(internal::MulAdd(-k.B(), k.theta_squared(), 1.0), k.A(),
                                        k.B(), phi);
  }

  // Robust over the whole range: near 0 through atan2 of the skew part, near
  // pi with the axis taken from the symmetric part. Only the skew part of a
  // matrix that is not quite a rotation contributes to first order, which is
  // what makes the Ceres manifold's MinusJacobian the Plus pseudo-inverse.
  static Tangent Log(const Element& c) { return LogWithAngle(c).phi; }

  // Log with its angle's theta, sin and cos, shared with SE_K(3)::Log, which
  // passes its rotation block as it is (a copy would cost store-forwarding
  // stalls on the loads here).
  template <class Derived>
  static internal::RotationLog LogWithAngle(const Eigen::MatrixBase<Derived>& c) {
    const Eigen::Vector3d s =
        0.5 * Eigen::Vector3d(c(2, 1) - c(1, 2), c(0, 2) - c(2, 0), c(1, 0) - c(0, 1));
    const double cos_theta = 0.5 * (c.trace() - 1.0);
    const double sin_theta = s.norm();
    const double theta = internal::Atan2(sin_theta, cos_theta);
    if (cos_theta > kLogNearPiCosine) {
      // theta / sin(theta) = 1 + theta^2/6 + 7 theta^4/360 + 31 theta^6/15120.
      const double t = theta * theta;
      const double scale = theta < kLogTaylorThreshold
                               ? 1.0 + t * (1.0 / 6.0 + t * (7.0 / 360.0 + t * 31.0 / 15120.0))
                               : theta / sin_theta;
      return {scale * s, theta, sin_theta, cos_theta};
    }
    // (C + C^T)/2 - cos I = (1 - cos) a a^T: the column with the largest
    // diagonal entry is the best-conditioned multiple of the axis.
    Eigen::Matrix3d sym = 0.5 * (c + c.transpose());
    sym.diagonal().array() -= cos_theta;
    int k = 0;
    sym.diagonal().maxCoeff(&k);
    Eigen::Vector3d axis = sym.col(k).normalized();
    if (axis.dot(s) < 0.0) axis = -axis;
    return {theta * axis, theta, sin_theta, cos_theta};
  }

  static Jacobian Jl(const Tangent& phi) {
    const internal::RotationCoefficients k(internal::Dot(phi, phi));
    return JlWith(phi, k);
  }
  static Jacobian Jr(const Tangent& phi) { return Jl(-phi); }

  static Jacobian JlWith(const Tangent& phi, const internal::RotationCoefficients& k) {
    return internal::RotationPolynomial(internal::MulAdd(-k.C(), k.theta_squared(), 1.0), k.B(),
                                        k.C(), phi);
  }

  static Jacobian JlInv(const Tangent& phi) {
    const internal::RotationCoefficients k(internal::Dot(phi, phi));
    return JlInvWith(phi, k);
  }
  static Jacobian JrInv(const Tangent& phi) { return JlInv(-phi); }

  static Jacobian JlInvWith(const Tangent& phi, const internal::RotationCoefficients& k) {
    return internal::RotationPolynomial(internal::MulAdd(-k.D(), k.theta_squared(), 1.0), -0.5,
                                        k.D(), phi);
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
