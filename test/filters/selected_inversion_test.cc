// The selected inversion against the dense inverse: every entry on H's
// pattern (explicit zeros included), an error off the factor's pattern, and
// no inverse for a matrix that is not positive definite.
#include "filters/selected_inversion.h"

#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Dense>

namespace dclipse::filters {
namespace {

// A chain-like SPD matrix: a band of half-width 2 and a first row and
// column linked to every index ("a prior on everything"), upper triangle.
Eigen::SparseMatrix<double> ArrowBand(int n, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(2 * n, n);
  for (int i = 0; i < n; ++i) {
    for (int k = i; k < n && k <= i + 2; ++k) j(i, k) = normal(rng);
    j(n + i, 0) = normal(rng);
    j(n + i, i) += 1.0;
  }
  const Eigen::MatrixXd h = j.transpose() * j;
  return h.triangularView<Eigen::Upper>().toDenseMatrix().sparseView();
}

TEST(SelectedInverseTest, EntriesOnThePatternAreTheDenseInverse) {
  std::mt19937 rng(21);
  constexpr int kN = 40;
  Eigen::SparseMatrix<double> upper = ArrowBand(kN, rng);
  upper.insert(5, kN - 1) = 0.0;  // an entry of H^-1 asked for, where H is zero
  const Eigen::MatrixXd h = Eigen::MatrixXd(upper).selfadjointView<Eigen::Upper>();
  const Eigen::MatrixXd sigma = h.inverse();
  const auto inverse = SelectedInverse::Compute(upper, 1e-12);
  ASSERT_TRUE(inverse.has_value());
  for (int k = 0; k < upper.outerSize(); ++k) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(upper, k); it; ++it) {
      const double want = sigma(it.row(), it.col());
      EXPECT_NEAR(inverse->Block(it.row(), it.col(), 1, 1)(0, 0), want, 1e-12 * sigma.norm());
      EXPECT_NEAR(inverse->Block(it.col(), it.row(), 1, 1)(0, 0), sigma(it.col(), it.row()),
                  1e-12 * sigma.norm());
    }
  }
  EXPECT_LT((inverse->Block(3, 3, 3, 3) - sigma.block(3, 3, 3, 3)).norm(), 1e-12 * sigma.norm());
}

TEST(SelectedInverseTest, AnEntryOffThePatternIsAnError) {
  Eigen::SparseMatrix<double> upper(3, 3);
  upper.insert(0, 0) = 2.0;
  upper.insert(1, 1) = 3.0;
  upper.insert(2, 2) = 4.0;
  const auto inverse = SelectedInverse::Compute(upper, 1e-12);
  ASSERT_TRUE(inverse.has_value());
  EXPECT_DOUBLE_EQ(inverse->Block(1, 1, 1, 1)(0, 0), 1.0 / 3.0);
  EXPECT_THROW(inverse->Block(0, 2, 1, 1), std::logic_error);
}

TEST(SelectedInverseTest, NoInverseUnlessPositiveDefinite) {
  std::mt19937 rng(23);
  Eigen::SparseMatrix<double> indefinite = ArrowBand(10, rng);
  indefinite.coeffRef(4, 4) = -1.0;
  EXPECT_FALSE(SelectedInverse::Compute(indefinite, 1e-12).has_value());
  // J = [1 1] twice: H = [[2, 2], [2, 2]] is singular, its second pivot zero.
  Eigen::SparseMatrix<double> singular(2, 2);
  singular.insert(0, 0) = 2.0;
  singular.insert(0, 1) = 2.0;
  singular.insert(1, 1) = 2.0;
  EXPECT_FALSE(SelectedInverse::Compute(singular, 1e-12).has_value());
  // Nearly singular, judged by the pivot relative to its diagonal entry.
  singular.coeffRef(1, 1) = 2.0 * (1.0 + 1e-9);
  EXPECT_TRUE(SelectedInverse::Compute(singular, 1e-12).has_value());
  EXPECT_FALSE(SelectedInverse::Compute(singular, 1e-8).has_value());
  singular *= 1e-20;  // units do not matter
  EXPECT_TRUE(SelectedInverse::Compute(singular, 1e-12).has_value());
}

}  // namespace
}  // namespace dclipse::filters
