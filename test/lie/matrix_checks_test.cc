// The finiteness check on every entry position of several matrix types
// (AllFinite's vectorized sum has lanes and a remainder), and the covariance
// check case by case: every fault, each tolerance just inside and just
// outside, the order of the checks, empty and non-square matrices, and the
// throwing forms' messages.
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "lie/matrix_checks.h"

namespace dclipse::lie {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMax = std::numeric_limits<double>::max();

// ---- Finiteness, over matrix types ----

template <class M>
class FiniteCheckTest : public ::testing::Test {
 protected:
  // Fixed sizes stay; a dynamic number of rows is 5, of columns 7.
  static M Filled(double value) {
    M m = M::Constant(M::RowsAtCompileTime == Eigen::Dynamic ? 5 : M::RowsAtCompileTime,
                      M::ColsAtCompileTime == Eigen::Dynamic ? 7 : M::ColsAtCompileTime, value);
    return m;
  }
};

using Eigen::Matrix;
using FiniteTypes =
    ::testing::Types<Eigen::Vector3d, Matrix<double, 15, 1>, Eigen::Matrix3d,
                     Matrix<double, 15, 15>, Eigen::MatrixXd, Matrix<double, Eigen::Dynamic, 1>>;
TYPED_TEST_SUITE(FiniteCheckTest, FiniteTypes);

TYPED_TEST(FiniteCheckTest, LargestFiniteEntriesAreFinite) {
  const TypeParam m = TestFixture::Filled(kMax);
  EXPECT_TRUE(AllFinite(m));
  EXPECT_TRUE(AllFinite(-m));
  EXPECT_TRUE(CheckFinite(m).ok());
  EXPECT_NO_THROW(RequireFinite(m, "where", "what"));
}

TYPED_TEST(FiniteCheckTest, EveryNonFiniteEntryIsFoundAndNamed) {
  for (const double bad : {kNaN, kInf, -kInf}) {
    TypeParam m = TestFixture::Filled(1.0);
    for (Eigen::Index col = 0; col < m.cols(); ++col) {
      for (Eigen::Index row = 0; row < m.rows(); ++row) {
        m(row, col) = bad;
        SCOPED_TRACE(::testing::Message() << bad << " at (" << row << ", " << col << ")");
        EXPECT_FALSE(AllFinite(m));
        const MatrixProblem problem = CheckFinite(m);
        EXPECT_EQ(problem.fault, MatrixFault::kNonFinite);
        std::ostringstream entry;
        if (m.cols() == 1) {
          entry << "entry " << row << " is ";
        } else {
          entry << "entry (" << row << ", " << col << ") is ";
        }
        EXPECT_THAT(problem.detail, HasSubstr(entry.str()));
        m(row, col) = 1.0;
      }
    }
  }
}

TEST(FiniteCheckFormsTest, ExpressionsAndEmptyMatrices) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(6, 6);
  m(4, 1) = kNaN;
  EXPECT_TRUE(AllFinite(m.topRows(4)));
  EXPECT_FALSE(AllFinite(m.bottomRows(2)));
  EXPECT_EQ(CheckFinite(m.bottomLeftCorner(2, 2)).detail,
            "has non-finite entries: entry (0, 1) is nan");
  const Eigen::Map<const Eigen::VectorXd> flat(m.data(), m.size());
  EXPECT_EQ(CheckFinite(flat).detail, "has non-finite entries: entry 10 is nan");
  EXPECT_TRUE(AllFinite(Eigen::MatrixXd(0, 0)));
  EXPECT_TRUE(CheckFinite(Eigen::VectorXd(0)).ok());
}

TEST(FiniteCheckFormsTest, RequireFiniteNamesWhereWhatAndEntry) {
  try {
    RequireFinite(Eigen::Vector3d(1.0, 2.0, -kInf), "ImuModel::Propagate", "input u");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "ImuModel::Propagate: input u has non-finite entries: entry 2 is -inf");
  }
}

