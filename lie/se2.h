// SE(2): planar poses as 3x3 matrices [[C, r], [0, 1]]. Tangent: [phi, x, y].
//
// With A = sin/theta, B' = (1 - cos)/theta, theta = |phi|:
//   Exp(xi) = [[C(phi), V(phi) rho], [0, 1]],  V = [[A, -B'], [B', A]]
//   V^-1    = [[h cot h, h], [-h, h cot h]],   h = phi / 2
//   Jr(xi)  = [[1, 0], [q, V(-phi)]],  q = [ D2 x - E y, E x + D2 y ]
//   JrInv   = [[1, 0], [-V(-phi)^-1 q, V(-phi)^-1]]
// where D2 = (theta - sin)/theta^2 = phi C and E = (1 - cos)/theta^2 = B
// (lie/coefficients.h), and Jl(xi) = Jr(-xi).
#ifndef DCLIPSE_LIE_SE2_H_
#define DCLIPSE_LIE_SE2_H_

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

  static Element Compose(const Element& a, const Element& b) { return a * b; }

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
    Jacobian ad = Jacobian::Zero();
    ad(0, 0) = 1.0;
    ad(1, 0) = x(1, 2);
    ad(2, 0) = -x(0, 2);
    ad.bottomRightCorner<2, 2>() = x.topLeftCorner<2, 2>();
    return ad;
  }

  static Element Exp(const Tangent& xi) {
    const double phi = xi(0);
    const internal::RotationCoefficients k(phi * phi);
    const double a = k.A();
    const double b = phi * k.B();
    Element x = Element::Identity();
    // cos and sin come from the coefficients object, so a Taylor branch is
    // consistent with the closed forms.
    const double c = 1.0 - phi * b;
    const double s = phi * a;
    x(0, 0) = c;
    x(0, 1) = -s;
    x(1, 0) = s;
    x(1, 1) = c;
    x(0, 2) = a * xi(1) - b * xi(2);
    x(1, 2) = b * xi(1) + a * xi(2);
    return x;
  }

  static Tangent Log(const Element& x) {
    const double phi = Angle2(x.topLeftCorner<2, 2>());
    const internal::RotationCoefficients k(phi * phi);
    const double hc = k.HalfCotHalf();
    const double h = 0.5 * phi;
    return Tangent(phi, hc * x(0, 2) + h * x(1, 2), -h * x(0, 2) + hc * x(1, 2));
  }

  static Jacobian Jr(const Tangent& xi) {
    const double phi = xi(0);
    const internal::RotationCoefficients k(phi * phi);
    const double a = k.A();
    const double b = phi * k.B();
    const double d2 = phi * k.C();
    const double e = k.B();
    // Products that meet in a sum are fused explicitly (see MulAdd), so that
    // Jr(xi) and Jl(-xi) agree bit for bit.
    Jacobian j;
    j << 1.0, 0.0, 0.0,                                 //
        internal::MulAdd(d2, xi(1), -e * xi(2)), a, b,  //
        internal::MulAdd(e, xi(1), d2 * xi(2)), -b, a;
    return j;
  }
  static Jacobian Jl(const Tangent& xi) { return Jr(-xi); }

  static Jacobian JrInv(const Tangent& xi) {
    const double phi = xi(0);
    const internal::RotationCoefficients k(phi * phi);
    const double d2 = phi * k.C();
    const double e = k.B();
    const double hc = k.HalfCotHalf();
    const double h = 0.5 * phi;
    // V^-1 = [[hc, -h], [h, hc]]; products that meet in a sum are fused
    // explicitly (see MulAdd).
    const double q0 = internal::MulAdd(d2, xi(1), -e * xi(2));
    const double q1 = internal::MulAdd(e, xi(1), d2 * xi(2));
    Jacobian j;
    j << 1.0, 0.0, 0.0,                             //
        internal::MulAdd(-hc, q0, h * q1), hc, -h,  //
        internal::MulAdd(-h, q0, -hc * q1), h, hc;
    return j;
  }
  static Jacobian JlInv(const Tangent& xi) { return JrInv(-xi); }

  static Element Plus(const Element& x, const Tangent& xi) { return x * Exp(xi); }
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
};

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_SE2_H_
