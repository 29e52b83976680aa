// Each Taylor branch of lie/coefficients.h against the closed form just above
// its threshold, and both against long-double references.
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lie/coefficients.h"

namespace dclipse::lie::internal {
namespace {

struct Coefficient {
  const char* name;
  double threshold;
  std::function<double(double)> taylor;                      // of theta^2
  std::function<double(const RotationCoefficients&)> value;  // branch chosen by the class
  std::function<long double(long double)> reference;         // of theta, long double
};

// Long double closed forms are accurate where the double ones are used and
// above; below 0.05 they would cancel too, so they are only evaluated at and
// above the thresholds here.
std::vector<Coefficient> AllCoefficients() {
  return {
      {"A", kTaylorThresholdA, TaylorA, [](const RotationCoefficients& k) { return k.A(); },
       [](long double t) { return std::sin(t) / t; }},
      {"B", kTaylorThresholdB, TaylorB, [](const RotationCoefficients& k) { return k.B(); },
       [](long double t) { return 2.0L * std::pow(std::sin(t / 2.0L), 2) / (t * t); }},
      {"C", kTaylorThresholdC, TaylorC, [](const RotationCoefficients& k) { return k.C(); },
       [](long double t) { return (t - std::sin(t)) / (t * t * t); }},
      {"D", kTaylorThresholdD, TaylorD, [](const RotationCoefficients& k) { return k.D(); },
       [](long double t) {
         const long double h = t / 2.0L;
         return (1.0L - h * std::cos(h) / std::sin(h)) / (t * t);
       }},
      {"E", kTaylorThresholdE, TaylorE, [](const RotationCoefficients& k) { return k.E(); },
       [](long double t) { return (t * t + 2.0L * std::cos(t) - 2.0L) / (2.0L * std::pow(t, 4)); }},
      {"F", kTaylorThresholdF, TaylorF, [](const RotationCoefficients& k) { return k.F(); },
       [](long double t) {
         return (2.0L * t - 3.0L * std::sin(t) + t * std::cos(t)) / (2.0L * std::pow(t, 5));
       }},
  };
}

TEST(CoefficientsTest, TaylorBranchMatchesClosedFormJustAboveThreshold) {
  for (const Coefficient& c : AllCoefficients()) {
    const double theta = c.threshold * (1.0 + 1e-9);
    const RotationCoefficients k(theta * theta);
    const double closed_form = c.value(k);  // above the threshold: the closed form
    const double taylor = c.taylor(theta * theta);
    EXPECT_NEAR(taylor, closed_form, 2e-14 * std::abs(closed_form)) << c.name;
  }
}

TEST(CoefficientsTest, BothBranchesMatchLongDoubleReferenceAtThreshold) {
  for (const Coefficient& c : AllCoefficients()) {
    // Long double has 11 more bits; at these angles its own cancellation
    // leaves it at <= 1e-15 relative for F, better for the others.
    for (double factor : {1.0 - 1e-9, 1.0 + 1e-9}) {
      const double theta = c.threshold * factor;
      const double reference = static_cast<double>(c.reference(theta));
      const RotationCoefficients k(theta * theta);
      EXPECT_NEAR(c.value(k), reference, 2e-14 * std::abs(reference))
          << c.name << " at theta = " << theta;
    }
  }
}

TEST(CoefficientsTest, ClosedFormsAccurateOverTheRange) {
  for (const Coefficient& c : AllCoefficients()) {
    for (double theta = c.threshold; theta <= M_PI; theta += 0.01) {
      const double reference = static_cast<double>(c.reference(theta));
      const RotationCoefficients k(theta * theta);
      EXPECT_NEAR(c.value(k), reference, 2e-14 * std::abs(reference))
          << c.name << " at theta = " << theta;
    }
  }
}

// The Bernoulli number B_m from the recurrence sum_k C(m+1, k) B_k = 0.
long double Bernoulli(int m) {
  std::vector<long double> b(static_cast<size_t>(m) + 1, 0.0L);
  b[0] = 1.0L;
  for (int n = 1; n <= m; ++n) {
    long double sum = 0.0L, binomial = 1.0L;  // C(n+1, k)
    for (int k = 0; k < n; ++k) {
      sum += binomial * b[static_cast<size_t>(k)];
      binomial = binomial * (n + 1 - k) / (k + 1);
    }
    b[static_cast<size_t>(n)] = -sum / (n + 1);
  }
  return b[static_cast<size_t>(m)];
}

long double Factorial(int n) { return n <= 1 ? 1.0L : n * Factorial(n - 1); }

// The m-th coefficient (in theta^2) of each series, from its general term.
long double SeriesTerm(const std::string& name, int m) {
  const long double sign = m % 2 == 0 ? 1.0L : -1.0L;
  if (name == "A") return sign / Factorial(2 * m + 1);
  if (name == "B") return sign / Factorial(2 * m + 2);
  if (name == "C") return sign / Factorial(2 * m + 3);
  if (name == "D") return std::abs(Bernoulli(2 * m + 2)) / Factorial(2 * m + 2);
  if (name == "E") return sign / Factorial(2 * m + 4);
  if (name == "F") return sign * (m + 1) / Factorial(2 * m + 5);
  ADD_FAILURE() << "no series for " << name;
  return 0.0L;
}

TEST(CoefficientsTest, TaylorBranchesMatchTheirSeriesSummedToConvergence) {
  // Checks the hand-written Horner constants and their truncation: the
  // reference sums 20 terms of each series' general term in long double.
  for (const Coefficient& c : AllCoefficients()) {
    for (double theta :
         {1e-10, 1e-6, 1e-4, 0.1 * c.threshold, 0.5 * c.threshold, 0.999 * c.threshold}) {
      const long double t = static_cast<long double>(theta) * theta;
      long double reference = 0.0L, power = 1.0L;
      for (int m = 0; m < 20; ++m, power *= t) reference += SeriesTerm(c.name, m) * power;
      const RotationCoefficients k(theta * theta);
      EXPECT_NEAR(c.value(k), static_cast<double>(reference),
                  4e-16 * std::abs(static_cast<double>(reference)))
          << c.name << " at theta = " << theta;
    }
  }
}

TEST(CoefficientsTest, PolynomialDMatchesTheSeriesOfDUpToItsBound) {
  // The series of D converges like (theta / 2 pi)^(2m): summed to 30 terms in
  // long double it is exact to rounding up to theta = 2.
  constexpr int kTerms = 30;
  long double terms[kTerms];
  for (int m = 0; m < kTerms; ++m) terms[m] = SeriesTerm("D", m);
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  for (int i = 0; i <= 2000; ++i) {
    const double theta = kPolynomialDMaxTheta * i / 2000.0;
    const double t = theta * theta;
    long double reference = 0.0L, power = 1.0L;
    for (int m = 0; m < kTerms; ++m, power *= t) reference += terms[m] * power;
    const double expected = static_cast<double>(reference);
    EXPECT_NEAR(PolynomialD(t), expected, 2.0 * kEps * expected) << "theta = " << theta;
  }
}

TEST(CoefficientsTest, HalfCotHalfMatchesReference) {
  for (double theta : {1e-8, 0.3, 0.49, 0.51, 1.0, 2.0, 3.0, M_PI - 1e-6, M_PI}) {
    const long double h = theta / 2.0L;
    const double reference = static_cast<double>(h * std::cos(h) / std::sin(h));
    const RotationCoefficients k(theta * theta);
    EXPECT_NEAR(k.HalfCotHalf(), reference, 1e-15 + 1e-15 * std::abs(reference))
        << "theta = " << theta;
  }
}

}  // namespace
}  // namespace dclipse::lie::internal
