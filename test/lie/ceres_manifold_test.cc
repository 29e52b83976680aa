// The Ceres manifolds: Ceres' own invariant checks, GradientChecker on a
// whitened prior residual built on each manifold, and a small solve whose
// answer is compared with an independent Gauss-Newton weighted mean.
#include <memory>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "lie/ceres_manifold.h"
#include "test/lie/group_test_util.h"

namespace dclipse::lie {
namespace {

template <class G>
using Ambient = AmbientTraits<G>;

template <class G>
Eigen::VectorXd ToAmbientVector(const typename G::Element& x) {
  Eigen::VectorXd v(Ambient<G>::kAmbientSize);
  Ambient<G>::ToAmbient(x, v.data());
  return v;
}

// A random symmetric positive-definite covariance with entries ~ scale^2.
template <int N, class Rng>
Eigen::Matrix<double, N, N> RandomCovariance(double scale, Rng& rng) {
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, N, N> a;
  for (int i = 0; i < a.size(); ++i) a.data()[i] = normal(rng);
  return scale * scale * (a * a.transpose() / N + 0.2 * Eigen::Matrix<double, N, N>::Identity());
}

// r = L^-1 (X (-) X_bar), with P = L L^T. Tangent Jacobian L^-1 JrInv(e);
// Ceres receives J_ambient = J_tangent * MinusJacobian(x).
template <class G>
class WhitenedPrior final : public ceres::SizedCostFunction<G::kDof, Ambient<G>::kAmbientSize> {
 public:
  using Covariance = Eigen::Matrix<double, G::kDof, G::kDof>;
  WhitenedPrior(const typename G::Element& mean, const Covariance& covariance)
      : mean_(mean), sqrt_information_(covariance.llt().matrixL().solve(Covariance::Identity())) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const typename G::Element x = Ambient<G>::FromAmbient(parameters[0]);
    const typename G::Tangent e = G::Minus(x, mean_);
    Eigen::Map<typename G::Tangent> r(residuals);
    r = sqrt_information_ * e;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      const Covariance j_tangent = sqrt_information_ * G::JrInv(e);
      Eigen::Map<typename Ambient<G>::MinusJacobian> j(jacobians[0]);
      j = j_tangent * Ambient<G>::MinusJacobianAt(x);
    }
    return true;
  }

 private:
  typename G::Element mean_;
  Covariance sqrt_information_;
};

template <class G>
class CeresManifoldTest : public ::testing::Test {
 protected:
  std::mt19937 rng_{2024};
};

using FixedSizeGroups = ::testing::Types<SO2, SE2, SO3, SE3, SE23, Euclidean<4>>;
TYPED_TEST_SUITE(CeresManifoldTest, FixedSizeGroups, testing::GroupNames);

TYPED_TEST(CeresManifoldTest, CeresInvariantsHold) {
  using G = TypeParam;
  using namespace ceres;  // Ceres' matchers (manifold_test_utils.h)
  const LieGroupManifold<G> manifold;
  // Deltas are not tiny: the invariants are checked to a relative tolerance,
  // and a delta of norm 1e-8 is only stored to eps / 1e-8 relative.
  for (double theta : {1e-3, 0.3, 1.0, 2.5, M_PI - 1e-3}) {
    const Vector x = ToAmbientVector<G>(G::Random(this->rng_));
    const Vector delta = testing::TangentWithAngle<G>(theta, 1.0, this->rng_);
    const Vector y = ToAmbientVector<G>(G::Random(this->rng_));
    constexpr double kTolerance = 1e-9;
    // EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD, matcher by matcher, so that the
    // MinusJacobian check can take its own tolerance (see below).
    const Vector zero_tangent = Vector::Zero(manifold.TangentSize());
    EXPECT_THAT(manifold, XPlusZeroIsXAt(x, kTolerance));
    EXPECT_THAT(manifold, XMinusXIsZeroAt(x, kTolerance));
    EXPECT_THAT(manifold, MinusPlusIsIdentityAt(x, delta, kTolerance));
    EXPECT_THAT(manifold, MinusPlusIsIdentityAt(x, zero_tangent, kTolerance));
    EXPECT_THAT(manifold, PlusMinusIsIdentityAt(x, x, kTolerance));
    EXPECT_THAT(manifold, PlusMinusIsIdentityAt(x, y, kTolerance));
    EXPECT_THAT(manifold, HasCorrectPlusJacobianAt(x, kTolerance));
    EXPECT_THAT(manifold, MinusPlusJacobianIsIdentityAt(x, kTolerance));
    EXPECT_THAT(manifold, HasCorrectRightMultiplyByPlusJacobianAt(x, kTolerance));
    // Ceres differentiates Minus(., x) with Ridders' method from a 1e-4
    // relative step in the ambient space, off the group (the constant bottom
    // rows of SE3/SE23 are perturbed too); there its estimate is good to a few
    // 1e-8 only. The next test checks the same Jacobian to 1e-10 with
    // converged central differences.
    EXPECT_THAT(manifold, HasCorrectMinusJacobianAt(x, 1e-7));
  }
}

TYPED_TEST(CeresManifoldTest, MinusJacobianMatchesAmbientCentralDifferences) {
  using G = TypeParam;
  const LieGroupManifold<G> manifold;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd x = ToAmbientVector<G>(G::Random(this->rng_));
    const Eigen::MatrixXd numeric = testing::CentralDifference(
        [&](const Eigen::VectorXd& y) -> Eigen::VectorXd {
          Eigen::VectorXd d(G::kDof);
          manifold.Minus(y.data(), x.data(), d.data());
          return d;
        },
        x, 1e-5);
    Eigen::Matrix<double, G::kDof, Ambient<G>::kAmbientSize, Eigen::RowMajor> analytic;
    ASSERT_TRUE(manifold.MinusJacobian(x.data(), analytic.data()));
    EXPECT_LT(testing::RelativeError(analytic, numeric), 1e-10);
  }
}

