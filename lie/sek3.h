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
    // Only the zero blocks above the diagonal are cleared: zeroing the whole
    // matrix first costs a memset call as long as the rest.
    Jacobian ad;
    ad.template topLeftCorner<3, 3>() = c;
    ad.template topRightCorner<3, 3 * K>().setZero();
    for (int k = 0; k < K; ++k) {
      const int row = 3 + 3 * k;
      ad.template block<3, 3>(row, 0) = Skew(x.template block<3, 1>(0, 3 + k)) * c;
      for (int l = 0; l < K; ++l) {
        if (l != k) ad.template block<3, 3>(row, 3 + 3 * l).setZero();
      }
      ad.template block<3, 3>(row, row) = c;
    }
    return ad;
  }

  static Element Exp(const Tangent& xi) {
    const Eigen::Vector3d phi = xi.template head<3>();
    const internal::RotationCoefficients coeffs(internal::Dot(phi, phi));
    Element x;
    x.template topLeftCorner<3, 3>() = SO3::ExpWith(phi, coeffs);
    const Eigen::Matrix3d jl = SO3::JlWith(phi, coeffs);
    for (int k = 0; k < K; ++k)
      x.template block<3, 1>(0, 3 + k) = jl * xi.template segment<3>(3 + 3 * k);
    x.template bottomLeftCorner<K, 3>().setZero();
    x.template bottomRightCorner<K, K>().setIdentity();
    return x;
  }

  static Tangent Log(const Element& x) {
    Tangent xi;
    const internal::RotationLog log = SO3::LogWithAngle(x.template topLeftCorner<3, 3>());
    const Eigen::Matrix3d jl_inv = SO3::JlInvWith(log.phi, log.Coefficients());
    xi.template head<3>() = log.phi;
    for (int k = 0; k < K; ++k)
      xi.template segment<3>(3 + 3 * k) = jl_inv * x.template block<3, 1>(0, 3 + k);
    return xi;
  }

  static Jacobian Jl(const Tangent& xi) {
    const Eigen::Vector3d phi = xi.template head<3>();
    const internal::RotationCoefficients coeffs(internal::Dot(phi, phi));
    Jacobian out;
    SetBlockTriangular(SO3::JlWith(phi, coeffs), &out);
    for (int k = 0; k < K; ++k) {
      const int row = 3 + 3 * k;
      out.template block<3, 3>(row, 0) = Q(phi, xi.template segment<3>(row), coeffs);
    }
    return out;
  }
  static Jacobian Jr(const Tangent& xi) { return Jl(-xi); }

  static Jacobian JlInv(const Tangent& xi) {
    const Eigen::Vector3d phi = xi.template head<3>();
    const internal::RotationCoefficients coeffs(internal::Dot(phi, phi));
    Jacobian out;
    SetBlockTriangular(SO3::JlInvWith(phi, coeffs), &out);
    // -J^-1 Q J^-1 = -rho^ / 2 + D (rho_perp phi^T + phi rho_perp^T)
    //                + C / (2 B) (phi phi^T phi.rho / theta^2 - phi.rho I).
    const double c_over_2b = coeffs.C() / (2.0 * coeffs.B());
    for (int k = 0; k < K; ++k) {
      const int row = 3 + 3 * k;
      const Eigen::Vector3d rho = xi.template segment<3>(row);
      out.template block<3, 3>(row, 0) =
          CouplingBlock(-0.5 * rho, phi, rho, coeffs.theta_squared(), coeffs.D(), c_over_2b);
    }
    return out;
  }
  static Jacobian JrInv(const Tangent& xi) { return JlInv(-xi); }

  // Barfoot's Q(phi, rho), the coupling block of the left Jacobian. With
  // a = phi^, b = rho^, and rho = rho_par + rho_perp split along and across
  // phi, a^T b = b^T a = 0 and the products of skew matrices reduce to
  //   Q = B b + (2E - C) phi.rho a + C (rho_perp phi^T + phi rho_perp^T)
  //       + (B - C) (phi phi^T phi.rho / theta^2 - phi.rho I),
  // where F has dropped out.
  static Eigen::Matrix3d Q(const Eigen::Vector3d& phi, const Eigen::Vector3d& rho,
                           const internal::RotationCoefficients& coeffs) {
    const double e_coeff = (2.0 * coeffs.E() - coeffs.C()) * internal::Dot(phi, rho);
    const Eigen::Vector3d skew(internal::MulAdd(coeffs.B(), rho.x(), e_coeff * phi.x()),
                               internal::MulAdd(coeffs.B(), rho.y(), e_coeff * phi.y()),
                               internal::MulAdd(coeffs.B(), rho.z(), e_coeff * phi.z()));
    return CouplingBlock(skew, phi, rho, coeffs.theta_squared(), coeffs.C(),
                         coeffs.B() - coeffs.C());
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

 private:
  // Skew(s) + w (rho_perp phi^T + phi rho_perp^T) + z (phi phi^T p - phi.rho I),
  // with p = phi.rho / theta^2 and rho_perp = rho - p phi, the shape of the
  // coupling blocks of Jl and JlInv. At theta = 0 the terms with p vanish.
  static Eigen::Matrix3d CouplingBlock(const Eigen::Vector3d& s, const Eigen::Vector3d& phi,
                                       const Eigen::Vector3d& rho, double theta_squared, double w,
                                       double z) {
    const double d = internal::Dot(phi, rho);
    const double p = theta_squared > 0.0 ? d / theta_squared : 0.0;
    // The symmetric part is q phi^T + phi q^T - z d I with
    // q = w rho_perp + z/2 rho_par.
    const double half_zp = 0.5 * z * p;
    Eigen::Vector3d q;
    for (int i = 0; i < 3; ++i) {
      const double rho_perp = internal::MulAdd(-p, phi(i), rho(i));
      q(i) = internal::MulAdd(w, rho_perp, half_zp * phi(i));
    }
    Eigen::Matrix3d m;
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) {
        m(i, j) = internal::MulAdd(q(i), phi(j), phi(i) * q(j));
      }
    }
    for (int i = 0; i < 3; ++i) m(i, i) = internal::MulAdd(-z, d, m(i, i));
    m(1, 0) += s.z();
    m(2, 0) -= s.y();
    m(0, 1) -= s.z();
    m(2, 1) += s.x();
    m(0, 2) += s.y();
    m(1, 2) -= s.x();
    return m;
  }

  // Fills out with the block lower-triangular pattern of Jl and JlInv: the
  // rotation block j on the diagonal and zeros above it and between the
  // translation blocks. The first block column below j is left to the caller.
  static void SetBlockTriangular(const Eigen::Matrix3d& j, Jacobian* out) {
    out->template topRightCorner<3, 3 * K>().setZero();
    for (int k = 0; k < K; ++k) {
      const int row = 3 + 3 * k;
      for (int l = 0; l < K; ++l) {
        if (l == k) {
          out->template block<3, 3>(row, row) = j;
        } else {
          out->template block<3, 3>(row, 3 + 3 * l).setZero();
        }
      }
    }
    out->template topLeftCorner<3, 3>() = j;
  }
};

using SE3 = SEK3<1>;
using SE23 = SEK3<2>;

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_SEK3_H_