// ---- Covariances, case by case ----

Eigen::MatrixXd Spd3() {
  Eigen::MatrixXd p(3, 3);
  p << 2.0, 0.5, 0.1,  //
      0.5, 1.0, 0.2,   //
      0.1, 0.2, 1.5;
  return p;
}

// p with P(1, 0) raised by `delta` (P(0, 1) unchanged): an asymmetry of
// delta. For Spd3, max |P| = 2, so the bound is 2e-9.
Eigen::MatrixXd Skewed(Eigen::MatrixXd p, double delta) {
  p(1, 0) += delta;
  return p;
}

Eigen::MatrixXd Diagonal(std::vector<double> entries) {
  return Eigen::Map<const Eigen::VectorXd>(entries.data(),
                                           static_cast<Eigen::Index>(entries.size()))
      .asDiagonal();
}

// [[1, upper], [lower, 1]] with entries 1 +- multiples of 2^-33, all exact.
// The asymmetry is a few times 1.2e-10, inside the tolerance.
Eigen::MatrixXd NearlySingular(int upper_steps, int lower_steps) {
  const double step = std::ldexp(1.0, -33);
  Eigen::MatrixXd p(2, 2);
  p << 1.0, 1.0 + upper_steps * step, 1.0 + lower_steps * step, 1.0;
  return p;
}

struct CovarianceCase {
  std::string name;
  Eigen::MatrixXd p;
  Eigen::Index n;
  Definiteness definiteness;
  MatrixFault fault;
  std::string detail;  // a substring of the problem's detail ("" when ok)
};

void PrintTo(const CovarianceCase& c, std::ostream* os) { *os << c.name; }

constexpr Definiteness kPd = Definiteness::kPositiveDefinite;
constexpr Definiteness kPsd = Definiteness::kPositiveSemidefinite;

