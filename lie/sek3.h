// SE_K(3): a rotation C with K translation-like vectors t_1..t_K, as the
// (3+K)x(3+K) matrix [[C, t_1 .. t_K], [0, I]]. K = 1 is SE(3) (pose),
// K = 2 is SE_2(3) (extended pose, t_1 = velocity, t_2 = position).
//
// Tangent ordering (as pymlg/navlie): [phi; rho_1; ...; rho_K], so SE(3) is
// [phi; r] and SE_2(3) is [phi; v; r].
//
//   Exp(xi) = [[Exp(phi), Jl(phi) rho_1 .. Jl(phi) rho_K], [0, I]]
//   Jl(xi)  = [[Jl(phi), 0 ..], [Q(phi, rho_k), .. Jl(phi) ..]]   (block rows k)
//   JlInv   = [[J^-1, 0 ..], [-J^-1 Q(phi, rho_k) J^-1, .. J^-1 ..]]
//   Jr(xi) = Jl(-xi), JrInv(xi) = JlInv(-xi)
// with Q Barfoot's matrix (State Estimation for Robotics, eq. 7.86), whose
// coefficients C, E, F have their own Taylor branches (lie/coefficients.h).
#ifndef DCLIPSE_LIE_SEK3_H_
#define DCLIPSE_LIE_SEK3_H_

#include <random>

#include <Eigen/Core>

#include "lie/coefficients.h"
#include "lie/so3.h"

namespace dclipse::lie {

template <int K>
struct SEK3 {
  static_assert(K >= 1, "SE_K(3) needs at least one translation; use SO3 for K = 0");
  static constexpr int kDof = 3 + 3 * K;
  static constexpr int kMatrixSize = 3 + K;
  static constexpr bool kIsVectorSpace = false;
  static constexpr const char* kName = K == 1 ? "SE3" : (K == 2 ? "SE23" : "SEK3");
  using Element = Eigen::Matrix<double, kMatrixSize, kMatrixSize>;
  using Tangent = Eigen::Matrix<double, kDof, 1>;
  using Jacobian = Eigen::Matrix<double, kDof, kDof>;
  using Algebra = Element;

  static Element Identity() { return Element::Identity(); }

  static Eigen::Matrix3d Rotation(const Element& x) { return x.template topLeftCorner<3, 3>(); }

  static Element Inverse(const Element& x) {
    Element inv = Element::Identity();
    const Eigen::Matrix3d ct = x.template topLeftCorner<3, 3>().transpose();
    inv.template topLeftCorner<3, 3>() = ct;
    inv.template topRightCorner<3, K>() = -ct * x.template topRightCorner<3, K>();
    return inv;
  }

  static Element Compose(const Element& a, const Element& b) { return a * b; }

  static Algebra Hat(const Tangent& xi) {
    Algebra m = Algebra::Zero();
    m.template topLeftCorner<3, 3>() = Skew(xi.template head<3>());
    for (int k = 0; k < K; ++k)
      m.template block<3, 1>(0, 3 + k) = xi.template segment<3>(3 + 3 * k);
    return m;
  }

  static Tangent Vee(const Algebra& m) {
    Tangent xi;
    xi.template head<3>() = SO3::Vee(m.template topLeftCorner<3, 3>());
    for (int k = 0; k < K; ++k)
      xi.template segment<3>(3 + 3 * k) = m.template block<3, 1>(0, 3 + k);
    return xi;
  }

  static Jacobian Adjoint(const Element& x) {
    const Eigen::Matrix3d c = x.template topLeftCorner<3, 3>();
    Jacobian ad = Jacobian::Zero();
    ad.template topLeftCorner<3, 3>() = c;
    for (int k = 0; k < K; ++k) {
      const int row = 3 + 3 * k;
      ad.template block<3, 3>(row, 0) = Skew(x.template block<3, 1>(0, 3 + k)) * c;
      ad.template block<3, 3>(row, row) = c;
    }
    return ad;
  }

  static Element Exp(const Tangent& xi) {
    const Eigen::Vector3d phi = xi.template head<3>();
    const internal::RotationCoefficients coeffs(phi.squaredNorm());
    Element x = Element::Identity();
    x.template topLeftCorner<3, 3>() = SO3::ExpWith(phi, coeffs);
    const Eigen::Matrix3d jl = SO3::JlWith(phi, coeffs);
    for (int k = 0; k < K; ++k)
      x.template block<3, 1>(0, 3 + k) = jl * xi.template segment<3>(3 + 3 * k);
    return x;
  }

