// H = L D L^T of a sparse symmetric matrix given by its upper triangle, in
// the matrix's own order: Eigen's SimplicialLDLT, to the bit, with a faster
// numeric factorization.
//
// SimplicialLDLT computes row k of L by a sparse triangular solve (an
// "up-looking" factorization): for each column i of row k's pattern, in
// the topological order of the elimination tree,
//
//   l_ki = y_i / d_i,   y_r -= L_ri y_i for every r of column i so far,
//   d_k -= l_ki y_i.
//
// SparseLdlt does the same, faster in two ways:
//   - Row k's pattern, found by walks up the elimination tree, is the same
//     for every matrix of the pattern: analyzePattern finds every row's
//     once (nnz(L) integers), where SimplicialLDLT walks at every
//     factorization.
//   - Where the columns i, i+1, ..., i+w-1 form a run whose patterns are
//     nested (column i's is {i+1} and column i+1's, and so on: the columns
//     of a variable of the normal equations, and often more), and the run
//     comes in that order in row k's pattern, the w scatters over the rows
//     the run's columns share are one pass: each y_r is loaded once and has
//     the w products subtracted in the order the w passes would subtract
//     them.
// Every entry of L and D is therefore computed by the same operations in
// the same order as in SimplicialLDLT, and matrixL(), vectorD(), solve()
// and info() are SimplicialLDLT's (test/filters/sparse_ldlt_test.cc).
//
// Contract: analyzePattern, then factorize any matrix of that pattern (the
// same rows in each column; analyzePattern again for another), or compute,
// which does both. Call them on this type: they hide SimplicialLDLT's. A
// zero pivot stops the factorization with info() == Eigen::NumericalIssue,
// as SimplicialLDLT's. It reads SimplicialLDLT's protected state, as
// Eigen 3.4 lays it out.
#ifndef DCLIPSE_FILTERS_SPARSE_LDLT_H_
#define DCLIPSE_FILTERS_SPARSE_LDLT_H_

#include <vector>

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

static_assert(EIGEN_VERSION_AT_LEAST(3, 4, 0), "SparseLdlt reads Eigen 3.4's SimplicialLDLT");

namespace dclipse::filters {

using EigenSparseLdlt =
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>>;

class SparseLdlt : public EigenSparseLdlt {
 public:
  // The longest run of nested columns whose scatters are fused.
  static constexpr int kMaxRun = 8;

  SparseLdlt() = default;
  // analyzePattern(a), then factorize(a).
  explicit SparseLdlt(const Eigen::SparseMatrix<double>& a);

  void analyzePattern(const Eigen::SparseMatrix<double>& a);
  void factorize(const Eigen::SparseMatrix<double>& a);
  SparseLdlt& compute(const Eigen::SparseMatrix<double>& a);

 private:
  // Eliminates the run of columns (see the file comment) that starts at
  // pattern[top] from row k, whose pattern has `length` columns; returns the
  // run's length w.
  int EliminateRun(int k, const int* pattern, int top, int length, double& d);

  std::vector<int> run_;  // the longest nested run (up to kMaxRun) from each column
  Eigen::Index analysed_nonzeros_ = 0;
  std::vector<double> y_;
  // Row k's pattern, in the order its columns are eliminated:
  // row_patterns_[row_begin_[k] .. row_begin_[k + 1]).
  std::vector<int> row_begin_;
  std::vector<int> row_patterns_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_SPARSE_LDLT_H_
