#include "lie/matrix_checks.h"

#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace dclipse::lie {

namespace {

using Eigen::Index;

// The largest matrix, and the least scale max |P|, whose semi-definiteness a
// successful Cholesky factorization decides (DefinitenessProblem).
constexpr Index kCholeskyShortcutMaxDim = 8;
constexpr double kCholeskyShortcutMinScale = 1e-200;

MatrixProblem SizeProblem(const Eigen::Ref<const Eigen::MatrixXd>& p, Index n) {
  const bool any_size = n < 0;
  if (any_size ? p.rows() > 0 && p.rows() == p.cols() : p.rows() == n && p.cols() == n) return {};
  std::ostringstream detail;
  if (any_size) {
    detail << "must be square and non-empty";
  } else {
    detail << "must be " << n << "x" << n;
  }
  detail << ", got " << p.rows() << "x" << p.cols();
  return {MatrixFault::kWrongSize, detail.str()};
}

MatrixProblem SymmetryProblem(const Eigen::Ref<const Eigen::MatrixXd>& p, double scale) {
  if (WithinSymmetryTolerance((p - p.transpose()).cwiseAbs().maxCoeff(), scale)) return {};
  Index row = 0, col = 0;
  const double asymmetry = (p - p.transpose()).cwiseAbs().maxCoeff(&row, &col);
  std::ostringstream detail;
  detail << "is not symmetric: |P(" << row << ", " << col << ") - P(" << col << ", " << row
         << ")| = " << asymmetry << " > " << kSymmetryTolerance
         << " max |P| = " << kSymmetryTolerance * std::max(kSymmetryScaleFloor, scale);
  return {MatrixFault::kNotSymmetric, detail.str()};
}

double SmallestEigenvalue(const Eigen::Ref<const Eigen::MatrixXd>& p) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(0.5 * (p + p.transpose()),
                                                              Eigen::EigenvaluesOnly);
  return solver.eigenvalues().minCoeff();
}

// Whether the Cholesky factorization of (P + P^T) / 2 succeeds: every pivot
// > 0, which a NaN pivot (an overflow in the factor) is not, though Eigen's
// LLT passes it.
bool CholeskySucceeds(const Eigen::Ref<const Eigen::MatrixXd>& p) {
  Eigen::LLT<Eigen::MatrixXd> llt(p.rows());
  return llt.compute(0.5 * (p + p.transpose())).info() == Eigen::Success &&
         llt.matrixLLT().allFinite();
}

// Definiteness of the symmetric part (P + P^T) / 2.
MatrixProblem DefinitenessProblem(const Eigen::Ref<const Eigen::MatrixXd>& p, double scale,
                                  Definiteness definiteness) {
  if (definiteness == Definiteness::kPositiveDefinite) {
    if (CholeskySucceeds(p)) return {};
    std::ostringstream detail;
    detail << "is not positive definite: Cholesky failed, smallest eigenvalue "
           << SmallestEigenvalue(p);
    return {MatrixFault::kNotPositiveDefinite, detail.str()};
  }
  // A Cholesky factorization that succeeds (without overflow or underflow:
  // a finite factor of a matrix of normal scale) shows that P + dP is
  // positive definite for a dP with |dP|_2 <= 1.01 n^2 (n + 1) u max |P|,
  // u = 2^-53 (Higham, Accuracy and Stability of Numerical Algorithms,
  // Thm. 10.3, with |P|_2 <= n max |P|): for n <= 8, P's smallest eigenvalue
  // is above -7e-14 max |P|, and the eigensolver's value of it above that
  // less a small multiple of u |P|_2 (its backward error), which the
  // eigenvalue test accepts. Its verdict, then, at an eighth of its cost.
  if (p.rows() <= kCholeskyShortcutMaxDim && scale >= kCholeskyShortcutMinScale &&
      CholeskySucceeds(p)) {
    return {};
  }
  const double smallest = SmallestEigenvalue(p);
  if (smallest >= -kSemidefiniteTolerance * scale) return {};
  std::ostringstream detail;
  detail << "is not positive semi-definite: smallest eigenvalue " << smallest << " < -"
         << kSemidefiniteTolerance << " max |P| = " << -kSemidefiniteTolerance * scale;
  return {MatrixFault::kNotPositiveSemidefinite, detail.str()};
}

}  // namespace

namespace internal {

MatrixProblem NonFinite(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  for (Index col = 0; col < x.cols(); ++col) {
    for (Index row = 0; row < x.rows(); ++row) {
      if (std::isfinite(x(row, col))) continue;
      std::ostringstream detail;
      detail << "has non-finite entries: entry ";
      if (x.cols() == 1) {
        detail << row;
      } else {
        detail << "(" << row << ", " << col << ")";
      }
      detail << " is " << x(row, col);
      return {MatrixFault::kNonFinite, detail.str()};
    }
  }
  return {};
}

void Throw(std::string_view where, std::string_view what, const MatrixProblem& problem) {
  std::string message(where);
  message.append(": ").append(what).append(" ").append(problem.detail);
  throw std::invalid_argument(message);
}

}  // namespace internal

MatrixProblem CheckCovariance(const Eigen::Ref<const Eigen::MatrixXd>& p, Index n,
                              Definiteness definiteness) {
  MatrixProblem problem = SizeProblem(p, n);
  if (!problem.ok() || p.size() == 0) return problem;
  problem = CheckFinite(p);
  if (!problem.ok()) return problem;
  const double scale = p.cwiseAbs().maxCoeff();
  problem = SymmetryProblem(p, scale);
  if (!problem.ok()) return problem;
  return DefinitenessProblem(p, scale, definiteness);
}

void RequireCovariance(const Eigen::Ref<const Eigen::MatrixXd>& p, Index n, std::string_view where,
                       std::string_view what, Definiteness definiteness) {
  const MatrixProblem problem = CheckCovariance(p, n, definiteness);
  if (!problem.ok()) internal::Throw(where, what, problem);
}

}  // namespace dclipse::lie