std::vector<CovarianceCase> Cases() {
  Eigen::MatrixXd nan_and_skewed = Skewed(Spd3(), 1.0);
  nan_and_skewed(2, 1) = kNaN;
  Eigen::MatrixXd inf_diagonal = Spd3();
  inf_diagonal(0, 0) = kInf;
  Eigen::MatrixXd nan_off_diagonal = Spd3();
  nan_off_diagonal(1, 2) = kNaN;
  // v v^T entry by entry: GCC 12's -march=x86-64-v4 build warns that the
  // fixed-size outer product reads v uninitialized (a false positive).
  const double v[] = {1.0, -2.0, 0.5};
  Eigen::MatrixXd rank_one(3, 3);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rank_one(i, j) = v[i] * v[j];
  }
  const double at_bound = 2e-9;  // Spd3's bound
  return {
      {"spd", Spd3(), 3, kPd, MatrixFault::kNone, ""},
      {"spd_of_any_size", Spd3(), kAnyNonEmptySize, kPd, MatrixFault::kNone, ""},
      {"empty_of_an_empty_state", Eigen::MatrixXd(0, 0), 0, kPd, MatrixFault::kNone, ""},
      {"empty_of_any_size", Eigen::MatrixXd(0, 0), kAnyNonEmptySize, kPd, MatrixFault::kWrongSize,
       "must be square and non-empty, got 0x0"},
      {"empty_of_size_3", Eigen::MatrixXd(0, 0), 3, kPd, MatrixFault::kWrongSize,
       "must be 3x3, got 0x0"},
      {"not_square", Eigen::MatrixXd::Identity(3, 2), kAnyNonEmptySize, kPd,
       MatrixFault::kWrongSize, "must be square and non-empty, got 3x2"},
      {"not_square_of_size_3", Eigen::MatrixXd::Identity(3, 2), 3, kPd, MatrixFault::kWrongSize,
       "must be 3x3, got 3x2"},
      {"size_mismatch", Spd3(), 4, kPd, MatrixFault::kWrongSize, "must be 4x4, got 3x3"},
      {"size_before_finiteness", Eigen::MatrixXd::Constant(2, 2, kNaN), 3, kPd,
       MatrixFault::kWrongSize, "must be 3x3"},
      {"infinite_diagonal", inf_diagonal, 3, kPd, MatrixFault::kNonFinite,
       "has non-finite entries: entry (0, 0) is inf"},
      {"nan_off_diagonal", nan_off_diagonal, 3, kPsd, MatrixFault::kNonFinite,
       "entry (1, 2) is nan"},
      {"finiteness_before_symmetry", nan_and_skewed, 3, kPd, MatrixFault::kNonFinite,
       "entry (2, 1) is nan"},
      {"asymmetry_just_inside", Skewed(Spd3(), 0.95 * at_bound), 3, kPd, MatrixFault::kNone, ""},
      {"asymmetry_just_outside", Skewed(Spd3(), 1.05 * at_bound), 3, kPd,
       MatrixFault::kNotSymmetric,
       "is not symmetric: |P(1, 0) - P(0, 1)| = 2.1e-09 > 1e-09 max |P| = 2e-09"},
      {"asymmetry_relative_to_a_large_scale", Skewed(1e3 * Spd3(), 1.05 * at_bound), 3, kPd,
       MatrixFault::kNone, ""},
      {"asymmetry_relative_to_a_small_scale", Skewed(1e-20 * Spd3(), 1.05e-20 * at_bound), 3, kPd,
       MatrixFault::kNotSymmetric, "not symmetric"},
      {"symmetry_before_definiteness", -Skewed(Spd3(), 1e-3), 3, kPd, MatrixFault::kNotSymmetric,
       "not symmetric"},
      {"zero_is_not_definite", Eigen::MatrixXd::Zero(3, 3), 3, kPd,
       MatrixFault::kNotPositiveDefinite, "is not positive definite: Cholesky failed"},
      {"zero_is_semidefinite", Eigen::MatrixXd::Zero(3, 3), 3, kPsd, MatrixFault::kNone, ""},
      {"indefinite", Diagonal({1.0, -0.25, 2.0}), 3, kPd, MatrixFault::kNotPositiveDefinite,
       "smallest eigenvalue -0.25"},
      {"rank_one_is_not_definite", rank_one, 3, kPd, MatrixFault::kNotPositiveDefinite,
       "Cholesky failed"},
      {"rank_one_is_semidefinite", rank_one, 3, kPsd, MatrixFault::kNone, ""},
      {"negative_eigenvalue_just_inside", Diagonal({2.0, -0.95e-12 * 2.0, 1.0}), 3, kPsd,
       MatrixFault::kNone, ""},
      {"negative_eigenvalue_just_outside", Diagonal({2.0, -1.05e-12 * 2.0, 1.0}), 3, kPsd,
       MatrixFault::kNotPositiveSemidefinite,
       "is not positive semi-definite: smallest eigenvalue -2.1e-12 < -1e-12 max |P| = -2e-12"},
      // Within the symmetry tolerance, definiteness is that of (P + P^T) / 2:
      // a lower triangle that would factor does not make a singular symmetric
      // part definite, and one that would not factor does not make a definite
      // symmetric part indefinite.
      {"singular_symmetric_part", NearlySingular(1, -1), 2, kPd, MatrixFault::kNotPositiveDefinite,
       "Cholesky failed"},
      {"definite_symmetric_part", NearlySingular(-3, 1), 2, kPd, MatrixFault::kNone, ""},
  };
}

class CheckCovarianceTest : public ::testing::TestWithParam<CovarianceCase> {};

