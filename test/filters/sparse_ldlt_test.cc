// SparseLdlt against Eigen's SimplicialLDLT, to the bit: L's pattern and
// values, D, a solve and the verdict, on block-sparse matrices whose
// variables span several columns (the runs whose scatters SparseLdlt
// fuses), in their own order and after an ordering of the scalar columns,
// and on a matrix with a zero pivot, after which the same object must
// factorize the next matrix as a fresh one.
#include "filters/sparse_ldlt.h"

#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Dense>

namespace dclipse::filters {
namespace {

// H = J^T J + I/10 for a J whose rows each involve one or two variables of
// `dims` columns, drawn at random (a chain, and links between random
// pairs), dense in the variables' columns: H's upper triangle.
Eigen::SparseMatrix<double> BlockSparse(const std::vector<int>& dims, int links,
                                        std::mt19937& rng) {
  std::vector<int> offsets{0};
  for (const int d : dims) offsets.push_back(offsets.back() + d);
  const int n = offsets.back();
  const int variables = static_cast<int>(dims.size());
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<int> pick(0, variables - 1);
  std::vector<Eigen::Triplet<double>> triplets;
  int row = 0;
  const auto add = [&](int a, int b) {
    for (int r = 0; r < 2; ++r, ++row) {
      for (const int v : {a, b}) {
        for (int c = 0; c < dims[v]; ++c) triplets.emplace_back(row, offsets[v] + c, normal(rng));
      }
    }
  };
  for (int v = 0; v + 1 < variables; ++v) add(v, v + 1);
  for (int l = 0; l < links; ++l) {
    const int a = pick(rng);
    const int b = pick(rng);
    if (a != b) add(a, b);
  }
  Eigen::SparseMatrix<double> j(row, n);
  j.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SparseMatrix<double> identity(n, n);
  identity.setIdentity();
  Eigen::SparseMatrix<double> h = Eigen::SparseMatrix<double>(j.transpose() * j) + 0.1 * identity;
  Eigen::SparseMatrix<double> upper = h.triangularView<Eigen::Upper>();
  upper.makeCompressed();
  return upper;
}

// The upper triangle of P H P^T for Eigen's AMD order of H's scalar columns.
Eigen::SparseMatrix<double> AmdOrdered(const Eigen::SparseMatrix<double>& upper) {
  const Eigen::SparseMatrix<double> full = upper.selfadjointView<Eigen::Upper>();
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> permutation;
  Eigen::AMDOrdering<int>()(full, permutation);
  Eigen::SparseMatrix<double> out(upper.rows(), upper.cols());
  out.selfadjointView<Eigen::Upper>() =
      upper.selfadjointView<Eigen::Upper>().twistedBy(permutation.inverse());
  out.makeCompressed();
  return out;
}

template <class Array>
bool SameBits(const Array* a, const Array* b, Eigen::Index count) {
  return std::memcmp(a, b, sizeof(Array) * static_cast<size_t>(count)) == 0;
}

void ExpectEigensFactorization(const Eigen::SparseMatrix<double>& upper, SparseLdlt& ldlt) {
  EigenSparseLdlt eigen;
  eigen.analyzePattern(upper);
  eigen.factorize(upper);
  ldlt.factorize(upper);
  ASSERT_EQ(ldlt.info(), eigen.info());
  if (eigen.info() != Eigen::Success) return;
  const Eigen::SparseMatrix<double>& want = eigen.matrixL().nestedExpression();
  const Eigen::SparseMatrix<double>& got = ldlt.matrixL().nestedExpression();
  ASSERT_EQ(got.nonZeros(), want.nonZeros());
  EXPECT_TRUE(SameBits(got.outerIndexPtr(), want.outerIndexPtr(), want.cols() + 1));
  EXPECT_TRUE(SameBits(got.innerIndexPtr(), want.innerIndexPtr(), want.nonZeros()));
  EXPECT_TRUE(SameBits(got.valuePtr(), want.valuePtr(), want.nonZeros()));
  EXPECT_TRUE(SameBits(ldlt.vectorD().data(), eigen.vectorD().data(), want.cols()));
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(upper.cols(), -1.0, 2.0);
  const Eigen::VectorXd x = ldlt.solve(b);
  const Eigen::VectorXd x_eigen = eigen.solve(b);
  EXPECT_TRUE(SameBits(x.data(), x_eigen.data(), x.size()));
  // And it is a factorization of H (not two equal wrong ones).
  const Eigen::MatrixXd h = Eigen::MatrixXd(upper).selfadjointView<Eigen::Upper>();
  EXPECT_LT((h * x - b).norm(), 1e-9 * b.norm() * h.norm());
}

TEST(SparseLdltTest, IsSimplicialLdltToTheBitOnBlockSparseMatrices) {
  std::mt19937 rng(5);
  const std::vector<std::vector<int>> layouts = {
      std::vector<int>(40, 3),                   // SE(2) poses
      {3, 1, 2, 3, 6, 9, 3, 3, 15, 2, 1, 1, 9},  // mixed, IMU-sized states
      std::vector<int>(30, 1),                   // scalar variables: no runs
  };
  for (const std::vector<int>& dims : layouts) {
    for (const int links : {0, 5, 40}) {
      SCOPED_TRACE(testing::Message() << dims.size() << " variables, " << links << " links");
      const Eigen::SparseMatrix<double> upper = BlockSparse(dims, links, rng);
      for (const Eigen::SparseMatrix<double>& h : {upper, AmdOrdered(upper)}) {
        SparseLdlt ldlt;
        ldlt.compute(h);  // analyzePattern and factorize, then factorize again below
        ExpectEigensFactorization(h, ldlt);
        Eigen::SparseMatrix<double> scaled = h;  // refactorized: a new matrix, the same pattern
        for (int k = 0; k < scaled.outerSize(); ++k) {
          for (Eigen::SparseMatrix<double>::InnerIterator it(scaled, k); it; ++it) {
            it.valueRef() = 3.0 * it.value() + (it.row() == it.col() ? 1.0 : 0.0);
          }
        }
        ExpectEigensFactorization(scaled, ldlt);
      }
    }
  }
}

TEST(SparseLdltTest, AZeroPivotIsEigensVerdictAndTheNextFactorizationIsFresh) {
  std::mt19937 rng(8);
  const Eigen::SparseMatrix<double> good = BlockSparse(std::vector<int>(12, 3), 6, rng);
  // Row and column 10 zero, kept in the pattern: d_10 = 0 exactly, in the
  // middle of a run of three columns.
  Eigen::SparseMatrix<double> singular = good;
  for (int k = 0; k < singular.outerSize(); ++k) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(singular, k); it; ++it) {
      if (it.row() == 10 || it.col() == 10) it.valueRef() = 0.0;
    }
  }
  SparseLdlt ldlt;
  ldlt.analyzePattern(good);
  ExpectEigensFactorization(singular, ldlt);
  EXPECT_EQ(ldlt.info(), Eigen::NumericalIssue);
  ExpectEigensFactorization(good, ldlt);
  EXPECT_EQ(ldlt.info(), Eigen::Success);
}

}  // namespace
}  // namespace dclipse::filters
