// The EKF's dense kernels against Eigen's products, to the bit: the same
// multiplications and additions in the same order for each entry.
#include "filters/small_products.h"

#include <random>

#include <gtest/gtest.h>

#include "test/filters/linear_factor.h"

namespace dclipse::filters::internal {
namespace {

using testing::RandomMatrix;

// P - c c^T as Eigen's outer product computes it, for every size from 1 to
// 60 (whole and partial AVX2 lanes) and a leading dimension larger than n.
TEST(SmallProductsTest, SubtractOuterProductIsEigensOuterProductToTheBit) {
  std::mt19937 rng(5);
  for (int n = 1; n <= 60; ++n) {
    for (int padding : {0, 3}) {
      const Eigen::MatrixXd storage = RandomMatrix(n + padding, n, rng);
      const Eigen::VectorXd c = RandomMatrix(n, 1, rng);
      Eigen::MatrixXd expected = storage;
      expected.topRows(n).noalias() -= c * c.transpose();
      Eigen::MatrixXd actual = storage;
      SubtractOuterProduct(c.data(), n, actual.data(), n + padding);
      ASSERT_EQ(actual, expected) << "n = " << n << ", leading dimension " << n + padding;
    }
  }
}

}  // namespace
}  // namespace dclipse::filters::internal
