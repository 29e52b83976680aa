// Scalar coefficients of the closed-form exponential maps and Jacobians of
// SO(2), SE(2), SO(3), SE(3) and SE_2(3), each accurate to a few ulp over
// theta in [0, pi].
//
// Every coefficient whose closed form cancels (or divides by zero) near
// theta = 0 has its own Taylor branch below its own threshold. A threshold is
// chosen where the closed form's rounding error, eps * K / theta^p, is below
// ~1e-14 relative, and the Taylor polynomial below it is long enough that its
// truncation error at the threshold is below 1e-16 relative. The tests compare
// each branch with the closed form just above its threshold and both with a
// 64-bit-mantissa power-series reference.
//
// Notation (theta = |phi|, h = theta / 2):
//   A = sin(theta) / theta
//   B = (1 - cos(theta)) / theta^2
//   C = (theta - sin(theta)) / theta^3
//   D = (1 - h cot(h)) / theta^2                 (inverse Jacobian of SO(3))
//   E = (theta^2 + 2 cos(theta) - 2) / (2 theta^4)   (Barfoot's Q matrix)
//   F = (2 theta - 3 sin(theta) + theta cos(theta)) / (2 theta^5)   (Q matrix)
#ifndef DCLIPSE_LIE_COEFFICIENTS_H_
#define DCLIPSE_LIE_COEFFICIENTS_H_

#include <cmath>

namespace dclipse::lie::internal {

// Below these angles the Taylor branch is used. A and B are computed without
// cancellation above their thresholds (B through sin^2 / (1 + cos)); they only
// need a branch where the division by theta would lose accuracy or be 0/0.
inline constexpr double kTaylorThresholdA = 1e-3;
inline constexpr double kTaylorThresholdB = 1e-3;
// C = (1 - A) / theta^2 loses ~6 eps / theta^2 relative.
inline constexpr double kTaylorThresholdC = 0.5;
// D = (1 - h cot h) / theta^2 loses ~12 eps / theta^2 relative.
inline constexpr double kTaylorThresholdD = 0.5;
// E = (1/2 - B) / theta^2 loses ~12 eps / theta^2 relative.
inline constexpr double kTaylorThresholdE = 0.5;
// F = (3 C - B) / (2 theta^2) loses ~30 eps / theta^2 relative, plus the
// rounding of C amplified by 1/(theta^2 / 60): it needs a larger threshold.
inline constexpr double kTaylorThresholdF = 1.0;

// Evaluates sum_k c[k] x^k by Horner's rule.
template <int N>
constexpr double Horner(const double (&c)[N], double x) {
  double result = c[N - 1];
  for (int k = N - 2; k >= 0; --k) result = result * x + c[k];
  return result;
}

// Series in t = theta^2. Truncation errors at the thresholds above are below
// 1e-17 relative.
inline double TaylorA(double t) {
  // sum (-1)^m t^m / (2m+1)!
  constexpr double c[] = {1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0};
  return Horner(c, t);
}
inline double TaylorB(double t) {
  // sum (-1)^m t^m / (2m+2)!
  constexpr double c[] = {1.0 / 2.0, -1.0 / 24.0, 1.0 / 720.0, -1.0 / 40320.0};
  return Horner(c, t);
}
inline double TaylorC(double t) {
  // sum (-1)^m t^m / (2m+3)!
  constexpr double c[] = {
      1.0 / 6.0,        -1.0 / 120.0,        1.0 / 5040.0,          -1.0 / 362880.0,
      1.0 / 39916800.0, -1.0 / 6227020800.0, 1.0 / 1307674368000.0, -1.0 / 355687428096000.0};
  return Horner(c, t);
}
inline double TaylorD(double t) {
  // sum_{n>=1} |B_2n| t^(n-1) / (2n)!, B_2n the Bernoulli numbers.
  constexpr double c[] = {1.0 / 12.0,
                          1.0 / 720.0,
                          1.0 / 30240.0,
                          1.0 / 1209600.0,
                          1.0 / 47900160.0,
                          691.0 / (2730.0 * 479001600.0),
                          7.0 / (6.0 * 87178291200.0),
                          3617.0 / (510.0 * 20922789888000.0)};
  return Horner(c, t);
}
inline double TaylorE(double t) {
  // sum (-1)^m t^m / (2m+4)!
  constexpr double c[] = {
      1.0 / 24.0,        -1.0 / 720.0,         1.0 / 40320.0,          -1.0 / 3628800.0,
      1.0 / 479001600.0, -1.0 / 87178291200.0, 1.0 / 20922789888000.0, -1.0 / 6402373705728000.0};
  return Horner(c, t);
}
inline double TaylorF(double t) {
  // sum_{k>=2} (-1)^k (k-1) t^(k-2) / (2k+1)!
  constexpr double c[] = {1.0 / 120.0,
                          -2.0 / 5040.0,
                          3.0 / 362880.0,
                          -4.0 / 39916800.0,
                          5.0 / 6227020800.0,
                          -6.0 / 1307674368000.0,
                          7.0 / 355687428096000.0,
                          -8.0 / 121645100408832000.0,
                          9.0 / 51090942171709440000.0};
  return Horner(c, t);
}

// The coefficients at one angle. Construct with the rotation angle; only
// the coefficients that a caller reads are computed (each accessor is cheap
// and the compiler drops what is unused after inlining).
class RotationCoefficients {
 public:
  explicit RotationCoefficients(double theta_squared)
      : theta_sq_(theta_squared), theta_(std::sqrt(theta_squared)) {
    if (theta_ >= kTaylorThresholdA) {
      sin_ = std::sin(theta_);
      cos_ = std::cos(theta_);
    } else {
      // Only read by the closed forms, which are not used this close to 0.
      sin_ = theta_ * TaylorA(theta_sq_);
      cos_ = 1.0 - theta_sq_ * TaylorB(theta_sq_);
    }
  }

