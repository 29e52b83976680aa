// Every group is probed the same way: round trips, identities between the
// Jacobians, the Adjoint, accuracy against long-double power series over
// theta in [1e-10, pi] with random translations, and tangent-space central
// differences.
#include <random>
#include <type_traits>

#include <gtest/gtest.h>

#include "lie/lie.h"
#include "test/lie/group_test_util.h"

namespace dclipse::lie {
namespace {

using testing::AngleSweep;
using testing::CentralDifference;
using testing::RelativeError;
using testing::TangentWithAngle;
using testing::ToMatrix;

// The accuracy the closed forms reach against the series references.
constexpr double kAccuracy = 1e-12;
// Central differences with step 1e-6 are good to ~1e-9 relative.
constexpr double kNumericTolerance = 2e-7;
constexpr double kStep = 1e-6;
// Translations (and velocities) of the sampled tangents, in metres.
constexpr double kTranslationScale = 3.0;

template <class G>
class GroupTest : public ::testing::Test {
 protected:
  using Element = typename G::Element;
  using Tangent = typename G::Tangent;
  std::mt19937 rng_{12345};

  Tangent Sample(double theta) { return TangentWithAngle<G>(theta, kTranslationScale, rng_); }
};

using Groups = ::testing::Types<SO2, SE2, SO3, SE3, SE23, Euclidean<4>>;

TYPED_TEST_SUITE(GroupTest, Groups, testing::GroupNames);

TYPED_TEST(GroupTest, ExpMatchesMatrixExponentialSeries) {
  using G = TypeParam;
  for (double theta : AngleSweep()) {
    const auto xi = this->Sample(theta);
    EXPECT_LT(RelativeError(ToMatrix<G>(G::Exp(xi)), testing::ReferenceExp<G>(xi)), kAccuracy)
        << "theta = " << theta;
  }
}

TYPED_TEST(GroupTest, LogInvertsExp) {
  using G = TypeParam;
  for (double theta : AngleSweep()) {
    if (theta == M_PI) continue;  // Log(Exp(xi)) = xi only for theta < pi; see next test.
    const auto xi = this->Sample(theta);
    const auto back = G::Log(G::Exp(xi));
    EXPECT_LT((back - xi).norm(), 1e-13 * (1.0 + xi.norm())) << "theta = " << theta;
  }
}

TYPED_TEST(GroupTest, ExpInvertsLogIncludingNearPi) {
  using G = TypeParam;
  for (double theta : AngleSweep()) {
    const auto x = G::Exp(this->Sample(theta));
    const auto back = G::Exp(G::Log(x));
    EXPECT_LT((ToMatrix<G>(back) - ToMatrix<G>(x)).norm(), 1e-13 * (1.0 + ToMatrix<G>(x).norm()))
        << "theta = " << theta;
  }
  for (int trial = 0; trial < 200; ++trial) {
    const auto x = G::Random(this->rng_);
    EXPECT_LT((ToMatrix<G>(G::Exp(G::Log(x))) - ToMatrix<G>(x)).norm(), 1e-12);
  }
}

TYPED_TEST(GroupTest, HatVeeRoundTrip) {
  using G = TypeParam;
  const auto xi = this->Sample(0.7);
  EXPECT_EQ(G::Vee(G::Hat(xi)), xi);
}

TYPED_TEST(GroupTest, InverseComposeIdentity) {
  using G = TypeParam;
  const auto x = G::Random(this->rng_);
  const auto y = G::Random(this->rng_);
  EXPECT_LT((ToMatrix<G>(G::Compose(x, G::Inverse(x))) - ToMatrix<G>(G::Identity())).norm(), 1e-14);
  EXPECT_LT((ToMatrix<G>(G::Compose(x, y)) - ToMatrix<G>(x) * ToMatrix<G>(y)).norm(), 1e-14);
  EXPECT_LT((G::Minus(G::Plus(x, G::Log(y)), x) - G::Log(y)).norm(), 1e-12);
}

// SE2::Compose multiplies only what does not vanish, in the matrix product's
// order: for any matrices with last rows (0, 0, 1) it is a * b to the bit.
TEST(SE2Test, ComposeIsTheMatrixProductToTheBit) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 1000; ++trial) {
    SE2::Element a = SE2::Random(rng);
    SE2::Element b = SE2::Random(rng);
    if (trial % 2 == 1) {  // not rotations: every entry above the last rows drawn
      for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 3; ++j) {
          a(i, j) = normal(rng);
          b(i, j) = normal(rng);
        }
      }
    }
    const SE2::Element product = a * b;
    EXPECT_TRUE(SE2::Compose(a, b) == product) << "trial " << trial;
  }
}

TYPED_TEST(GroupTest, JacobiansMatchSeriesReferences) {
  using G = TypeParam;
  for (double theta : AngleSweep()) {
    const auto xi = this->Sample(theta);
    EXPECT_LT(RelativeError(G::Jr(xi), testing::ReferenceJr<G>(xi)), kAccuracy)
        << "Jr, theta = " << theta;
    EXPECT_LT(RelativeError(G::Jl(xi), testing::ReferenceJl<G>(xi)), kAccuracy)
        << "Jl, theta = " << theta;
    EXPECT_LT(RelativeError(G::JrInv(xi), testing::ReferenceJrInv<G>(xi)), kAccuracy)
        << "JrInv, theta = " << theta;
    EXPECT_LT(RelativeError(G::JlInv(xi), testing::ReferenceJlInv<G>(xi)), kAccuracy)
        << "JlInv, theta = " << theta;
  }
}

