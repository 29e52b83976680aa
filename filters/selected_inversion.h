// Selected entries of the inverse of a sparse symmetric positive definite
// matrix H (Takahashi, Fagan and Chen 1973; Erisman and Tinney 1975): those
// on the pattern of H's Cholesky factor, at about the cost of the
// factorization, without ever forming a column of H^-1.
//
// H's rows and columns come in the elimination order of its factorization,
//
//   H = L D L^T   (L unit lower triangular, D = diag(d_j)),
//
// which whoever builds H chooses to reduce fill (NormalEquations orders its
// variables by approximate minimum degree). Z = H^-1 = L^-T D^-1 L^-1
// satisfies L^T Z = D^-1 L^-1, whose
// right-hand side is lower triangular with diagonal D^-1. Its upper
// triangle and diagonal give, with C_j = {k > j : L_kj != 0} the pattern of
// L's column j,
//
//   Z_ij = -sum_{k in C_j} Z_ik L_kj   (i in C_j),
//   Z_jj = 1 / d_j - sum_{k in C_j} L_kj Z_kj,
//
// taken for j = n-1, ..., 0. Column j needs Z_ik for i, k in C_j only, and
// these lie on L's pattern (the filled graph: C_j's indices above k are in
// C_k for every k in C_j) and are computed by then: Z comes out complete on
// the pattern of L + L^T, and nowhere else. A caller that needs an entry
// H^-1_ab off that pattern stores H_ab as an explicit zero: H's pattern,
// explicit zeros included, is in that of L + L^T whatever the order.
//
// Positive definiteness is judged by the pivots scaled by H's diagonal: H
// is accepted iff every d_j > min_pivot_ratio * H_jj. For H = J^T J,
// d_j / H_jj is the squared sine of the angle between J's column j and the
// span of the columns eliminated before it: it does not depend on the
// variables' units, one is zero (to rounding) where H is singular, and it is
// never below the least eigenvalue of diag(H)^-1/2 H diag(H)^-1/2, so a
// matrix whose diagonally scaled condition number is below
// 1 / min_pivot_ratio always passes.
#ifndef DCLIPSE_FILTERS_SELECTED_INVERSION_H_
#define DCLIPSE_FILTERS_SELECTED_INVERSION_H_

#include <optional>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "filters/sparse_ldlt.h"

namespace dclipse::filters {

// Whether a successful factorization of h passes the pivot test above: every
// d_j > min_pivot_ratio H_jj.
bool PassesPivotTest(const SparseLdlt& ldlt, const Eigen::SparseMatrix<double>& h,
                     double min_pivot_ratio);

class SelectedInverse {
 public:
  // From H in its elimination order, of which only the upper triangle is
  // read (its stored zeros belong to the pattern). Empty unless H passes
  // the pivot test.
  static std::optional<SelectedInverse> Compute(const Eigen::SparseMatrix<double>& h,
                                                double min_pivot_ratio);
  // From a successful factorization of H that passed the pivot test.
  static SelectedInverse FromFactorization(const SparseLdlt& ldlt);

  // The block of H^-1 at rows [row, row + rows) and columns [col, col + cols)
  // (H's indices); throws std::logic_error if an entry is off the pattern.
  Eigen::MatrixXd Block(int row, int col, int rows, int cols) const;

 private:
  double Entry(int i, int j) const;

  Eigen::SparseMatrix<double> z_;  // Z's strict lower triangle, on L's pattern
  Eigen::VectorXd z_diagonal_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_SELECTED_INVERSION_H_
