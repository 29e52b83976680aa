// The normal equations on their pattern against the dense J^T J, J^T r and
// Gauss-Newton step of the same stacked terms, and their refusals.
#include "filters/normal_equations.h"

#include <algorithm>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "test/filters/linear_factor.h"

namespace dclipse::filters {
namespace {

using testing::RandomMatrix;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Terms over variables of sizes 3, 2, 3, 1, named in any order, with the
// dense J and r they stack to.
struct Problem {
  std::vector<int> dims{3, 2, 3, 1};
  // Consecutive terms over the same variables share their blocks' places.
  std::vector<std::vector<int>> terms{{0, 2}, {0, 2}, {1}, {3, 0, 1}, {2, 3}, {2, 0}, {0}, {2}};
  std::vector<int> begin, variables;
  std::vector<Eigen::VectorXd> residuals;
  std::vector<std::vector<RowMajor>> jacobians;
  Eigen::MatrixXd j;
  Eigen::VectorXd r;

  explicit Problem(std::mt19937& rng) {
    const std::vector<int> offsets{0, 3, 5, 8};
    std::uniform_int_distribution<int> rows_of(1, 3);
    begin.push_back(0);
    int rows = 0;
    for (const std::vector<int>& term : terms) {
      const int m = rows_of(rng);
      residuals.push_back(RandomMatrix(m, 1, rng));
      jacobians.emplace_back();
      j.conservativeResize(rows + m, 9);
      j.bottomRows(m).setZero();
      r.conservativeResize(rows + m);
      r.tail(m) = residuals.back();
      for (int v : term) {
        jacobians.back().push_back(RandomMatrix(m, dims[v], rng));
        j.block(rows, offsets[v], m, dims[v]) = jacobians.back().back();
        variables.push_back(v);
      }
      begin.push_back(static_cast<int>(variables.size()));
      rows += m;
    }
  }

