#include "filters/chi_square.h"

#include <cmath>

#include <gtest/gtest.h>

namespace dclipse::filters {
namespace {

// Reference quantiles from statistics tables; the 100-dof tail values were
// also checked by Simpson integration of the density.
TEST(ChiSquareTest, QuantilesMatchTables) {
  EXPECT_NEAR(ChiSquareQuantile(0.99, 1), 6.634896601, 1e-8);
  EXPECT_NEAR(ChiSquareQuantile(0.99, 2), 9.210340372, 1e-8);
  EXPECT_NEAR(ChiSquareQuantile(0.99, 3), 11.34486673, 1e-7);
  EXPECT_NEAR(ChiSquareQuantile(0.95, 10), 18.30703805, 1e-7);
  EXPECT_NEAR(ChiSquareQuantile(0.005, 100), 67.32756330, 1e-6);
  EXPECT_NEAR(ChiSquareQuantile(0.995, 100), 140.1694894, 1e-6);
  EXPECT_NEAR(ChiSquareQuantile(0.5, 2), 2.0 * std::log(2.0), 1e-12);
}

TEST(ChiSquareTest, CdfInvertsQuantile) {
  for (double dof : {1.0, 2.0, 3.0, 15.0, 600.0, 30000.0}) {
    for (double p : {0.005, 0.1, 0.5, 0.9, 0.995}) {
      EXPECT_NEAR(ChiSquareCdf(ChiSquareQuantile(p, dof), dof), p, 1e-11) << dof << " " << p;
    }
  }
}

TEST(ChiSquareTest, AverageNeesBoundsBracketOne) {
  const NeesBounds b = AverageNeesBounds(100, 3);
  EXPECT_LT(b.lower, 1.0);
  EXPECT_GT(b.upper, 1.0);
  EXPECT_NEAR(b.lower, ChiSquareQuantile(0.005, 300) / 300, 1e-12);
  EXPECT_NEAR(b.upper, ChiSquareQuantile(0.995, 300) / 300, 1e-12);
}

TEST(ChiSquareTest, RejectsBadArguments) {
  EXPECT_THROW(ChiSquareQuantile(1.0, 3), std::invalid_argument);
  EXPECT_THROW(ChiSquareQuantile(0.5, 0), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::filters
