// MLG fusion and the shared-state bookkeeping.
#include "consensus/fusion.h"

#include <iostream>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "consensus/comm_graph.h"
#include "consensus/shared_state.h"
#include "lie/lie.h"

namespace dclipse::consensus {
namespace {

using ::testing::ElementsAre;

Eigen::MatrixXd RandomSpd(int n, std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = normal(rng);
  return scale * (a * a.transpose() / n + 0.2 * Eigen::MatrixXd::Identity(n, n));
}

filters::Belief EuclideanBelief(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  filters::Belief belief;
  belief.mean.Add<lie::EuclideanX>({1, 0}, mean.head(2));
  belief.mean.Add<lie::EuclideanX>({2, 0}, mean.tail(mean.size() - 2));
  belief.covariance = covariance;
  return belief;
}

// With vector blocks, fusion is the information-form product of Gaussians.
TEST(FusionTest, EuclideanBeliefsFuseToTheGaussianProduct) {
  std::mt19937_64 rng(1);
  const Eigen::VectorXd a = Eigen::VectorXd::Random(5), b = Eigen::VectorXd::Random(5);
  const Eigen::MatrixXd pa = RandomSpd(5, rng, 1.0), pb = RandomSpd(5, rng, 2.0);
  const FusionResult result = FuseBeliefs({EuclideanBelief(a, pa), EuclideanBelief(b, pb)});
  const Eigen::MatrixXd information = pa.inverse() + pb.inverse();
  const Eigen::MatrixXd p = information.inverse();
  const Eigen::VectorXd x = p * (pa.inverse() * a + pb.inverse() * b);
  EXPECT_LT((result.fused.covariance - p).norm(), 1e-12);
  Eigen::VectorXd fused(5);
  fused << result.fused.mean.Get<lie::EuclideanX>({1, 0}),
      result.fused.mean.Get<lie::EuclideanX>({2, 0});
  EXPECT_LT((fused - x).norm(), 1e-12);
  EXPECT_TRUE(result.converged);
}

filters::Belief Se2Belief(const std::vector<lie::SE2::Element>& poses, const Eigen::MatrixXd& p) {
  filters::Belief belief;
  for (size_t k = 0; k < poses.size(); ++k)
    belief.mean.Add<lie::SE2>({static_cast<int>(k) + 1, 0}, poses[k]);
  belief.covariance = p;
  return belief;
}

// On SE(2): the solution is a stationary point of the fused cost (the
// weighted residuals sum to zero), P* is the inverse of the Gauss-Newton
// information there, and the answer does not depend on the beliefs' order
// beyond the solver tolerance.
TEST(FusionTest, Se2FusionIsStationaryAndOrderIndependent) {
  std::mt19937_64 rng(2);
  const std::vector<lie::SE2::Element> a = {lie::SE2::Make(0.3, Eigen::Vector2d(1, 2)),
                                            lie::SE2::Make(3.0, Eigen::Vector2d(-4, 0.5))};
  std::vector<lie::SE2::Element> b;
  for (const auto& x : a) b.push_back(x * lie::SE2::Exp(Eigen::Vector3d(0.2, -0.3, 0.25)));
  const Eigen::MatrixXd pa = RandomSpd(6, rng, 0.05), pb = RandomSpd(6, rng, 0.08);
  const filters::Belief belief_a = Se2Belief(a, pa), belief_b = Se2Belief(b, pb);
  const FusionResult ab = FuseBeliefs({belief_a, belief_b});
  const FusionResult ba = FuseBeliefs({belief_b, belief_a});
  EXPECT_LT(ab.fused.mean.Minus(ba.fused.mean).norm(), 1e-9);
  EXPECT_LT((ab.fused.covariance - ba.fused.covariance).norm(), 1e-9);
  // Stationarity: sum_n G_n^T P_n^-1 r_n = 0 with r_n = X* (-) X_n.
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(6);
  Eigen::MatrixXd information = Eigen::MatrixXd::Zero(6, 6);
  for (const filters::Belief* n : {&belief_a, &belief_b}) {
    const Eigen::VectorXd r = ab.fused.mean.Minus(n->mean);
    const Eigen::MatrixXd g = n->mean.JrInv(r);
    gradient += g.transpose() * n->covariance.inverse() * r;
    information += g.transpose() * n->covariance.inverse() * g;
  }
  EXPECT_LT(gradient.norm(), 1e-9 * information.norm());
  EXPECT_LT((ab.fused.covariance - information.inverse()).norm(), 1e-10);
  // The fused belief lies between the two: smaller covariance than either.
  EXPECT_LT(ab.fused.covariance.trace(), std::min(pa.trace(), pb.trace()));
}

// Three beliefs over an SE(2), an SE(3) and a vector block, with joint
// covariances: P* is the inverse Gauss-Newton information at X*,
// (sum_n G_n^T P_n^-1 G_n)^-1 with G_n = JrInv(X* (-) X_hat_n), blocks
// and cross-covariances alike, and exactly symmetric.
TEST(FusionTest, FusedCovarianceIsTheInverseInformationAtTheSolution) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  lie::CompositeState center;
  center.Add<lie::SE2>({1, 0}, lie::SE2::Make(0.4, Eigen::Vector2d(1.0, -2.0)));
  center.Add<lie::SE3>({2, 0}, lie::SE3::Random(rng));
  center.Add<lie::EuclideanX>({2, 1}, Eigen::Vector2d(0.3, -0.1));
  std::vector<filters::Belief> beliefs;
  for (double scale : {0.02, 0.05, 0.03}) {
    Eigen::VectorXd offset(center.Dim());
    for (int i = 0; i < offset.size(); ++i) offset(i) = 0.1 * normal(rng);
    beliefs.push_back({center.Plus(offset), RandomSpd(center.Dim(), rng, scale)});
  }
  const FusionResult result = FuseBeliefs(beliefs);
  ASSERT_TRUE(result.converged);
  const lie::CompositeState& x = result.fused.mean;
  Eigen::MatrixXd information = Eigen::MatrixXd::Zero(x.Dim(), x.Dim());
  for (const filters::Belief& belief : beliefs) {
    const Eigen::MatrixXd g = belief.mean.JrInv(x.Minus(belief.mean));
    information += g.transpose() * belief.covariance.inverse() * g;
  }
  const Eigen::MatrixXd expected = information.inverse();
  const Eigen::MatrixXd& p = result.fused.covariance;
  EXPECT_LT((p - expected).norm(), 1e-12 * expected.norm());
  EXPECT_GT(expected.block(0, 3, 3, 6).norm(), 1e-2 * expected.block(0, 0, 3, 3).norm());
  EXPECT_EQ(p, p.transpose());
}

FusionOptions WithSolver(FusionSolver solver) {
  FusionOptions options;
  options.solver = solver;
  return options;
}

TEST(FusionTest, OneBeliefIsItsOwnFusion) {
  std::mt19937_64 rng(3);
  const filters::Belief a =
      Se2Belief({lie::SE2::Make(1.0, Eigen::Vector2d(2, 3))}, RandomSpd(3, rng, 0.1));
  for (FusionSolver solver : {FusionSolver::kDirect, FusionSolver::kCeres}) {
    const FusionResult result = FuseBeliefs({a}, WithSolver(solver));
    EXPECT_LT(result.fused.mean.Minus(a.mean).norm(), 1e-14);
    EXPECT_LT((result.fused.covariance - a.covariance).norm(), 1e-12);
    EXPECT_TRUE(result.converged);
  }
}

TEST(FusionTest, RejectsBadBeliefs) {
  std::mt19937_64 rng(4);
  const filters::Belief a = Se2Belief({lie::SE2::Identity()}, RandomSpd(3, rng, 0.1));
  filters::Belief other_blocks = a;
  other_blocks.mean = lie::CompositeState();
  other_blocks.mean.Add<lie::SE2>({7, 0}, lie::SE2::Identity());
  filters::Belief indefinite = a;
  indefinite.covariance(0, 0) = -1.0;
  for (FusionSolver solver : {FusionSolver::kDirect, FusionSolver::kCeres}) {
    const FusionOptions options = WithSolver(solver);
    EXPECT_THROW(FuseBeliefs({}, options), std::invalid_argument);
    EXPECT_THROW(FuseBeliefs({a, other_blocks}, options), std::invalid_argument);
    EXPECT_THROW(FuseBeliefs({a, indefinite}, options), std::invalid_argument);
  }
}

// A random state of `blocks` blocks cycling through SE2, SE3, SE23 and a
// 3-vector, starting at kind `first`.
lie::CompositeState RandomState(int blocks, int first, std::mt19937_64& rng) {
  lie::CompositeState state;
  for (int b = 0; b < blocks; ++b) {
    const lie::BlockKey key{b + 1, 0};
    switch ((first + b) % 4) {
      case 0:
        state.Add<lie::SE2>(key, lie::SE2::Random(rng));
        break;
      case 1:
        state.Add<lie::SE3>(key, lie::SE3::Random(rng));
        break;
      case 2:
        state.Add<lie::SE23>(key, lie::SE23::Random(rng));
        break;
      default:
        state.Add<lie::EuclideanX>(key, lie::EuclideanX::Random(rng, 3));
    }
  }
  return state;
}

// A tangent offset of scale `spread`; with `near_pi`, every block's
// rotation part turned by 3.1 rad about a random axis in addition.
Eigen::VectorXd RandomOffset(const lie::CompositeState& state, double spread, bool near_pi,
                             std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd offset(state.Dim());
  for (int i = 0; i < offset.size(); ++i) offset(i) = spread * normal(rng);
  if (!near_pi) return offset;
  for (const lie::CompositeState::Block& block : state.blocks()) {
    const lie::GroupKind kind = lie::KindOf(block.value);
    if (kind == lie::GroupKind::kSE2) offset(block.offset) = 3.1;
    if (kind == lie::GroupKind::kSE3 || kind == lie::GroupKind::kSE23) {
      const Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
      offset.segment<3>(block.offset) = 3.1 * axis.normalized();
    }
  }
  return offset;
}

// The direct solver is the Ceres path without a trust region (fusion.h),
// over random layouts of SE2, SE3, SE23 and vector blocks, 2 and 3 beliefs,
// small and large disagreements and rotations near pi. Both stop where a
// Gauss-Newton step no longer lowers the cost in floating point; there the
// Newton decrement |g|_{H^-1} is up to 3e-7 (in fused standard deviations)
// on the hardest of these problems and at rounding on near-linear ones, so
// X* agree to 1e-6 in the fused metric |X_d (-) X_c|_H, P* to 1e-7
// relative (measured: 3e-8 and 1.2e-8; on near-linear problems where Ceres
// takes more, smaller steps at the cost's resolution, up to 7e-9), and to
// rounding (1e-12) where both take the same steps.
TEST(FusionTest, DirectSolverEqualsTheCeresPath) {
  std::mt19937_64 rng(11);
  const FusionOptions ceres = WithSolver(FusionSolver::kCeres);
  int cases = 0, compared = 0, same_steps = 0;
  for (int num_beliefs : {2, 3}) {
    for (int blocks : {1, 2, 3, 4}) {
      for (double spread : {1e-3, 0.05, 0.5}) {
        for (bool near_pi : {false, true}) {
          for (int repeat = 0; repeat < 3; ++repeat, ++cases) {
            const lie::CompositeState center = RandomState(blocks, cases, rng);
            std::vector<filters::Belief> beliefs;
            for (int n = 0; n < num_beliefs; ++n) {
              const bool turned = near_pi && n == 1;
              beliefs.push_back({center.Plus(RandomOffset(center, spread, turned, rng)),
                                 RandomSpd(center.Dim(), rng, 0.01 * (n + 1))});
            }
            const FusionResult direct = FuseBeliefs(beliefs);
            const FusionResult general = FuseBeliefs(beliefs, ceres);
            // Far problems that Ceres does not solve within its 50
            // iterations are no reference (the direct path solves some).
            if (!general.converged) continue;
            ASSERT_TRUE(direct.converged) << "case " << cases;
            ++compared;
            const Eigen::VectorXd dx = direct.fused.mean.Minus(general.fused.mean);
            const Eigen::MatrixXd& p = general.fused.covariance;
            const double x_error = std::sqrt(dx.dot(p.ldlt().solve(dx)));
            const double p_error = (direct.fused.covariance - p).norm() / p.norm();
            EXPECT_LT(x_error, 1e-6) << "case " << cases;
            EXPECT_LT(p_error, 1e-7) << "case " << cases;
            // Where both take the same Gauss-Newton steps (as many, and
            // Ceres rejecting none: the trust region never binding), they
            // agree to rounding. An equal count alone is no proof: Ceres
            // may have spent one iteration on a rejected step.
            if (direct.iterations == general.iterations && general.rejected_steps == 0) {
              ++same_steps;
              EXPECT_LT(x_error, 1e-12) << "case " << cases;
              EXPECT_LT(p_error, 1e-12) << "case " << cases;
            }
          }
        }
      }
    }
  }
  std::cout << compared << " of " << cases << " cases compared, " << same_steps
            << " with the same steps\n";
  EXPECT_GT(compared, cases * 9 / 10);
  EXPECT_GT(same_steps, compared / 5);
}

// The paper's Fig. 1 (S2): robot 1's full state is 1-4 and robot 2's 1, 2, 4,
// so their shared state is (1, 2, 4) and robot 1's unique state robot 3.
TEST(SharedStateTest, PartitionsTheFullStateAsThePaper) {
  const CommGraph graph(4, {{1, 2}, {1, 3}, {1, 4}, {2, 4}, {3, 4}});
  const std::vector<int> shared = Intersect(graph.FullState(1), graph.FullState(2));
  EXPECT_THAT(shared, ElementsAre(1, 2, 4));
  lie::CompositeState full;
  for (int r : graph.FullState(1)) full.Add<lie::SE2>({r, 0}, lie::SE2::Identity());
  const Partition partition = MakePartition(full, shared);
  EXPECT_THAT(partition.shared_indices, ElementsAre(0, 1, 2, 3, 4, 5, 9, 10, 11));
  EXPECT_THAT(partition.unique_indices, ElementsAre(6, 7, 8));
  ASSERT_EQ(partition.unique_keys.size(), 1u);
  EXPECT_EQ(partition.unique_keys[0].robot, 3);
  // A listener's overlap: robot 3 (full state 1, 3, 4) with the exchange (1, 2).
  EXPECT_THAT(Intersect(graph.FullState(3), shared), ElementsAre(1, 4));
  EXPECT_THROW(MakePartition(full, {5}), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::consensus
