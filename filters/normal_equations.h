// The Gauss-Newton normal equations of a sum of whitened terms, on a
// sparsity pattern fixed when they are built:
//
//   cost = 1/2 sum_f |r_f|^2,   H = sum_f J_f^T J_f,   g = sum_f J_f^T r_f,
//
// where term f has the whitened residual r_f = S_f r_f(X) and, for each
// variable v it involves, the whitened tangent Jacobian J_fv (right
// perturbation), and the Gauss-Newton step of the linearized cost,
//
//   delta = -H^-1 g,
//
// by a sparse LDL^T factorization of H (filters/sparse_ldlt.h: Eigen's
// SimplicialLDLT to the bit, faster; analysed once for the pattern). The columns are the variables'
// tangent spaces stacked in an elimination order: the variables ordered by approximate minimum
// degree (SuiteSparse's AMD) on the graph of the pairs that terms involve, so that H is built in
// the order it is factored and read in place. H is kept as its upper triangle, in blocks (a, b)
// with a's columns before b's, one for each pair of variables that a term involves together, and
// nowhere else. This is what a factor graph's Gauss-Newton solve (filters/factor_graph.h) needs per
// iteration: one pass over the factors (Add), one factorization (Step), without forming J.
//
// Ordering the variables rather than H's scalar columns (measured on the H
// of an S1 trial with 17 robots: 25,517 variables of 3 columns, 2.2 million
// entries): the ordering took 0.015 s where Eigen's AMD on the 76,551
// columns took 0.47-0.60 s, for the same fill (3,976,827 entries of L), and
// reading H in place, without the permuted copy, made a factorization 0.065
// s instead of 0.075 s.
//
// Contract: the constructor throws std::invalid_argument for a term that
// names a variable out of range or twice. Add takes term f's whitened
// residual (rows values) and, for each of its variables in the term's
// order, its whitened Jacobian, rows x dim(v) row by row. Step returns
// nothing if H is not positive definite by the pivot test of
// filters/selected_inversion.h (every pivot d_j > min_pivot_ratio H_jj).
#ifndef DCLIPSE_FILTERS_NORMAL_EQUATIONS_H_
#define DCLIPSE_FILTERS_NORMAL_EQUATIONS_H_

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "filters/selected_inversion.h"

namespace dclipse::filters {

class NormalEquations {
 public:
  // dims[v]: the tangent size of variable v; term f involves the variables
  // term_variables[term_begin[f] .. term_begin[f + 1]), in its blocks'
  // order (term_begin has one entry more than there are terms).
  NormalEquations(std::vector<int> dims, std::vector<int> term_begin,
                  std::vector<int> term_variables);
  ~NormalEquations();
  NormalEquations(const NormalEquations&) = delete;
  NormalEquations& operator=(const NormalEquations&) = delete;

  // Zero cost, H and g: the start of a pass over the terms.
  void SetZero();
  void Add(int term, int rows, const double* residual, const double* const* jacobians);

  double cost() const { return 0.5 * squared_norm_; }
  const Eigen::VectorXd& gradient() const { return gradient_; }
  // H's upper triangle, in the elimination order.
  const Eigen::SparseMatrix<double>& information() const { return information_; }
  // Variable v's first column of H (and entry of g and of the step).
  int offset(int v) const { return offsets_[v]; }
  int dim() const { return static_cast<int>(gradient_.size()); }

  std::optional<Eigen::VectorXd> Step(double min_pivot_ratio);
  // H's factorization (what Step solves with), or null if H fails the
  // pivot test; valid until the next Factorize or Step.
  const SparseLdlt* Factorize(double min_pivot_ratio);
  // The last successful factorization if H has not changed since (no
  // SetZero or Add), otherwise null.
  const SparseLdlt* CurrentFactorization() const { return factorized_ ? &ldlt_ : nullptr; }

 private:
  // Where block (a, b) of H (a's columns before b's, or a == b) lies in
  // the values of b's columns: its column c (0 <= c < dims[b]) holds rows
  // [0, last) of the block, last = c + 1 on the diagonal and dims[a]
  // otherwise, from information_.valuePtr()[outer[offsets[b] + c] + before]
  // (the rows of the blocks above it in that column; the diagonal block is
  // the last).
  struct Block {
    int row_variable;
    int col_variable;
    int before;
  };
  void AddProduct(const Block& block, int rows, const double* left, const double* right);

  std::vector<int> dims_;
  std::vector<int> offsets_;  // in the elimination order: a's before b's iff a comes first
  std::vector<Block> blocks_;
  // The blocks of term f, for its pairs (i, j), j <= i, in the order
  // (0, 0), (1, 0), (1, 1), (2, 0), ...: term_blocks_[term_first_[f] + k].
  std::vector<int> term_first_;
  std::vector<int> term_blocks_;
  std::vector<int> term_begin_;
  std::vector<int> term_variables_;
  Eigen::SparseMatrix<double> information_;
  Eigen::VectorXd gradient_;
  double squared_norm_ = 0.0;
  SparseLdlt ldlt_;
  bool factorized_ = false;  // ldlt_ is H's
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_NORMAL_EQUATIONS_H_