  void AddTo(NormalEquations& equations) const {
    for (size_t f = 0; f < terms.size(); ++f) {
      std::vector<const double*> blocks;
      for (const RowMajor& block : jacobians[f]) blocks.push_back(block.data());
      equations.Add(static_cast<int>(f), static_cast<int>(residuals[f].size()), residuals[f].data(),
                    blocks.data());
    }
  }
};

double MaxRelative(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

// The variable of each of H's columns; fails unless every variable has
// dims[v] consecutive columns from offset(v), and every column one variable.
std::vector<int> VariableOfColumns(const NormalEquations& equations, const std::vector<int>& dims) {
  std::vector<int> owner(equations.dim(), -1);
  for (size_t v = 0; v < dims.size(); ++v) {
    for (int k = 0; k < dims[v]; ++k) {
      const int column = equations.offset(static_cast<int>(v)) + k;
      EXPECT_TRUE(column >= 0 && column < equations.dim() && owner[column] < 0)
          << "variable " << v << " column " << column;
      if (column >= 0 && column < equations.dim()) owner[column] = static_cast<int>(v);
    }
  }
  return owner;
}

// The permutation from the problem's stacking (variables in index order)
// to H's elimination order: natural index -> H's index.
Eigen::PermutationMatrix<Eigen::Dynamic> ToEliminationOrder(const NormalEquations& equations,
                                                            const std::vector<int>& dims) {
  Eigen::PermutationMatrix<Eigen::Dynamic> to(equations.dim());
  int natural = 0;
  for (size_t v = 0; v < dims.size(); ++v) {
    for (int k = 0; k < dims[v]; ++k) {
      to.indices()[natural++] = equations.offset(static_cast<int>(v)) + k;
    }
  }
  return to;
}

TEST(NormalEquationsTest, AreTheDenseNormalEquationsOfTheStackedTerms) {
  std::mt19937 rng(5);
  const Problem problem(rng);
  NormalEquations equations(problem.dims, problem.begin, problem.variables);
  ASSERT_EQ(equations.dim(), 9);
  VariableOfColumns(equations, problem.dims);
  const Eigen::PermutationMatrix<Eigen::Dynamic> to = ToEliminationOrder(equations, problem.dims);
  // Twice, to see that SetZero forgets the first pass.
  for (int pass = 0; pass < 2; ++pass) {
    equations.SetZero();
    problem.AddTo(equations);
  }
  // J with its columns in the elimination order.
  const Eigen::MatrixXd j = problem.j * to.inverse();
  const Eigen::MatrixXd h = j.transpose() * j;
  const Eigen::MatrixXd upper = Eigen::MatrixXd(equations.information());
  EXPECT_LE(MaxRelative(upper, Eigen::MatrixXd(h.triangularView<Eigen::Upper>())), 1e-14);
  EXPECT_LE(MaxRelative(equations.gradient(), j.transpose() * problem.r), 1e-14);
  EXPECT_NEAR(equations.cost(), 0.5 * problem.r.squaredNorm(), 1e-14 * problem.r.squaredNorm());

  const std::optional<Eigen::VectorXd> step = equations.Step(1e-12);
  ASSERT_TRUE(step.has_value());
  const Eigen::VectorXd expected = -h.ldlt().solve(j.transpose() * problem.r);
  EXPECT_LE(MaxRelative(*step, expected), 1e-12);
}

// The variables come in an order that eliminates an arrow's tip last: the
// hub that every other variable pairs with would fill the whole factor if
// it came first.
TEST(NormalEquationsTest, OrderTheVariablesToReduceFill) {
  constexpr int kSpokes = 6;
  std::vector<int> dims(kSpokes + 1, 2), begin{0}, variables;
  for (int v = 1; v <= kSpokes; ++v) {
    variables.insert(variables.end(), {0, v});
    begin.push_back(static_cast<int>(variables.size()));
  }
  const NormalEquations equations(dims, begin, variables);
  EXPECT_EQ(equations.offset(0), equations.dim() - 2);
}

// H holds the blocks of the pairs that terms involve and nothing else:
// variables 1 and 2 never meet in a term.
TEST(NormalEquationsTest, StoreOnlyTheBlocksOfPairsThatTermsInvolve) {
  std::mt19937 rng(6);
  const Problem problem(rng);
  const NormalEquations equations(problem.dims, problem.begin, problem.variables);
  // Upper triangles of the four diagonal blocks (6 + 3 + 6 + 1) and the
  // blocks of the pairs (2, 0), (3, 0), (1, 0), (3, 1), (3, 2): 9 + 3 + 6 +
  // 2 + 3.
  EXPECT_EQ(equations.information().nonZeros(), 16 + 23);
  const std::vector<int> owner = VariableOfColumns(equations, problem.dims);
  const Eigen::SparseMatrix<double>& h = equations.information();
  for (int col = 0; col < h.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(h, col); it; ++it) {
      EXPECT_LE(it.row(), col);
      const int a = owner[it.row()], b = owner[col];
      EXPECT_FALSE(std::min(a, b) == 1 && std::max(a, b) == 2)
          << "entry (" << it.row() << ", " << col << ")";
    }
  }
}

TEST(NormalEquationsTest, RefuseMalformedTermsAndASingularSystem) {
  EXPECT_THROW(NormalEquations({3, 2}, {0, 2}, {0, 2}), std::invalid_argument);  // no variable 2
  EXPECT_THROW(NormalEquations({3, 2}, {0, 2}, {1, 1}), std::invalid_argument);  // 1 twice
  EXPECT_THROW(NormalEquations({3, 2}, {0, 3}, {0, 1}), std::invalid_argument);  // bad bounds
  EXPECT_THROW(NormalEquations({3, 2}, {1, 2}, {0, 1}), std::invalid_argument);  // bad start
  // One row on two variables of 3 + 2 dimensions: H has rank 1.
  NormalEquations equations({3, 2}, {0, 2}, {0, 1});
  equations.SetZero();
  const double residual = 1.0;
  const double a[3] = {1.0, 2.0, 3.0}, b[2] = {4.0, 5.0};
  const double* blocks[2] = {a, b};
  equations.Add(0, 1, &residual, blocks);
  EXPECT_FALSE(equations.Step(1e-12).has_value());
}

}  // namespace
}  // namespace dclipse::filters