TEST_P(CheckCovarianceTest, ReportsTheFirstProblem) {
  const CovarianceCase& c = GetParam();
  const MatrixProblem problem = CheckCovariance(c.p, c.n, c.definiteness);
  EXPECT_EQ(problem.fault, c.fault) << problem.detail;
  if (c.fault == MatrixFault::kNone) {
    EXPECT_EQ(problem.detail, "");
    EXPECT_NO_THROW(RequireCovariance(c.p, c.n, "where", "what", c.definiteness));
    return;
  }
  EXPECT_THAT(problem.detail, HasSubstr(c.detail));
  try {
    RequireCovariance(c.p, c.n, "Ekf::SetBelief", "covariance", c.definiteness);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(e.what(), "Ekf::SetBelief: covariance " + problem.detail);
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, CheckCovarianceTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<CovarianceCase>& param_info) {
                           return param_info.param.name;
                         });

// A fixed-size matrix and a block of a larger one are checked in place.
TEST(CovarianceCheckInPlaceTest, FixedSizeMatricesAndBlocks) {
  Eigen::Matrix<double, 15, 15> p = Eigen::Matrix<double, 15, 15>::Identity();
  p(12, 12) = -1.0;
  EXPECT_TRUE(CheckCovariance(p.topLeftCorner<9, 9>(), 9).ok());
  EXPECT_EQ(CheckCovariance(p, 15, kPsd).fault, MatrixFault::kNotPositiveSemidefinite);
  EXPECT_TRUE(CheckCovariance(Eigen::Matrix3d::Identity(), 3).ok());
}

// The semi-definite verdict is the eigenvalue rule of the header, whether
// a Cholesky factorization decides it (n <= 8) or the eigenvalues do:
// rotated spectra whose smallest eigenvalue is clearly positive, just
// positive, zero, just inside and just outside the tolerance, and clearly
// negative, for sizes on both sides of the shortcut's bound and scales from
// 1e-250 (below the shortcut's least) to 1e250.
TEST(CovarianceCheckSemidefiniteTest, TheVerdictIsTheEigenvalueRuleAtEverySizeAndScale) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  int accepted = 0;
  int rejected = 0;
  for (int n = 1; n <= 10; ++n) {
    for (const double smallest : {1e-3, 1e-15, 0.0, -1e-16, -0.5e-12, -2e-12, -1.0}) {
      for (const double scale : {1e-250, 1e-100, 1.0, 1e100, 1e250}) {
        const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Eigen::MatrixXd::NullaryExpr(
            n, n, [&](Eigen::Index, Eigen::Index) { return normal(rng); }));
        const Eigen::MatrixXd q = qr.householderQ();
        Eigen::VectorXd spectrum = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
        spectrum(0) = smallest;
        Eigen::MatrixXd p = scale * (q * spectrum.asDiagonal() * q.transpose());
        p = (0.5 * (p + p.transpose())).eval();
        const double computed =
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(p, Eigen::EigenvaluesOnly)
                .eigenvalues()
                .minCoeff();
        const bool rule = computed >= -kSemidefiniteTolerance * p.cwiseAbs().maxCoeff();
        SCOPED_TRACE(testing::Message()
                     << "n = " << n << ", smallest " << smallest << ", scale " << scale);
        EXPECT_EQ(CheckCovariance(p, n, kPsd).ok(), rule);
        ++(rule ? accepted : rejected);
      }
    }
  }
  EXPECT_GT(accepted, 100);
  EXPECT_GT(rejected, 50);
}

// A finite, symmetric and badly indefinite matrix whose Cholesky factor
// overflows: Eigen's LLT reports success on the NaN pivot that follows; the
// check does not.
TEST(CovarianceCheckSemidefiniteTest, AnOverflowingFactorIsNoProofOfDefiniteness) {
  Eigen::Matrix3d p;
  p << 1e-300, 0.0, 1e300,  //
      0.0, 1.0, 0.0,        //
      1e300, 0.0, 1.0;
  EXPECT_EQ(CheckCovariance(p, 3, kPsd).fault, MatrixFault::kNotPositiveSemidefinite);
  EXPECT_EQ(CheckCovariance(p, 3, kPd).fault, MatrixFault::kNotPositiveDefinite);
}

}  // namespace
}  // namespace dclipse::lie