  static Tangent Log(const Element& x) {
    Tangent xi;
    const Eigen::Vector3d phi = SO3::Log(x.template topLeftCorner<3, 3>());
    const internal::RotationCoefficients coeffs(phi.squaredNorm());
    const Eigen::Matrix3d jl_inv = SO3::JlInvWith(phi, coeffs);
    xi.template head<3>() = phi;
    for (int k = 0; k < K; ++k)
      xi.template segment<3>(3 + 3 * k) = jl_inv * x.template block<3, 1>(0, 3 + k);
    return xi;
  }

  static Jacobian Jl(const Tangent& xi) {
    const Eigen::Vector3d phi = xi.template head<3>();
    const internal::RotationCoefficients coeffs(phi.squaredNorm());
    const Eigen::Matrix3d j = SO3::JlWith(phi, coeffs);
    Jacobian out = Jacobian::Zero();
    out.template topLeftCorner<3, 3>() = j;
    for (int k = 0; k < K; ++k) {
      const int row = 3 + 3 * k;
      out.template block<3, 3>(row, 0) = Q(phi, xi.template segment<3>(row), coeffs);
      out.template block<3, 3>(row, row) = j;
    }
    return out;
  }
  static Jacobian Jr(const Tangent& xi) { return Jl(-xi); }

  static Jacobian JlInv(const Tangent& xi) {
    const Eigen::Vector3d phi = xi.template head<3>();
    const internal::RotationCoefficients coeffs(phi.squaredNorm());
    const Eigen::Matrix3d j_inv = SO3::JlInvWith(phi, coeffs);
    Jacobian out = Jacobian::Zero();
    out.template topLeftCorner<3, 3>() = j_inv;
    for (int k = 0; k < K; ++k) {
      const int row = 3 + 3 * k;
      out.template block<3, 3>(row, 0) =
          -j_inv * Q(phi, xi.template segment<3>(row), coeffs) * j_inv;
      out.template block<3, 3>(row, row) = j_inv;
    }
    return out;
  }
  static Jacobian JrInv(const Tangent& xi) { return JlInv(-xi); }

  // Barfoot's Q(phi, rho), the coupling block of the left Jacobian. With
  // a = phi^, b = rho^ it uses (ab)^T = ba, (aab)^T = -baa and
  // (abaa)^T = aaba, so four 3x3 products suffice.
  static Eigen::Matrix3d Q(const Eigen::Vector3d& phi, const Eigen::Vector3d& rho,
                           const internal::RotationCoefficients& coeffs) {
    const Eigen::Matrix3d a = Skew(phi);
    const Eigen::Matrix3d b = Skew(rho);
    const Eigen::Matrix3d ab = a * b;
    const Eigen::Matrix3d aba = a * ab.transpose();
    const Eigen::Matrix3d aab = a * ab;
    const Eigen::Matrix3d abaa = aba * a;
    return 0.5 * b + coeffs.C() * (ab + ab.transpose() + aba) +
           coeffs.E() * (aab - aab.transpose() - 3.0 * aba) +
           coeffs.F() * (abaa + abaa.transpose());
  }

  static Element Plus(const Element& x, const Tangent& xi) { return x * Exp(xi); }
  static Tangent Minus(const Element& y, const Element& x) { return Log(Inverse(x) * y); }

  // Re-orthonormalizes the rotation and restores the constant bottom rows.
  static Element Project(const Element& x) {
    Element p = Element::Identity();
    p.template topLeftCorner<3, 3>() = SO3::Project(x.template topLeftCorner<3, 3>());
    p.template topRightCorner<3, K>() = x.template topRightCorner<3, K>();
    return p;
  }

  // Rotation as SO3::Random, translations standard normal.
  template <class Rng>
  static Element Random(Rng& rng) {
    std::normal_distribution<double> normal;
    Element x = Element::Identity();
    x.template topLeftCorner<3, 3>() = SO3::Random(rng);
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < 3; ++i) x(i, 3 + k) = normal(rng);
    return x;
  }
};

using SE3 = SEK3<1>;
using SE23 = SEK3<2>;

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_SEK3_H_
