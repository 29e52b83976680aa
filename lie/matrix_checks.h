// The project's one finiteness check and one covariance check. Every layer
// that validates a matrix uses these: the noise models (factors/), the EKF and
// its covariance step (filters/), covariance intersection, reconditioning and
// the message checks (consensus/).
//
// Contract. Each check has a reporting form, which returns the first problem
// found (for callers that count and go on: the message checks, the EKF's
// rejections), and a throwing form, which throws std::invalid_argument
// "<where>: <what> <detail>" (for constructors and setters):
//
//   AllFinite(x)                  true iff no entry of x is NaN or infinite
//                                 (an empty x is finite); the hot paths' test
//   CheckFinite(x)                kNonFinite naming the first such entry,
//                                 column by column, or ok
//   RequireFinite(x, where, what) throws unless AllFinite(x)
//   CheckCovariance(p, n, d)      the first of: the size, finiteness,
//                                 symmetry and definiteness d, or ok
//   RequireCovariance(p, n, where, what, d)  throws unless CheckCovariance is ok
//
// A problem's detail continues a sentence that names the matrix ("covariance
// is not symmetric: |P(5, 0) - P(0, 5)| = 1e-06 > ..."), so a consumer
// prefixes the field it checked.
//
// The rules of CheckCovariance, in the order checked:
//   size       n x n for n >= 0 (0 x 0 is the covariance of an empty state,
//              e.g. an EKF before its first block); with kAnyNonEmptySize,
//              any square matrix of at least 1 x 1.
//   finite     every entry.
//   symmetric  max_ij |P_ij - P_ji| <= kSymmetryTolerance * max_ij |P_ij|,
//              the scale floored at kSymmetryScaleFloor so that the bound of
//              a matrix of subnormal entries does not round to zero.
//   definite   positive definite: the Cholesky factorization (Eigen::LLT) of
//              the symmetric part (P + P^T) / 2 succeeds, i.e. every pivot is
//              > 0 (and not NaN: the factor is finite); no tolerance.
//              Positive semi-definite (for RMIs, whose covariance is zero
//              over an empty interval): the smallest eigenvalue of
//              (P + P^T) / 2 is >= -kSemidefiniteTolerance * max_ij |P_ij|.
//
// Why these rules. A tolerance relative to the largest entry does not
// depend on units or scale (it is the rule every consumer used before these
// checks, most with this floor). At 1e-9 it accepts what rounding leaves
// behind (two evaluation orders of a sum of products differ by a few ulps,
// 1e-16 relative) and rejects asymmetry that matters: the symmetric part
// differs from the matrix either triangle defines by at most half the
// tolerance per entry, so their eigenvalues differ by at most
// n * 1e-9 max |P| (Weyl), which cannot change the verdict on definiteness
// below a condition number of 1e9 / n. Definiteness is decided on the
// symmetric part because that is the quadratic form x^T P x and the matrix
// the consumers store or factor afterwards; a test of one triangle could
// accept a P whose stored (P + P^T) / 2 is singular.
//
// Why in lie/: it is the lowest layer, which every consumer depends on, and a
// tangent-space covariance at a group element is this layer's notion.
#ifndef DCLIPSE_LIE_MATRIX_CHECKS_H_
#define DCLIPSE_LIE_MATRIX_CHECKS_H_

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include <Eigen/Core>

namespace dclipse::lie {

inline constexpr double kSymmetryTolerance = 1e-9;
inline constexpr double kSymmetryScaleFloor = 1e-300;
inline constexpr double kSemidefiniteTolerance = 1e-12;

// The symmetry rule on its two measurements: asymmetry = max_ij |P_ij - P_ji|
// and scale = max_ij |P_ij|. For callers that measure them their own way (the
// covariance step measures only a matrix that is not exactly symmetric).
inline bool WithinSymmetryTolerance(double asymmetry, double scale) {
  return asymmetry <= kSymmetryTolerance * std::max(kSymmetryScaleFloor, scale);
}

enum class MatrixFault {
  kNone,
  kWrongSize,
  kNonFinite,
  kNotSymmetric,
  kNotPositiveDefinite,
  kNotPositiveSemidefinite,
};

// What a check found: ok(), or the fault with a human-readable detail.
struct MatrixProblem {
  MatrixFault fault = MatrixFault::kNone;
  std::string detail;
  bool ok() const { return fault == MatrixFault::kNone; }
};

enum class Definiteness { kPositiveDefinite, kPositiveSemidefinite };

// CheckCovariance's n for "any square size of at least 1 x 1".
inline constexpr Eigen::Index kAnyNonEmptySize = -1;

namespace internal {
// kNonFinite naming x's first non-finite entry, column by column (ok if
// there is none); out of line, off the hot paths.
MatrixProblem NonFinite(const Eigen::Ref<const Eigen::MatrixXd>& x);
[[noreturn]] void Throw(std::string_view where, std::string_view what,
                        const MatrixProblem& problem);
}  // namespace internal

// x * 0 is NaN exactly for an infinite or NaN x, and NaN survives the sum,
// which Eigen vectorizes (DenseBase::allFinite compares entry by entry, several
// times slower on the hot paths).
template <class Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& x) {
  return x.size() == 0 || !std::isnan((x.derived().array() * 0.0).sum());
}

template <class Derived>
MatrixProblem CheckFinite(const Eigen::DenseBase<Derived>& x) {
  if (AllFinite(x)) return {};
  return internal::NonFinite(Eigen::MatrixXd(x));
}

// `where` and `what` are anything a std::string_view is made of, converted
// only on the way to the throw (a const char* costs no strlen per call).
template <class Derived, class Where, class What>
void RequireFinite(const Eigen::DenseBase<Derived>& x, const Where& where, const What& what) {
  if (!AllFinite(x)) internal::Throw(where, what, internal::NonFinite(Eigen::MatrixXd(x)));
}

MatrixProblem CheckCovariance(const Eigen::Ref<const Eigen::MatrixXd>& p, Eigen::Index n,
                              Definiteness definiteness = Definiteness::kPositiveDefinite);

void RequireCovariance(const Eigen::Ref<const Eigen::MatrixXd>& p, Eigen::Index n,
                       std::string_view where, std::string_view what,
                       Definiteness definiteness = Definiteness::kPositiveDefinite);

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_MATRIX_CHECKS_H_