  double theta() const { return theta_; }
  double theta_squared() const { return theta_sq_; }
  double sin() const { return sin_; }
  double cos() const { return cos_; }

  double A() const { return theta_ < kTaylorThresholdA ? TaylorA(theta_sq_) : sin_ / theta_; }

  double B() const {
    if (theta_ < kTaylorThresholdB) return TaylorB(theta_sq_);
    // 1 - cos = sin^2 / (1 + cos) avoids the cancellation for cos > 0.
    const double one_minus_cos = cos_ > 0.0 ? sin_ * sin_ / (1.0 + cos_) : 1.0 - cos_;
    return one_minus_cos / theta_sq_;
  }

  double C() const {
    return theta_ < kTaylorThresholdC ? TaylorC(theta_sq_) : (1.0 - A()) / theta_sq_;
  }

  // (1 - h cot h) / theta^2; h cot h is also what SE(2)'s V^-1 needs.
  double D() const {
    if (theta_ < kTaylorThresholdD) return TaylorD(theta_sq_);
    return (1.0 - HalfCotHalf()) / theta_sq_;
  }

  // h cot(h) with h = theta / 2, accurate over [0, pi].
  double HalfCotHalf() const {
    if (theta_ < kTaylorThresholdD) return 1.0 - theta_sq_ * TaylorD(theta_sq_);
    // cot(h) = (1 + cos) / sin = sin / (1 - cos): the first for theta < pi/2,
    // the second near pi, so that no factor cancels.
    const double cot_half = cos_ > 0.0 ? (1.0 + cos_) / sin_ : sin_ / (1.0 - cos_);
    return 0.5 * theta_ * cot_half;
  }

  double E() const {
    return theta_ < kTaylorThresholdE ? TaylorE(theta_sq_) : (0.5 - B()) / theta_sq_;
  }

  double F() const {
    return theta_ < kTaylorThresholdF ? TaylorF(theta_sq_) : (3.0 * C() - B()) / (2.0 * theta_sq_);
  }

 private:
  double theta_sq_;
  double theta_;
  double sin_;
  double cos_;
};

}  // namespace dclipse::lie::internal

#endif  // DCLIPSE_LIE_COEFFICIENTS_H_
