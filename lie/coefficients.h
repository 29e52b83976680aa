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
// 64-bit-mantissa power-series reference. SE(2), which needs D without the
// other coefficients, has it from one polynomial up to 2 rad (PolynomialD).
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
#include <limits>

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

// x * y + z, as one fused multiply-add where the hardware has one. Every
// product that feeds a sum in this library's Jacobians is written with it:
// GCC (-ffp-contract=fast) would otherwise fuse such pairs itself, and
// which ones depends on the inlining and vectorization around them, so that
// e.g. Jr(xi) and Jl(-xi), or one Jacobian in two translation units, could
// differ in the last bit.
inline double MulAdd(double x, double y, double z) {
#ifdef FP_FAST_FMA
  return std::fma(x, y, z);
#else
  return x * y + z;
#endif
}

// Evaluates sum_k c[k] x^k by Horner's rule.
template <int N>
double Horner(const double (&c)[N], double x) {
  double result = c[N - 1];
  for (int k = N - 2; k >= 0; --k) result = MulAdd(result, x, c[k]);
  return result;
}

// The same sum by Estrin's scheme, c_lo(x) + x^h c_hi(x) recursively with h
// the largest power of two below N: a dependency chain of about log2(N)
// multiply-adds instead of N - 1. powers[l] = x^(2^l).
template <int Lo, int N, int M>
double EstrinRange(const double (&c)[M], const double (&powers)[4]) {
  if constexpr (N == 1) {
    return c[Lo];
  } else {
    constexpr int kLevel = N > 8 ? 3 : (N > 4 ? 2 : (N > 2 ? 1 : 0));
    constexpr int kHalf = 1 << kLevel;
    return MulAdd(EstrinRange<Lo + kHalf, N - kHalf>(c, powers), powers[kLevel],
                  EstrinRange<Lo, kHalf>(c, powers));
  }
}
template <int N>
double Estrin(const double (&c)[N], double x) {
  static_assert(N <= 16, "powers up to x^8");
  const double x2 = x * x;
  const double x4 = x2 * x2;
  const double powers[4] = {x, x2, x4, x4 * x4};
  return EstrinRange<0, N>(c, powers);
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

// D for theta in [0, kPolynomialDMaxTheta] as one polynomial in t = theta^2,
// for SE(2), whose JrInv and Log need only D and h cot h = 1 - t D: the
// Chebyshev interpolant of degree 11 on [0, 4] in monomials (truncation error
// below 2e-19 relative), within 2 eps, where the closed form loses up to
// 48 eps just above kTaylorThresholdD. Above the bound (where 1 - t D falls
// towards 0 at pi and loses its relative accuracy) SE(2) takes h cot h from
// the sine and cosine. The constants are fitted by mpmath at 60 digits; the
// tests check them against the series of TaylorD summed to convergence.
inline constexpr double kPolynomialDMaxTheta = 2.0;
inline double PolynomialD(double t) {
  constexpr double c[] = {0.08333333333333333,    0.0013888888888888898,  3.306878306877167e-05,
                          8.267195767725644e-07,  2.087675686077649e-08,  5.284191933108865e-10,
                          1.3382376403982716e-11, 3.3906169104055056e-13, 8.549754697549543e-15,
                          2.2667956755191173e-16, 4.0653314445559346e-18, 2.626450842614799e-19};
  return Estrin(c, t);
}

// sin and cos of theta in [0, pi] (others defer to std::sin and std::cos),
// within about 1.5 ulp: theta = k pi/2 + r with |r| <= pi/4, pi/2 split in
// 33 + 33 + 53 bits (Cody-Waite) so that r keeps its relative accuracy down
// to the double nearest pi, then Chebyshev fits of sin(r) / r - 1 and
// (cos(r) - 1 + r^2/2) / r^4 in r^2 whose truncation errors are below 1e-19.
// About twice as fast as glibc's sincos, which has to cover every double.
struct SineCosine {
  double sin;
  double cos;
};

inline SineCosine SinCos(double theta) {
  if (!(theta >= 0.0 && theta <= M_PI)) return {std::sin(theta), std::cos(theta)};
  constexpr double kTwoOverPi = 0.6366197723675814;
  constexpr double kHalfPi1 = 1.5707963267341256;       // 33 bits: k kHalfPi1 is exact
  constexpr double kHalfPi2 = 6.077100506303966e-11;    // the next 33 bits
  constexpr double kHalfPi3 = 2.0222662487959506e-21;   // the rest
  const double k = std::nearbyint(theta * kTwoOverPi);  // 0, 1 or 2
  const double r = MulAdd(-k, kHalfPi3, MulAdd(-k, kHalfPi2, MulAdd(-k, kHalfPi1, theta)));
  const double z = r * r;
  constexpr double kSin[] = {-0.16666666666666666,    0.008333333333333331,
                             -0.00019841269841265065, 2.7557319219339167e-06,
                             -2.5052106232447577e-08, 1.6058531618986147e-10,
                             -7.586697117706918e-13};
  const double sin_r = MulAdd(r * z, Estrin(kSin, z), r);
  constexpr double kCos[] = {0.041666666666666664,   -0.0013888888888887397,
                             2.4801587298765688e-05, -2.755731727172979e-07,
                             2.0876146268403198e-09, -1.1382632425521718e-11};
  // 1 - z/2 with its rounding error carried into the small terms (z/2 is
  // exact, fused or not).
  const double half_z = 0.5 * z;
  const double w = 1.0 - half_z;
  const double cos_r = w + MulAdd(z * z, Estrin(kCos, z), (1.0 - w) - half_z);
  // Table lookups rather than branches: k is unpredictable for random
  // angles. The signs multiply exactly.
  const int quadrant = static_cast<int>(k);
  const double sin_cos_r[2] = {sin_r, cos_r};
  static constexpr double kSinSign[] = {1.0, 1.0, -1.0};
  static constexpr double kCosSign[] = {1.0, -1.0, -1.0};
  return {kSinSign[quadrant] * sin_cos_r[quadrant & 1],
          kCosSign[quadrant] * sin_cos_r[1 - (quadrant & 1)]};
}

// atan(u) for |u| <= tan(pi/8): u + u z P(z) with z = u^2 and P a Chebyshev
// fit whose truncation error is below 6e-18 relative.
inline double AtanKernel(double u) {
  constexpr double c[] = {-0.3333333333333333,  0.1999999999999552,   -0.14285714284666542,
                          0.11111111015256361,  -0.09090904578123903, 0.07692183190826087,
                          -0.06664511447381948, 0.0585814891280221,   -0.0508544973794026,
                          0.03923165829558719,  -0.01917688711906226};
  const double z = u * u;
  return MulAdd(u * z, Estrin(c, z), u);
}

// std::atan2 within about 2 ulp, and about twice as fast as glibc's. With
// n <= m the smaller and larger of |x|, |y|, atan(n / m) is reduced to
// AtanKernel's range by atan(t) = pi/4 + atan((t - 1) / (t + 1)) for
// t > tan(pi/8), and the octant adds a multiple of pi/4 (in two parts).
// Zeros, infinities and NaNs defer to std::atan2.
inline double Atan2(double y, double x) {
  const double ax = std::abs(x);
  const double ay = std::abs(y);
  if (!(ax + ay > 0.0 && ax + ay <= std::numeric_limits<double>::max())) {
    return std::atan2(y, x);
  }
  // No branches below: for random angles every condition is unpredictable.
  const double n = std::min(ax, ay);
  const double m = std::max(ax, ay);
  constexpr double kTanPiOver8 = 0.41421356237309503;
  const int upper = n > kTanPiOver8 * m;
  // (n - m) / (n + m) or n / m, through the exact products with 1 or 0.
  const double select = upper;
  const double atan_u = AtanKernel((n - select * m) / (m + select * n));
  // |angle| = octant pi/4 + sign atan_u.
  const int steep = ay > ax;
  const int left = x < 0.0;
  const int octant_in_half = upper + steep * (2 - 2 * upper);
  const int octant = octant_in_half + left * (4 - 2 * octant_in_half);
  static constexpr double kSign[] = {1.0, -1.0};
  static constexpr double kQuarterPiHi[] = {0.0, 0.7853981633974483, 1.5707963267948966,
                                            2.356194490192345, 3.141592653589793};
  static constexpr double kQuarterPiLo[] = {0.0, 3.061616997868383e-17, 6.123233995736766e-17,
                                            9.184850993605148e-17, 1.2246467991473532e-16};
  return std::copysign(kQuarterPiHi[octant] + (kSign[steep ^ left] * atan_u + kQuarterPiLo[octant]),
                       y);
}

// The closed forms that cancel nowhere in (0, pi], from the angle's sine and
// cosine. B = (1 - cos) / theta^2, with 1 - cos = sin^2 / (1 + cos) for
// cos > 0 (the operands are selected before one division).
inline double ClosedFormB(double theta_squared, double sin_theta, double cos_theta) {
  const double sin_sq = sin_theta * sin_theta;
  const double one_minus_cos = 1.0 - cos_theta;
  const double one_plus_cos = 1.0 + cos_theta;
  return (cos_theta > 0.0 ? sin_sq : one_minus_cos) /
         (cos_theta > 0.0 ? one_plus_cos * theta_squared : theta_squared);
}
// cot(phi / 2) for the point (x, y) = r (cos phi, sin phi), phi in [-pi, pi]
// but 0: (r + x) / y = y / (r - x), the first for |phi| < pi/2, the second
// near pi, so that no factor cancels.
inline double CotHalfAngle(double y, double x, double r) {
  const double r_plus_x = r + x;
  const double r_minus_x = r - x;
  return (x > 0.0 ? r_plus_x : y) / (x > 0.0 ? y : r_minus_x);
}
// D = (1 - h cot h) / theta^2 with h = theta / 2.
inline double ClosedFormD(double theta_squared, double half_theta, double cot_half) {
  return MulAdd(-half_theta, cot_half, 1.0) / theta_squared;
}

// The coefficients at one angle, all evaluated in the constructor in a single
// chain of branches (the thresholds are nested: A = B <= C = D = E <= F).
// After inlining the compiler drops the ones a caller does not read.
class RotationCoefficients {
 public:
  explicit RotationCoefficients(double theta_squared)
      : theta_sq_(theta_squared), theta_(std::sqrt(theta_squared)) {
    if (theta_ >= kTaylorThresholdA) {
      const SineCosine sc = SinCos(theta_);
      sin_ = sc.sin;
      cos_ = sc.cos;
    } else {
      // Only read by the closed forms, which are not used this close to 0.
      sin_ = theta_ * TaylorA(theta_sq_);
      cos_ = MulAdd(-theta_sq_, TaylorB(theta_sq_), 1.0);
    }
    Evaluate();
  }

  // From an angle in [0, pi] whose sine and cosine are already known (as in
  // SO3::Log), to save their evaluation.
  RotationCoefficients(double theta, double sin_theta, double cos_theta)
      : theta_sq_(theta * theta), theta_(theta), sin_(sin_theta), cos_(cos_theta) {
    Evaluate();
  }

  double theta() const { return theta_; }
  double theta_squared() const { return theta_sq_; }
  double sin() const { return sin_; }
  double cos() const { return cos_; }

  double A() const { return a_; }
  double B() const { return b_; }
  double C() const { return c_; }
  // (1 - h cot h) / theta^2.
  double D() const { return d_; }
  // h cot(h) with h = theta / 2, accurate over [0, pi].
  double HalfCotHalf() const { return half_cot_half_; }
  double E() const { return e_; }
  double F() const { return f_; }

 private:
  static_assert(kTaylorThresholdA == kTaylorThresholdB && kTaylorThresholdB <= kTaylorThresholdC &&
                    kTaylorThresholdC == kTaylorThresholdD &&
                    kTaylorThresholdD == kTaylorThresholdE &&
                    kTaylorThresholdE <= kTaylorThresholdF,
                "Evaluate() nests the Taylor branches in this order");

  void Evaluate() {
    const double t = theta_sq_;
    if (theta_ < kTaylorThresholdA) {
      a_ = TaylorA(t);
      b_ = TaylorB(t);
    } else {
      a_ = sin_ / theta_;
      b_ = ClosedFormB(t, sin_, cos_);
    }
    if (theta_ < kTaylorThresholdC) {
      c_ = TaylorC(t);
      d_ = TaylorD(t);
      half_cot_half_ = MulAdd(-t, d_, 1.0);
      e_ = TaylorE(t);
      f_ = TaylorF(t);
      return;
    }
    c_ = (1.0 - a_) / t;
    const double cot_half = CotHalfAngle(sin_, cos_, 1.0);
    const double half_theta = 0.5 * theta_;
    half_cot_half_ = half_theta * cot_half;
    d_ = ClosedFormD(t, half_theta, cot_half);
    e_ = (0.5 - b_) / t;
    f_ = theta_ < kTaylorThresholdF ? TaylorF(t) : MulAdd(3.0, c_, -b_) / (2.0 * t);
  }

  double theta_sq_;
  double theta_;
  double sin_;
  double cos_;
  double a_, b_, c_, d_, e_, f_;
  double half_cot_half_;
};

}  // namespace dclipse::lie::internal

#endif  // DCLIPSE_LIE_COEFFICIENTS_H_
