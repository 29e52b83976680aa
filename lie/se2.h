// SE(2): planar poses as 3x3 matrices [[R, t], [0, 1]]. Tangent: [phi, x, y],
// rho = [x, y].
//
// With h = phi / 2, J = [[0, -1], [1, 0]] and the coefficients A, B, C, D of
// theta = |phi| (lie/coefficients.h: A = sin / theta, B = (1 - cos) / theta^2,
// C = (theta - sin) / theta^3, D = (1 - h cot h) / theta^2):
//   Exp(xi) = [[R(phi), V(phi) rho], [0, 1]],  V(phi) = A I + phi B J
//   V^-1    = h cot h I - h J
//   Jr(xi)  = [[1, 0], [q, V(-phi)]],  q = (phi C I + B J) rho
//   JrInv   = [[1, 0], [-V(-phi)^-1 q, V(-phi)^-1]]
//           = [[1, 0], [phi D rho - J rho / 2, h cot h I + h J]]
// since h cot h B = A / 2, h phi C = (1 - A) / 2 and h cot h C - B / 2 = -D;
// Jl(xi) = Jr(-xi). Exp and Jr need A, B (and C), JrInv only D and h cot h,
// Log only h cot h: below kPolynomialDMaxTheta both from PolynomialD, without
// a sine or cosine, above it h cot h from the sine and cosine (for Log the
// matrix's own).
#ifndef DCLIPSE_LIE_SE2_H_
#define DCLIPSE_LIE_SE2_H_

#include <cmath>
#include <random>

#include <Eigen/Core>

#include "lie/coefficients.h"
#include "lie/so2.h"

namespace dclipse::lie {

struct SE2 {
  static constexpr int kDof = 3;
  static constexpr int kMatrixSize = 3;
  static constexpr bool kIsVectorSpace = false;
  static constexpr const char* kName = "SE2";
  using Element = Eigen::Matrix3d;
  using Tangent = Eigen::Vector3d;
  using Jacobian = Eigen::Matrix3d;
  using Algebra = Eigen::Matrix3d;

  static Element Identity() { return Element::Identity(); }

  static Element Make(double phi, const Eigen::Vector2d& r) {
    Element x = Element::Identity();
    x.topLeftCorner<2, 2>() = Rotation2(phi);
    x.topRightCorner<2, 1>() = r;
    return x;
  }

  static Element Inverse(const Element& x) {
    Element inv = Element::Identity();
    const Eigen::Matrix2d ct = x.topLeftCorner<2, 2>().transpose();
    inv.topLeftCorner<2, 2>() = ct;
    inv.topRightCorner<2, 1>() = -ct * x.topRightCorner<2, 1>();
    return inv;
  }

  // a * b with the last rows (0, 0, 1) of both taken as they are: the same
  // products and sums in the same order as in the matrix product, whose other
  // terms vanish, so the result is a * b's to the bit, up to the sign of a
  // zero entry (the product's vanishing terms can turn -0 into +0).
  static Element Compose(const Element& a, const Element& b) {
    Element x;
    x.topLeftCorner<2, 3>().noalias() = a.topLeftCorner<2, 2>() * b.topLeftCorner<2, 3>();
    x.topRightCorner<2, 1>() += a.topRightCorner<2, 1>();
    x.row(2) << 0.0, 0.0, 1.0;
    return x;
  }

  static Algebra Hat(const Tangent& xi) {
    Algebra m = Algebra::Zero();
    m(0, 1) = -xi(0);
    m(1, 0) = xi(0);
    m(0, 2) = xi(1);
    m(1, 2) = xi(2);
    return m;
  }
  static Tangent Vee(const Algebra& m) { return Tangent(m(1, 0), m(0, 2), m(1, 2)); }

  static Jacobian Adjoint(const Element& x) {
    Jacobian ad;
    ad.col(0) << 1.0, x(1, 2), -x(0, 2);
    ad.topRightCorner<1, 2>().setZero();
    ad.bottomRightCorner<2, 2>() = x.topLeftCorner<2, 2>();
    return ad;
  }

  // Exp, Jr and JrInv are flattened (every call in them inlined): GCC would
  // call SinCos out of line from them, and forcing it inline everywhere
  // instead (always_inline) changes the code of RotationCoefficients, which
  // made some of SE3's and SE23's functions up to 15% slower.
  [[gnu::flatten]] static Element Exp(const Tangent& xi) {
    const double phi = xi(0);
    const ExpCoefficients k = ExpCoefficientsOf(phi);
    const double b = phi * k.b;
    Element x;
    x << k.cos, -k.sin, internal::MulAdd(k.a, xi(1), -b * xi(2)),  //
        k.sin, k.cos, internal::MulAdd(b, xi(1), k.a * xi(2)),     //
        0.0, 0.0, 1.0;
    return x;
  }