TYPED_TEST(CeresManifoldTest, MinusJacobianIsLeftInverseOfPlusJacobian) {
  using G = TypeParam;
  for (int trial = 0; trial < 20; ++trial) {
    const auto x = G::Random(this->rng_);
    const Eigen::MatrixXd product = Ambient<G>::MinusJacobianAt(x) * Ambient<G>::PlusJacobianAt(x);
    EXPECT_LT((product - Eigen::MatrixXd::Identity(G::kDof, G::kDof)).norm(), 1e-13);
  }
}

TYPED_TEST(CeresManifoldTest, GradientCheckerAcceptsWhitenedPrior) {
  using G = TypeParam;
  const LieGroupManifold<G> manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold};
  ceres::NumericDiffOptions options;
  // Ceres compares entry by entry without an absolute floor, so a relative
  // angle of 1e-9 (JrInv's off-diagonal entries ~1e-10) would only test
  // rounding; the near-zero accuracy is covered by the group tests.
  for (double theta : {1e-3, 0.4, 1.2, 2.8}) {
    // X far from X_bar, at the chosen relative angle, so JrInv is far from I.
    const auto mean = G::Random(this->rng_);
    const auto x = G::Plus(mean, testing::TangentWithAngle<G>(theta, 2.0, this->rng_));
    const WhitenedPrior<G> cost(mean, RandomCovariance<G::kDof>(0.5, this->rng_));
    const ceres::GradientChecker checker(&cost, &manifolds, options);
    Eigen::VectorXd parameters = ToAmbientVector<G>(x);
    const double* blocks[] = {parameters.data()};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(blocks, 1e-7, &results)) << "theta = " << theta << "\n"
                                                       << results.error_log;
  }
}

// Independent Gauss-Newton for the weighted mean
// argmin_X sum_n |X (-) X_n|^2 in the metric P_n^-1.
template <class G>
typename G::Element GaussNewtonMean(
    const std::vector<typename G::Element>& means,
    const std::vector<Eigen::Matrix<double, G::kDof, G::kDof>>& covariances) {
  using Matrix = Eigen::Matrix<double, G::kDof, G::kDof>;
  typename G::Element x = means.front();
  for (int iteration = 0; iteration < 100; ++iteration) {
    Matrix h = Matrix::Zero();
    typename G::Tangent g = G::Tangent::Zero();
    for (size_t n = 0; n < means.size(); ++n) {
      const typename G::Tangent e = G::Minus(x, means[n]);
      const Matrix j = G::JrInv(e);
      const Matrix w = covariances[n].inverse();
      h += j.transpose() * w * j;
      g += j.transpose() * w * e;
    }
    const typename G::Tangent step = -h.ldlt().solve(g);
    x = G::Plus(x, step);
    if (step.norm() < 1e-15) break;
  }
  return x;
}

TYPED_TEST(CeresManifoldTest, SolveRecoversWeightedMean) {
  using G = TypeParam;
  using Matrix = Eigen::Matrix<double, G::kDof, G::kDof>;
  const auto truth = G::Random(this->rng_);
  std::vector<typename G::Element> means;
  std::vector<Matrix> covariances;
  // Ceres accepts a step only if the cost decreases measurably, so it cannot
  // resolve the optimum closer than ~sqrt(eps * cost / curvature): the priors'
  // spread (0.02) is kept small against their standard deviations (0.3) so
  // that the final cost is ~0.01 and that floor is below 1e-9.
  std::normal_distribution<double> normal(0.0, 0.02);
  for (int n = 0; n < 5; ++n) {
    typename G::Tangent d;
    for (int i = 0; i < G::kDof; ++i) d(i) = normal(this->rng_);
    means.push_back(G::Plus(truth, d));
    covariances.push_back(RandomCovariance<G::kDof>(0.3, this->rng_));
  }

  LieGroupManifold<G> manifold;
  Eigen::VectorXd parameters = ToAmbientVector<G>(means.front());
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (size_t n = 0; n < means.size(); ++n) {
    problem.AddResidualBlock(new WhitenedPrior<G>(means[n], covariances[n]), nullptr,
                             parameters.data());
  }
  problem.SetManifold(parameters.data(), &manifold);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  // Stop on the gradient only: a function-tolerance stop leaves the solution
  // at ~sqrt(eps) of the optimum.
  options.function_tolerance = 0.0;
  options.parameter_tolerance = 0.0;
  options.gradient_tolerance = 1e-14;
  options.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();

  const auto solution = Ambient<G>::FromAmbient(parameters.data());
  const auto expected = GaussNewtonMean<G>(means, covariances);
  EXPECT_LT(G::Minus(solution, expected).norm(), 1e-9);
  if constexpr (G::kIsVectorSpace) {
    // On a vector space the weighted mean has a closed form.
    Matrix information = Matrix::Zero();
    typename G::Tangent weighted = G::Tangent::Zero();
    for (size_t n = 0; n < means.size(); ++n) {
      information += covariances[n].inverse();
      weighted += covariances[n].inverse() * means[n];
    }
    EXPECT_LT((solution - information.ldlt().solve(weighted)).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace dclipse::lie