TYPED_TEST(GroupTest, JacobianIdentities) {
  using G = TypeParam;
  for (double theta : AngleSweep()) {
    const auto xi = this->Sample(theta);
    const auto eye = G::Jacobian::Identity(xi.size(), xi.size());
    EXPECT_LT((G::Jr(xi) * G::JrInv(xi) - eye).norm(), 1e-13) << "theta = " << theta;
    EXPECT_LT((G::Jl(xi) * G::JlInv(xi) - eye).norm(), 1e-13) << "theta = " << theta;
    // Ad(Exp(xi)) = Jl(xi) Jr(xi)^-1.
    EXPECT_LT(RelativeError(G::Adjoint(G::Exp(xi)), G::Jl(xi) * G::JrInv(xi)), 1e-13)
        << "theta = " << theta;
  }
}

TYPED_TEST(GroupTest, AdjointConjugatesExp) {
  using G = TypeParam;
  for (int trial = 0; trial < 50; ++trial) {
    const auto x = G::Random(this->rng_);
    const auto xi = this->Sample(0.1 + 0.05 * trial);
    const Eigen::MatrixXd lhs =
        ToMatrix<G>(x) * ToMatrix<G>(G::Exp(xi)) * ToMatrix<G>(G::Inverse(x));
    const typename G::Tangent ad_xi = G::Adjoint(x) * xi;
    EXPECT_LT((lhs - ToMatrix<G>(G::Exp(ad_xi))).norm(), 1e-12);
    // And Ad(X) Hat(xi) Ad(X)^-1 as matrices: X Hat(xi) X^-1 = Hat(Ad xi).
    if constexpr (!G::kIsVectorSpace) {
      EXPECT_LT((x * G::Hat(xi) * G::Inverse(x) - G::Hat(ad_xi)).norm(), 1e-12);
    }
  }
}

TYPED_TEST(GroupTest, JacobiansMatchCentralDifferences) {
  using G = TypeParam;
  using Vec = typename G::Tangent;
  for (double theta : AngleSweep()) {
    // Past pi, Log wraps: perturbations at pi itself have no derivative.
    const double angle = std::min(theta, M_PI - 1e-4);
    const Vec xi = this->Sample(angle);
    const auto x = G::Exp(xi);
    // Jr: Exp(xi + d) = Exp(xi) Exp(Jr d).
    const auto jr = CentralDifference(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return G::Minus(G::Exp(xi + Vec(d)), x);
        },
        Eigen::VectorXd::Zero(xi.size()), kStep);
    EXPECT_LT(RelativeError(G::Jr(xi), jr), kNumericTolerance) << "Jr, theta = " << theta;
    // Jl: Exp(xi + d) = Exp(Jl d) Exp(xi).
    const auto jl = CentralDifference(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return G::Log(G::Compose(G::Exp(xi + Vec(d)), G::Inverse(x)));
        },
        Eigen::VectorXd::Zero(xi.size()), kStep);
    EXPECT_LT(RelativeError(G::Jl(xi), jl), kNumericTolerance) << "Jl, theta = " << theta;
    // JrInv: Log(X Exp(d)) = xi + JrInv d.
    const auto jr_inv = CentralDifference(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return G::Log(G::Plus(x, Vec(d))); },
        Eigen::VectorXd::Zero(xi.size()), kStep);
    EXPECT_LT(RelativeError(G::JrInv(xi), jr_inv), kNumericTolerance) << "JrInv, theta = " << theta;
    // JlInv: Log(Exp(d) X) = xi + JlInv d.
    const auto jl_inv = CentralDifference(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return G::Log(G::Compose(G::Exp(Vec(d)), x));
        },
        Eigen::VectorXd::Zero(xi.size()), kStep);
    EXPECT_LT(RelativeError(G::JlInv(xi), jl_inv), kNumericTolerance) << "JlInv, theta = " << theta;
    // Adjoint: X Exp(d) X^-1 = Exp(Ad d).
    const auto ad = CentralDifference(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return G::Log(G::Compose(G::Plus(x, Vec(d)), G::Inverse(x)));
        },
        Eigen::VectorXd::Zero(xi.size()), kStep);
    EXPECT_LT(RelativeError(G::Adjoint(x), ad), kNumericTolerance) << "Ad, theta = " << theta;
  }
}

TYPED_TEST(GroupTest, ProjectRestoresAPerturbedElement) {
  using G = TypeParam;
  const auto x = G::Random(this->rng_);
  auto noisy = x;
  std::normal_distribution<double> normal(0.0, 1e-6);
  for (int i = 0; i < noisy.size(); ++i) noisy.data()[i] += normal(this->rng_);
  const auto projected = G::Project(noisy);
  // On the group again: Exp(Log(P)) = P to rounding, and close to x.
  EXPECT_LT((ToMatrix<G>(G::Exp(G::Log(projected))) - ToMatrix<G>(projected)).norm(), 1e-13);
  EXPECT_LT((ToMatrix<G>(projected) - ToMatrix<G>(x)).norm(), 1e-5);
  if constexpr (!G::kIsVectorSpace) {
    const int n = std::is_same_v<G, SO2> || std::is_same_v<G, SE2> ? 2 : 3;
    const Eigen::MatrixXd rot = projected.topLeftCorner(n, n);
    const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(rot.rows(), rot.cols());
    EXPECT_LT((rot.transpose() * rot - eye).norm(), 1e-14);
    EXPECT_NEAR(rot.determinant(), 1.0, 1e-14);
  }
}

}  // namespace
}  // namespace dclipse::lie
