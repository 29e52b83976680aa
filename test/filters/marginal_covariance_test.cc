// The factor graph's sparse marginal covariances (a selected inversion of
// J^T J, filters/selected_inversion.h) against ceres::Covariance, the
// reference, on chains of SE(2) and SE_2(3) poses with relative-motion,
// range, position and prior factors: one variable's block, joint blocks of
// sets across robots and times (on and off the factor's pattern), and the
// cases where no covariance is defined.
#include <algorithm>
#include <iomanip>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>

#include <Eigen/Core>

#include "factors/altitude.h"
#include "factors/bias_random_walk.h"
#include "factors/ceres_cost.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "factors/prior.h"
#include "factors/range_to_anchor.h"
#include "factors/relative_motion.h"
#include "filters/factor_graph.h"
#include "lie/ceres_manifold.h"
#include "test/filters/linear_factor.h"

namespace dclipse::filters {
namespace {

using lie::BlockKey;
using lie::GroupValue;
using testing::RandomMatrix;
using testing::RandomSpd;
using Sets = std::vector<std::vector<BlockKey>>;

struct Problem {
  std::map<BlockKey, lie::BlockValue> values;
  std::vector<std::shared_ptr<const factors::Factor>> factors;

  template <class F, class... Args>
  void Add(Args&&... args) {
    factors.push_back(std::make_shared<F>(std::forward<Args>(args)...));
  }
};

FactorGraph& Build(const Problem& problem, FactorGraph& graph) {
  for (const auto& [key, value] : problem.values) graph.AddVariable(key, value);
  for (const auto& factor : problem.factors) graph.AddFactor(factor);
  return graph;
}

std::optional<std::vector<Eigen::MatrixXd>> Ours(const Problem& problem, const Sets& sets,
                                                 LinearAlgebra algebra = LinearAlgebra::kSparse) {
  FactorGraph graph;
  SolveOptions options;
  options.linear_algebra = algebra;
  return Build(problem, graph).MarginalCovariances(sets, options);
}

// ceres::Covariance's joint covariance of each set, in the tangent spaces,
// over a problem of its own on copies of the values; empty where it reports
// no covariance.
std::optional<std::vector<Eigen::MatrixXd>> Reference(const Problem& problem, const Sets& sets,
                                                      ceres::CovarianceAlgorithmType algorithm) {
  std::map<BlockKey, lie::BlockValue> values = problem.values;
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds;
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  for (const auto& factor : problem.factors) {
    std::vector<double*> blocks;
    for (const factors::BlockSpec& spec : factor->blocks()) {
      lie::BlockValue& value = values.at(spec.key);
      blocks.push_back(lie::MutableAmbientData(value));
      if (ceres_problem.HasParameterBlock(blocks.back())) continue;
      manifolds.push_back(lie::MakeManifold(lie::KindOf(value), lie::TangentDim(value)));
      ceres_problem.AddParameterBlock(blocks.back(), lie::AmbientSize(value),
                                      manifolds.back().get());
    }
    ceres_problem.AddResidualBlock(new factors::FactorCostFunction(factor), nullptr, blocks);
  }
  std::vector<std::pair<const double*, const double*>> pairs;
  std::set<std::pair<BlockKey, BlockKey>> requested;
  for (const std::vector<BlockKey>& set : sets) {
    for (const BlockKey& a : set) {
      for (const BlockKey& b : set) {
        if (requested.count({b, a}) > 0 || !requested.insert({a, b}).second) continue;
        pairs.emplace_back(lie::AmbientData(values.at(a)), lie::AmbientData(values.at(b)));
      }
    }
  }
  ceres::Covariance::Options options;
  options.algorithm_type = algorithm;
  ceres::Covariance covariance(options);
  if (!covariance.Compute(pairs, &ceres_problem)) return std::nullopt;
  std::vector<Eigen::MatrixXd> out;
  for (const std::vector<BlockKey>& set : sets) {
    int dim = 0;
    for (const BlockKey& key : set) dim += lie::TangentDim(values.at(key));
    Eigen::MatrixXd& joint = out.emplace_back(dim, dim);
    for (int i = 0, row = 0; i < static_cast<int>(set.size()); ++i) {
      const int rows = lie::TangentDim(values.at(set[i]));
      for (int j = 0, col = 0; j < static_cast<int>(set.size()); ++j) {
        const int cols = lie::TangentDim(values.at(set[j]));
        lie::RowMajorMatrix block(rows, cols);
        covariance.GetCovarianceBlockInTangentSpace(
            lie::AmbientData(values.at(set[i])), lie::AmbientData(values.at(set[j])), block.data());
        joint.block(row, col, rows, cols) = block;
        col += cols;
      }
      row += rows;
    }
  }
  return out;
}

// max over the sets of |got - want|_F / |want|_F.
double MaxRelativeDifference(const std::vector<Eigen::MatrixXd>& got,
                             const std::vector<Eigen::MatrixXd>& want) {
  EXPECT_EQ(got.size(), want.size());
  double worst = 0.0;
  for (size_t i = 0; i < got.size() && i < want.size(); ++i) {
    EXPECT_EQ(got[i].rows(), want[i].rows());
    if (got[i].rows() != want[i].rows()) return 1.0;
    worst = std::max(worst, (got[i] - want[i]).norm() / want[i].norm());
  }
  return worst;
}

// Ours (sparse and dense) against both of ceres::Covariance's algorithms;
// returns the sparse path's largest relative difference.
double ExpectMatchesCeres(const Problem& problem, const Sets& sets) {
  const auto sparse = Ours(problem, sets);
  const auto dense = Ours(problem, sets, LinearAlgebra::kDense);
  EXPECT_TRUE(sparse.has_value());
  EXPECT_TRUE(dense.has_value());
  if (!sparse || !dense) return 1.0;
  double worst = 0.0;
  for (const auto algorithm : {ceres::DENSE_SVD, ceres::SPARSE_QR}) {
    SCOPED_TRACE(ceres::CovarianceAlgorithmTypeToString(algorithm));
    const auto reference = Reference(problem, sets, algorithm);
    EXPECT_TRUE(reference.has_value());
    if (!reference) return 1.0;
    worst = std::max(worst, MaxRelativeDifference(*sparse, *reference));
    EXPECT_LT(MaxRelativeDifference(*dense, *reference), 1e-9);
  }
  EXPECT_LT(worst, 1e-9);
  for (const Eigen::MatrixXd& sigma : *sparse) {
    EXPECT_LT((sigma - sigma.transpose()).norm(), 1e-14 * sigma.norm());
  }
  return worst;
}

// Records the largest relative difference (in the test's XML output).
void RecordDifference(double difference) {
  std::ostringstream text;
  text << std::scientific << std::setprecision(2) << difference;
  ::testing::Test::RecordProperty("max_relative_difference", text.str());
}

lie::SE2::Element Se2(double phi, double x, double y) {
  return lie::SE2::Exp(Eigen::Vector3d(phi, x, y));
}

// Robots 1..num_robots, each a chain of `steps` SE(2) poses joined by
// relative motions; with `anchored`, a prior on each first pose, GPS on
// robot 1 and anchor ranges on robot 2 (if any); inter-robot ranges every third step.
Problem Se2Chains(int num_robots, int steps, bool anchored, std::mt19937& rng) {
  Problem problem;
  std::normal_distribution<double> normal;
  for (int r = 1; r <= num_robots; ++r) {
    for (int k = 0; k < steps; ++k) {
      problem.values[{r, 0, k}] = GroupValue<lie::SE2>{Se2(0.1 * k + normal(rng), 0.5 * k, r)};
    }
    if (anchored) {
      problem.Add<factors::Prior>(
          factors::Prior::OnBlock<lie::SE2>({r, 0, 0}, Se2(0.0, 0.0, r), 0.01 * RandomSpd(3, rng)));
    }
    for (int k = 0; k + 1 < steps; ++k) {
      factors::Se2Rmi rmi;
      rmi.delta = Se2(0.1, 0.5, 0.0);
      rmi.covariance = 1e-3 * RandomSpd(3, rng);
      rmi.duration = 0.1;
      problem.Add<factors::RelativeMotion>(BlockKey{r, 0, k}, BlockKey{r, 0, k + 1}, rmi);
    }
  }
  for (int k = 0; k < steps; ++k) {
    for (int r = 2; r <= num_robots && k % 3 == 0; ++r) {
      problem.Add<factors::InterRobotRange<lie::SE2>>(BlockKey{1, 0, k}, BlockKey{r, 0, k}, 1.0,
                                                      0.01, Eigen::Vector2d(0.2, 0.1),
                                                      Eigen::Vector2d(-0.1, 0.05));
    }
    if (anchored && k % 5 == 0) {
      problem.Add<factors::GlobalPosition<lie::SE2>>(
          BlockKey{1, 0, k}, Eigen::Vector2d(0.5 * k, 1.0), 0.01 * RandomSpd(2, rng));
    }
    if (anchored && num_robots >= 2 && k % 4 == 1) {
      problem.Add<factors::RangeToAnchor<lie::SE2>>(BlockKey{2, 0, k}, 3.0,
                                                    Eigen::Vector2d(3.0, -1.0), 0.01);
    }
  }
  return problem;
}

// Every variable alone; the robots' poses at each step together; sets that
// pair variables no factor links (far apart in time, across robots), in
// either order.
Sets Se2Sets(int num_robots, int steps) {
  Sets sets;
  for (int r = 1; r <= num_robots; ++r) {
    for (int k = 0; k < steps; ++k) sets.push_back({{r, 0, k}});
  }
  for (int k = 0; k < steps; ++k) {
    std::vector<BlockKey>& at_k = sets.emplace_back();
    for (int r = num_robots; r >= 1; --r) at_k.push_back({r, 0, k});
  }
  sets.push_back({{1, 0, 0}, {num_robots, 0, steps - 1}, {1, 0, steps / 2}});
  sets.push_back({{num_robots, 0, steps - 1}, {1, 0, 1}});
  return sets;
}

TEST(MarginalCovarianceTest, Se2ChainsMatchCeres) {
  std::mt19937 rng(11);
  double worst = 0.0;
  for (const int num_robots : {1, 3}) {
    SCOPED_TRACE(num_robots);
    constexpr int kSteps = 25;
    worst = std::max(worst, ExpectMatchesCeres(Se2Chains(num_robots, kSteps, true, rng),
                                               Se2Sets(num_robots, kSteps)));
  }
  RecordDifference(worst);
}

// Robots 1 and 2, each a chain of SE_2(3) poses (part 0) and IMU biases
// (part 1) joined by IMU relative motions and bias random walks, a prior on
// the first pose and bias, GPS on robot 1, anchor ranges and an altimeter
// (its bias part 2) on robot 2, and inter-robot ranges.
Problem Se23Chains(int steps, std::mt19937& rng) {
  Problem problem;
  problem.values[{2, 2, 0}] = GroupValue<lie::EuclideanX>{Eigen::VectorXd::Constant(1, 0.1)};
  for (int r = 1; r <= 2; ++r) {
    for (int k = 0; k < steps; ++k) {
      problem.values[{r, 0, k}] = GroupValue<lie::SE23>{lie::SE23::Random(rng)};
      problem.values[{r, 1, k}] =
          GroupValue<lie::EuclideanX>{Eigen::VectorXd(0.01 * RandomMatrix(6, 1, rng))};
    }
    lie::CompositeState first;
    first.AddValue({r, 0, 0}, problem.values.at({r, 0, 0}));
    first.AddValue({r, 1, 0}, problem.values.at({r, 1, 0}));
    problem.Add<factors::Prior>(first, 0.01 * RandomSpd(15, rng));
    for (int k = 0; k + 1 < steps; ++k) {
      factors::ImuRmi rmi;
      rmi.delta = lie::SE23::Random(rng);
      rmi.covariance = 1e-3 * RandomSpd(15, rng);
      rmi.bias_jacobian = RandomMatrix(9, 6, rng);
      rmi.duration = 0.2;
      problem.Add<factors::ImuRelativeMotion>(BlockKey{r, 0, k}, BlockKey{r, 1, k},
                                              BlockKey{r, 0, k + 1}, rmi);
      problem.Add<factors::BiasRandomWalk>(BlockKey{r, 1, k}, BlockKey{r, 1, k + 1},
                                           1e-4 * RandomSpd(6, rng));
    }
  }
  for (int k = 0; k < steps; ++k) {
    problem.Add<factors::InterRobotRange<lie::SE23>>(BlockKey{1, 0, k}, BlockKey{2, 0, k}, 2.0,
                                                     0.01);
    problem.Add<factors::GlobalPosition<lie::SE23>>(
        BlockKey{1, 0, k}, Eigen::Vector3d(1.0, 2.0, 3.0), 0.01 * RandomSpd(3, rng));
    problem.Add<factors::RangeToAnchor<lie::SE23>>(BlockKey{2, 0, k}, 3.0,
                                                   Eigen::Vector3d(1.0, 2.0, 0.0), 0.01);
    problem.Add<factors::AltitudeWithBias<lie::SE23>>(BlockKey{2, 0, k}, BlockKey{2, 2, 0}, 1.5,
                                                      0.04);
  }
  return problem;
}

TEST(MarginalCovarianceTest, Se23ChainsWithBiasesMatchCeres) {
  std::mt19937 rng(12);
  constexpr int kSteps = 8;
  Sets sets;
  for (int k = 0; k < kSteps; ++k) {
    sets.push_back({{1, 0, k}});
    sets.push_back({{2, 1, k}});
    sets.push_back({{1, 0, k}, {1, 1, k}});               // a pose and its bias
    sets.push_back({{2, 0, k}, {1, 0, k}});               // the robots at one time
    sets.push_back({{2, 1, k}, {1, 1, kSteps - 1 - k}});  // linked by no factor
  }
  sets.push_back({{1, 0, 0}, {2, 0, kSteps - 1}, {1, 1, kSteps / 2}, {2, 2, 0}});
  RecordDifference(ExpectMatchesCeres(Se23Chains(kSteps, rng), sets));
}

// Without priors, GPS or anchors the chains can move and turn as a whole:
// J is rank-deficient, whatever the problem's size, and neither computes a
// covariance.
TEST(MarginalCovarianceTest, RankDeficientProblemsHaveNoCovariance) {
  std::mt19937 rng(13);
  const Problem free_chains = Se2Chains(3, 25, false, rng);
  const Sets sets = Se2Sets(3, 25);
  EXPECT_FALSE(Ours(free_chains, sets).has_value());
  EXPECT_FALSE(Ours(free_chains, sets, LinearAlgebra::kDense).has_value());
  EXPECT_FALSE(Reference(free_chains, sets, ceres::DENSE_SVD).has_value());
  EXPECT_FALSE(Reference(free_chains, sets, ceres::SPARSE_QR).has_value());
  EXPECT_FALSE(Ours(Se2Chains(1, 5000, false, rng), {{{1, 0, 0}}}).has_value());
  EXPECT_FALSE(Ours(Se2Chains(4, 1000, false, rng), {{{1, 0, 0}}}).has_value());

  // One pose that only a range constrains: its heading and one direction
  // of its position are free.
  Problem partly = Se2Chains(2, 10, true, rng);
  partly.values[{3, 0, 0}] = GroupValue<lie::SE2>{Se2(0.3, 1.0, 2.0)};
  partly.Add<factors::RangeToAnchor<lie::SE2>>(BlockKey{3, 0, 0}, 2.0, Eigen::Vector2d(0.0, 0.0),
                                               0.01);
  EXPECT_FALSE(Ours(partly, {{{1, 0, 3}}}).has_value());
  EXPECT_FALSE(Reference(partly, {{{1, 0, 3}}}, ceres::DENSE_SVD).has_value());
}

// A variable that no factor involves has no covariance; the others' are
// those of the problem without it.
TEST(MarginalCovarianceTest, AnUnconstrainedVariableHasNoCovarianceAndChangesNoOther) {
  std::mt19937 rng(14);
  const Problem problem = Se2Chains(2, 10, true, rng);
  Problem with_free = problem;
  with_free.values[{3, 0, 0}] = GroupValue<lie::SE2>{Se2(0.3, 1.0, 2.0)};
  EXPECT_FALSE(Ours(with_free, {{{3, 0, 0}}}).has_value());
  EXPECT_FALSE(Ours(with_free, {{{1, 0, 2}, {3, 0, 0}}}).has_value());
  const Sets sets = Se2Sets(2, 10);
  const auto got = Ours(with_free, sets);
  const auto want = Reference(problem, sets, ceres::DENSE_SVD);
  ASSERT_TRUE(got.has_value());
  ASSERT_TRUE(want.has_value());
  const double difference = MaxRelativeDifference(*got, *want);
  EXPECT_LT(difference, 1e-9);
  RecordDifference(difference);
}

}  // namespace
}  // namespace dclipse::filters
