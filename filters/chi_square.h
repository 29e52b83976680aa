// Chi-square distribution: CDF and quantile, for innovation gating and for
// the NEES consistency bounds of Monte Carlo tests.
#ifndef DCLIPSE_FILTERS_CHI_SQUARE_H_
#define DCLIPSE_FILTERS_CHI_SQUARE_H_

namespace dclipse::filters {

// P(X <= x) for X ~ chi^2(dof), dof > 0 (the regularized lower incomplete
// gamma function P(dof/2, x/2), by series or continued fraction).
double ChiSquareCdf(double x, double dof);

// The x with ChiSquareCdf(x, dof) = p, p in (0, 1); accurate to ~1e-12
// relative (bracketing, then Newton safeguarded by bisection).
double ChiSquareQuantile(double p, double dof);

// Two-sided bounds [lo, hi] on the average NEES of `trials` independent
// trials of an n-dimensional error: trials * NEES ~ chi^2(trials * n) / n, so
// NEES is within [q((1-c)/2), q((1+c)/2)] / (trials * n) with confidence c.
struct NeesBounds {
  double lower;
  double upper;
};
NeesBounds AverageNeesBounds(int trials, int dim, double confidence = 0.99);

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_CHI_SQUARE_H_
