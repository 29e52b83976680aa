#include "filters/chi_square.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace dclipse::filters {

namespace {

// Regularized lower incomplete gamma P(a, x).
double LowerGammaRegularized(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // Series: P = x^a e^-x / Gamma(a+1) * sum x^n / ((a+1)..(a+n)).
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-17) break;
    }
    return sum * std::exp(log_prefactor);
  }
  // Continued fraction for Q = 1 - P (modified Lentz).
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int n = 1; n < 10000; ++n) {
    const double an = -n * (n - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-17) break;
  }
  return 1.0 - std::exp(log_prefactor) * h;
}

}  // namespace

double ChiSquareCdf(double x, double dof) {
  if (!(dof > 0.0)) throw std::invalid_argument("ChiSquareCdf: dof must be > 0");
  return LowerGammaRegularized(0.5 * dof, 0.5 * x);
}

double ChiSquareQuantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("ChiSquareQuantile: p must be in (0, 1), got " + std::to_string(p));
  }
  if (!(dof > 0.0)) throw std::invalid_argument("ChiSquareQuantile: dof must be > 0");
  // Bracket, then Newton steps safeguarded by bisection.
  double lo = 0.0, hi = std::max(1.0, dof);
  while (ChiSquareCdf(hi, dof) < p) hi *= 2.0;
  double x = 0.5 * (lo + hi);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double f = ChiSquareCdf(x, dof) - p;
    if (f > 0.0) {
      hi = x;
    } else {
      lo = x;
    }
    // Newton step with the density, kept inside the bracket.
    const double k = 0.5 * dof;
    const double log_density =
        (k - 1.0) * std::log(x) - 0.5 * x - k * std::log(2.0) - std::lgamma(k);
    double next = x - f / std::exp(log_density);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - x) <= 1e-14 * x) return next;
    x = next;
  }
  return x;
}

NeesBounds AverageNeesBounds(int trials, int dim, double confidence) {
  const double dof = static_cast<double>(trials) * dim;
  const double tail = 0.5 * (1.0 - confidence);
  return {ChiSquareQuantile(tail, dof) / dof, ChiSquareQuantile(1.0 - tail, dof) / dof};
}

}  // namespace dclipse::filters