  static Tangent Log(const Element& x) {
    const internal::SineCosine sc = SineCosineParts(x.topLeftCorner<2, 2>());
    const double phi = std::atan2(sc.sin, sc.cos);
    const double h = 0.5 * phi;
    const double t = phi * phi;
    double hc;  // h cot h
    if (std::abs(phi) < internal::kPolynomialDMaxTheta) {
      hc = internal::MulAdd(-t, internal::PolynomialD(t), 1.0);
    } else {
      // From the matrix's own sine and cosine, whose scale r it does not
      // depend on (like phi).
      const double r = std::sqrt(internal::MulAdd(sc.sin, sc.sin, sc.cos * sc.cos));
      hc = h * internal::CotHalfAngle(sc.sin, sc.cos, r);
    }
    return Tangent(phi, internal::MulAdd(hc, x(0, 2), h * x(1, 2)),
                   internal::MulAdd(-h, x(0, 2), hc * x(1, 2)));
  }

  [[gnu::flatten]] static Jacobian Jr(const Tangent& xi) {
    const double phi = xi(0);
    const ExpCoefficients k = ExpCoefficientsOf(phi);
    const double t = phi * phi;
    const double c =
        std::abs(phi) < internal::kTaylorThresholdC ? internal::TaylorC(t) : (1.0 - k.a) / t;
    const double b = phi * k.b;
    const double d2 = phi * c;
    const double e = k.b;
    // Products that meet in a sum are fused explicitly (see MulAdd), so that
    // Jr(xi) and Jl(-xi) agree bit for bit.
    Jacobian j;
    j << 1.0, 0.0, 0.0,                                   //
        internal::MulAdd(d2, xi(1), -e * xi(2)), k.a, b,  //
        internal::MulAdd(e, xi(1), d2 * xi(2)), -b, k.a;
    return j;
  }
  static Jacobian Jl(const Tangent& xi) { return Jr(-xi); }

  [[gnu::flatten]] static Jacobian JrInv(const Tangent& xi) {
    const double phi = xi(0);
    const double theta = std::abs(phi);
    const double t = phi * phi;
    const double h = 0.5 * phi;
    double hc;  // h cot h
    double d;   // D
    if (theta < internal::kPolynomialDMaxTheta) {
      d = internal::PolynomialD(t);
      hc = internal::MulAdd(-t, d, 1.0);
    } else {
      const internal::SineCosine sc = internal::SinCos(theta);
      const double cot_half = internal::CotHalfAngle(sc.sin, sc.cos, 1.0);
      hc = 0.5 * theta * cot_half;
      d = internal::ClosedFormD(t, 0.5 * theta, cot_half);
    }
    const double phi_d = phi * d;
    Jacobian j;
    j << 1.0, 0.0, 0.0,                                       //
        internal::MulAdd(phi_d, xi(1), 0.5 * xi(2)), hc, -h,  //
        internal::MulAdd(phi_d, xi(2), -0.5 * xi(1)), h, hc;
    return j;
  }
  static Jacobian JlInv(const Tangent& xi) { return JrInv(-xi); }

  // X Exp(xi) through Compose: the matrix product for a group element x (to
  // the bit, up to the sign of a zero entry), without the products by the
  // last rows' zeros.
  static Element Plus(const Element& x, const Tangent& xi) { return Compose(x, Exp(xi)); }
  static Tangent Minus(const Element& y, const Element& x) { return Log(Inverse(x) * y); }

  static Element Project(const Element& x) {
    return Make(Angle2(x.topLeftCorner<2, 2>()), x.topRightCorner<2, 1>());
  }

  // Angle uniform in [-pi, pi), translation standard normal.
  template <class Rng>
  static Element Random(Rng& rng) {
    std::normal_distribution<double> normal;
    const Eigen::Matrix2d c = SO2::Random(rng);
    Element x = Element::Identity();
    x.topLeftCorner<2, 2>() = c;
    x(0, 2) = normal(rng);
    x(1, 2) = normal(rng);
    return x;
  }

 private:
  // sin(phi), cos(phi), A and B (lie/coefficients.h) of theta = |phi|.
  struct ExpCoefficients {
    double sin;
    double cos;
    double a;
    double b;
  };
  static ExpCoefficients ExpCoefficientsOf(double phi) {
    const double theta = std::abs(phi);
    const internal::SineCosine sc = internal::SinCos(theta);
    const double sin_phi = std::copysign(sc.sin, phi);
    const double t = phi * phi;
    if (theta < internal::kTaylorThresholdA) {
      return {sin_phi, sc.cos, internal::TaylorA(t), internal::TaylorB(t)};
    }
    return {sin_phi, sc.cos, sc.sin / theta, internal::ClosedFormB(t, sc.sin, sc.cos)};
  }
};

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_SE2_H_
