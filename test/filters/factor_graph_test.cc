// The factor graph: its bad-input errors, its marginal covariances against
// the closed form of a linear-Gaussian problem, dropped factors, and factors
// moved to other blocks with Factor::Rekeyed.
#include "filters/factor_graph.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "factors/altitude.h"
#include "factors/bias_random_walk.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "factors/jacobian.h"
#include "factors/prior.h"
#include "factors/range_to_anchor.h"
#include "factors/relative_motion.h"
#include "test/filters/linear_factor.h"

namespace dclipse::filters {
namespace {

using lie::BlockKey;
using lie::EuclideanX;
using lie::GroupValue;
using ::testing::HasSubstr;
using testing::LinearFactor;
using testing::RandomMatrix;
using testing::RandomSpd;

// Runs f, which must throw std::invalid_argument saying each of `parts`.
template <class F>
void ExpectInvalidArgument(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    for (const std::string& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

lie::BlockValue Vector(const Eigen::VectorXd& x) { return GroupValue<EuclideanX>{x}; }

std::shared_ptr<LinearFactor> Linear(std::vector<BlockKey> keys, std::vector<int> sizes,
                                     std::mt19937& rng) {
  std::vector<Eigen::MatrixXd> h;
  for (int size : sizes) h.push_back(RandomMatrix(2, size, rng));
  return std::make_shared<LinearFactor>(std::move(keys), std::move(h), RandomMatrix(2, 1, rng),
                                        RandomSpd(2, rng));
}

TEST(FactorGraphTest, RejectsUnknownKeysMismatchedBlocksAndDuplicates) {
  std::mt19937 rng(1);
  FactorGraph graph;
  graph.AddVariable({1, 0, 2}, Vector(Eigen::Vector2d(0.5, 1.0)));
  ExpectInvalidArgument(
      [&] {
        graph.AddVariable({1, 0, 2}, Vector(Eigen::Vector2d::Zero()));
      },
      {"variable (robot 1, part 0, step 2) already exists"});
  ExpectInvalidArgument(
      [&] {
        graph.AddVariable({1, 0, 3}, Vector(Eigen::Vector2d(NAN, 0)));
      },
      {"(robot 1, part 0, step 3) is not finite"});
  // The same robot and part at another step is another variable.
  ExpectInvalidArgument(
      [&] {
        graph.AddFactor(Linear({{1, 0, 0}}, {2}, rng));
      },
      {"linear block 0 names (robot 1, part 0), which is not a variable"});
  ExpectInvalidArgument(
      [&] {
        graph.AddFactor(Linear({{1, 0, 2}}, {3}, rng));
      },
      {"linear block 0 is Euclidean of tangent size 3, variable (robot 1, part "
       "0, step 2) is Euclidean of tangent size 2"});
  ExpectInvalidArgument(
      [&] {
        graph.AddFactor(std::make_shared<factors::Prior>(factors::Prior::OnBlock<lie::SE2>(
            {1, 0, 2}, lie::SE2::Identity(), Eigen::Matrix3d::Identity())));
      },
      {"prior block 0 is SE2 of tangent size 3, variable (robot 1, part 0, step 2) is Euclidean"});
  ExpectInvalidArgument(
      [&] {
        graph.AddFactor(Linear({{1, 0, 2}, {1, 0, 2}}, {2, 2}, rng));
      },
      {"linear block 1 names (robot 1, part 0, step 2), as block 0 does"});
  ExpectInvalidArgument(
      [&] {
        graph.MarginalCovariances({{{1, 0, 5}}});
      },
      {"MarginalCovariances: no variable (robot 1, part 0, step 5)"});
  ExpectInvalidArgument(
      [&] {
        graph.MarginalCovariances({{{1, 0, 2}, {1, 0, 2}}});
      },
      {"(robot 1, part 0, step 2) is asked for twice"});
  ExpectInvalidArgument([&] { graph.Value({2, 0, 2}); }, {"Value: no variable (robot 2, part 0"});
  // A rejected factor left nothing behind: the one variable is unconstrained.
  EXPECT_FALSE(graph.MarginalCovariances({{{1, 0, 2}}}).has_value());
}

// r = sum_i H_i x_i - y over Euclidean blocks is linear-Gaussian: the
// covariance of the stacked blocks is (sum_f H_f^T R_f^-1 H_f)^-1 at any
// point, and each set's joint covariance is its submatrix.
TEST(FactorGraphTest, MarginalCovariancesOfALinearGaussianProblemAreTheClosedForm) {
  const std::vector<BlockKey> keys = {{1, 0, 0}, {1, 0, 1}, {2, 1, 0}};
  const std::vector<int> sizes = {2, 3, 1};
  const std::vector<int> offsets = {0, 2, 5};
  constexpr int kDim = 6;
  for (const LinearAlgebra algebra : {LinearAlgebra::kSparse, LinearAlgebra::kDense}) {
    std::mt19937 rng(2);
    FactorGraph graph;
    for (size_t i = 0; i < keys.size(); ++i) {
      graph.AddVariable(keys[i], Vector(RandomMatrix(sizes[i], 1, rng)));
    }
    Eigen::MatrixXd information = Eigen::MatrixXd::Zero(kDim, kDim);
    const auto add = [&](const std::vector<size_t>& blocks) {
      std::vector<Eigen::MatrixXd> h;
      std::vector<BlockKey> factor_keys;
      Eigen::MatrixXd stacked = Eigen::MatrixXd::Zero(2, kDim);
      for (size_t b : blocks) {
        h.push_back(RandomMatrix(2, sizes[b], rng));
        factor_keys.push_back(keys[b]);
        stacked.middleCols(offsets[b], sizes[b]) = h.back();
      }
      const Eigen::MatrixXd r = RandomSpd(2, rng);
      graph.AddFactor(std::make_shared<LinearFactor>(factor_keys, h, RandomMatrix(2, 1, rng), r));
      information += stacked.transpose() * r.inverse() * stacked;
    };
    add({0});
    add({0, 1});
    add({1, 2});
    add({2, 0});
    add({1});
    const Eigen::MatrixXd sigma = information.inverse();

    // All blocks, two in reverse order (off-diagonal blocks both ways), one
    // alone; the pairs the sets share are computed once.
    SolveOptions options;
    options.linear_algebra = algebra;
    const auto covariances =
        graph.MarginalCovariances({keys, {keys[2], keys[0]}, {keys[1]}}, options);
    ASSERT_TRUE(covariances.has_value());
    ASSERT_EQ(covariances->size(), 3u);
    const std::vector<int> reversed = {5, 0, 1};
    EXPECT_LT(((*covariances)[0] - sigma).norm(), 1e-12 * sigma.norm());
    EXPECT_LT(((*covariances)[1] - sigma(reversed, reversed)).norm(), 1e-12 * sigma.norm());
    EXPECT_LT(((*covariances)[2] - sigma.block(2, 2, 3, 3)).norm(), 1e-12 * sigma.norm());
    EXPECT_GT(sigma.block(0, 5, 2, 1).norm(), 1e-3 * sigma.norm());  // a joint, not a diagonal

    // A variable no factor involves has no covariance (the others' do not
    // depend on it); one that a factor constrains only partly leaves J
    // rank-deficient, and no covariance is defined.
    graph.AddVariable({3, 0, 0}, Vector(Eigen::Vector2d::Zero()));
    EXPECT_FALSE(graph.MarginalCovariances({{keys[0], {3, 0, 0}}}, options).has_value());
    const auto without = graph.MarginalCovariances({{keys[1]}}, options);
    ASSERT_TRUE(without.has_value());
    EXPECT_LT(((*without)[0] - sigma.block(2, 2, 3, 3)).norm(), 1e-12 * sigma.norm());
    graph.AddFactor(std::make_shared<LinearFactor>(
        std::vector<BlockKey>{{3, 0, 0}}, std::vector<Eigen::MatrixXd>{RandomMatrix(1, 2, rng)},
        Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1)));
    EXPECT_FALSE(graph.MarginalCovariances({{keys[1]}}, options).has_value());
  }
}

// Three SE(2) poses, a prior on each, and ranges between tags at random
// lever arms: three between poses 1 and 2, two between 2 and 3, one between
// 1 and 3.
std::vector<std::shared_ptr<const factors::Factor>> RangeProblem(
    std::vector<lie::SE2::Element>& truth, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 0.05);
  truth.clear();
  for (int r = 0; r < 3; ++r) {
    truth.push_back(lie::SE2::Exp(Eigen::Vector3d(0.3 * r, 1.5 * r, 0.7 * r * r)));
  }
  std::vector<std::shared_ptr<const factors::Factor>> out;
  for (int r = 0; r < 3; ++r) {
    lie::CompositeState mean;
    mean.Add<lie::SE2>({r + 1, 0},
                       truth[r] * lie::SE2::Exp(0.1 * Eigen::Vector3d(RandomMatrix(3, 1, rng))));
    out.push_back(std::make_shared<factors::Prior>(mean, 0.04 * RandomSpd(3, rng)));
  }
  for (const auto& [a, b] :
       std::vector<std::pair<int, int>>{{0, 1}, {0, 1}, {0, 1}, {1, 2}, {1, 2}, {0, 2}}) {
    const Eigen::Vector2d arm_a = 0.3 * RandomMatrix(2, 1, rng);
    const Eigen::Vector2d arm_b = 0.3 * RandomMatrix(2, 1, rng);
    const auto point = [&](int r, const Eigen::Vector2d& arm) -> Eigen::Vector2d {
      return truth[r].topRightCorner<2, 1>() + truth[r].topLeftCorner<2, 2>() * arm;
    };
    const double range = (point(a, arm_a) - point(b, arm_b)).norm();
    out.push_back(std::make_shared<factors::InterRobotRange<lie::SE2>>(
        BlockKey{a + 1, 0}, BlockKey{b + 1, 0}, range + noise(rng), 0.0025, arm_a, arm_b));
  }
  return out;
}

// RangeProblem drawn from one seed, and its three poses' keys.
struct RangeCase {
  explicit RangeCase(unsigned seed) {
    std::mt19937 rng(seed);
    factors = RangeProblem(truth, rng);
  }
  std::vector<lie::SE2::Element> truth;
  std::vector<std::shared_ptr<const factors::Factor>> factors;
  std::vector<BlockKey> keys = {{1, 0}, {2, 0}, {3, 0}};
};

// Drop(f) is not having added f: the same solution and covariances, to the
// bit where the remaining factors still link the same pairs of variables
// (the elimination order is J^T J's pattern's), to rounding where they do
// not; a variable whose factors are all dropped has no covariance.
TEST(FactorGraphTest, DroppingAFactorIsNotHavingAddedIt) {
  const RangeCase problem(11);
  const auto solve = [&](const std::vector<size_t>& dropped, bool drop_instead_of_omit) {
    auto graph = std::make_unique<FactorGraph>();
    for (int r = 0; r < 3; ++r)
      graph->AddVariable(problem.keys[r], GroupValue<lie::SE2>{problem.truth[r]});
    for (size_t f = 0; f < problem.factors.size(); ++f) {
      const bool is_dropped = std::count(dropped.begin(), dropped.end(), f) > 0;
      if (drop_instead_of_omit || !is_dropped) graph->AddFactor(problem.factors[f]);
    }
    if (drop_instead_of_omit) {
      for (size_t f : dropped) graph->Drop(f);
    }
    EXPECT_TRUE(graph->Solve().converged);
    return graph;
  };
  const auto expect_same = [&](const std::vector<size_t>& dropped, double tolerance) {
    SCOPED_TRACE(::testing::Message() << dropped.size() << " dropped, last " << dropped.back());
    const auto omitted = solve(dropped, false);
    const auto with_drops = solve(dropped, true);
    const auto a = omitted->MarginalCovariances({problem.keys});
    const auto b = with_drops->MarginalCovariances({problem.keys});
    ASSERT_TRUE(a && b);
    EXPECT_LE(((*a)[0] - (*b)[0]).cwiseAbs().maxCoeff(), tolerance * (*a)[0].cwiseAbs().maxCoeff());
    for (const BlockKey& key : problem.keys) {
      const auto& x = std::get<GroupValue<lie::SE2>>(omitted->Value(key)).element;
      const auto& y = std::get<GroupValue<lie::SE2>>(with_drops->Value(key)).element;
      EXPECT_LE((x - y).cwiseAbs().maxCoeff(), tolerance) << lie::ToString(key);
    }
  };
  expect_same({4, 7}, 0.0);       // one 1-2 range and one 2-3 range: pairs still linked
  expect_same({4, 7, 8}, 1e-12);  // and the only 1-3 range

  FactorGraph graph;
  graph.AddVariable(problem.keys[0], GroupValue<lie::SE2>{problem.truth[0]});
  graph.AddVariable(problem.keys[1], GroupValue<lie::SE2>{problem.truth[1]});
  graph.AddFactor(problem.factors[0]);
  graph.AddFactor(problem.factors[1]);
  ASSERT_TRUE(graph.MarginalCovariances({{problem.keys[1]}}).has_value());
  graph.Drop(1);
  graph.Drop(1);  // twice is once
  EXPECT_FALSE(graph.MarginalCovariances({{problem.keys[1]}}).has_value());
  EXPECT_TRUE(graph.MarginalCovariances({{problem.keys[0]}}).has_value());
  EXPECT_THROW(graph.Drop(2), std::out_of_range);
}

// The recorded linearization point is where the last Gauss-Newton step
// started: with one iteration the start; with several, the iterate before
// the last accepted step, from which one more iteration reaches the
// solution, to 1e-12; with none recorded, nothing.
TEST(FactorGraphTest, ASolveRecordsWhereItsLastStepWasLinearized) {
  const RangeCase problem(5);
  const auto start = [&](int r) {
    return GroupValue<lie::SE2>{problem.truth[r] *
                                lie::SE2::Exp(Eigen::Vector3d(0.2, -0.3, 0.4 * r))};
  };
  const auto make = [&] {
    auto graph = std::make_unique<FactorGraph>();
    for (int r = 0; r < 3; ++r) graph->AddVariable(problem.keys[r], start(r));
    for (const auto& factor : problem.factors) graph->AddFactor(factor);
    return graph;
  };
  const auto distance = [](const FactorGraph::Values& a, const FactorGraph::Values& b) {
    double largest = 0.0;
    for (const auto& [key, value] : a) {
      const auto& x = std::get<GroupValue<lie::SE2>>(value).element;
      const auto& y = std::get<GroupValue<lie::SE2>>(b.at(key)).element;
      largest = std::max(largest, (x - y).cwiseAbs().maxCoeff());
    }
    return largest;
  };
  const auto values = [&](const FactorGraph& graph) {
    FactorGraph::Values out;
    for (const BlockKey& key : problem.keys) out.emplace(key, graph.Value(key));
    return out;
  };
  SolveOptions options;
  options.record_linearization_point = true;
  options.max_iterations = 1;
  {
    auto graph = make();
    const FactorGraph::Values initial = values(*graph);
    const SolveSummary summary = graph->Solve(options);
    ASSERT_EQ(summary.linearization_point.size(), problem.keys.size());
    EXPECT_EQ(distance(summary.linearization_point, initial), 0.0);
    EXPECT_GT(distance(values(*graph), initial), 1e-3);  // it moved
  }
  // Stopped by the cap (2, 3) or converged (6: after 5 steps, all accepted
  // here, the last a 5e-7 one), it is the iterate one accepted step before
  // the solution, which a fresh solve capped one step earlier reaches; and
  // one more iteration of a fresh solve from there gives the solution.
  for (int iterations : {2, 3, 6}) {
    options.max_iterations = iterations;
    auto one = make();
    const SolveSummary summary = one->Solve(options);
    ASSERT_EQ(summary.rejected_steps, 0);
    const int steps = summary.iterations - 1;  // Ceres counts the start as iteration 0
    EXPECT_EQ(summary.converged, iterations == 6);
    auto two = make();
    SolveOptions first;
    first.max_iterations = steps - 1;
    if (steps > 1) two->Solve(first);
    EXPECT_LE(distance(summary.linearization_point, values(*two)), 1e-12) << iterations;
    first.max_iterations = 1;
    two->Solve(first);
    EXPECT_LE(distance(values(*one), values(*two)), 1e-12) << iterations;
  }
  auto graph = make();
  EXPECT_TRUE(graph->Solve().linearization_point.empty());
}

// Factors over the same variables stacked into shared residual blocks give
// the solution and covariances of one block per factor, to rounding, with
// and without a dropped member.
TEST(FactorGraphTest, StackedResidualBlocksSolveTheSameProblem) {
  const RangeCase problem(12);
  for (const std::vector<size_t>& dropped : {std::vector<size_t>{}, std::vector<size_t>{4}}) {
    std::vector<std::unique_ptr<FactorGraph>> graphs;
    for (int rows : {1, 2, 16}) {
      auto& graph = graphs.emplace_back(std::make_unique<FactorGraph>(rows));
      for (int r = 0; r < 3; ++r)
        graph->AddVariable(problem.keys[r], GroupValue<lie::SE2>{problem.truth[r]});
      for (const auto& factor : problem.factors) graph->AddFactor(factor);
      for (size_t f : dropped) graph->Drop(f);
      ASSERT_TRUE(graph->Solve().converged);
    }
    const auto reference = graphs[0]->MarginalCovariances({problem.keys});
    ASSERT_TRUE(reference.has_value());
    for (size_t g = 1; g < graphs.size(); ++g) {
      const auto covariance = graphs[g]->MarginalCovariances({problem.keys});
      ASSERT_TRUE(covariance.has_value());
      EXPECT_LE(((*covariance)[0] - (*reference)[0]).cwiseAbs().maxCoeff(),
                1e-12 * (*reference)[0].cwiseAbs().maxCoeff());
      for (const BlockKey& key : problem.keys) {
        const auto& x = std::get<GroupValue<lie::SE2>>(graphs[0]->Value(key)).element;
        const auto& y = std::get<GroupValue<lie::SE2>>(graphs[g]->Value(key)).element;
        EXPECT_LE((x - y).cwiseAbs().maxCoeff(), 1e-12) << lie::ToString(key);
      }
    }
  }
  EXPECT_THROW(FactorGraph(0), std::invalid_argument);
}

// Each SE(2) variable `keys` names has the same value in both graphs, to
// `tolerance` in the tangent.
void ExpectSamePoses(const FactorGraph& a, const FactorGraph& b, const std::vector<BlockKey>& keys,
                     double tolerance) {
  for (const BlockKey& key : keys) {
    const auto& x = std::get<GroupValue<lie::SE2>>(a.Value(key)).element;
    const auto& y = std::get<GroupValue<lie::SE2>>(b.Value(key)).element;
    EXPECT_LE(lie::SE2::Minus(x, y).cwiseAbs().maxCoeff(), tolerance) << lie::ToString(key);
  }
}

// Gauss-Newton (Minimizer::kGaussNewton) and Ceres' Levenberg-Marquardt
// reach the same minimum of the same problem, from initial values off the
// truth: SE(2) poses linked by ranges.
TEST(FactorGraphGaussNewtonTest, ReachesTheMinimumCeresReaches) {
  const RangeCase problem(21);
  std::vector<std::unique_ptr<FactorGraph>> graphs;
  std::vector<SolveSummary> summaries;
  for (const Minimizer minimizer : {Minimizer::kLevenbergMarquardt, Minimizer::kGaussNewton}) {
    auto& graph = graphs.emplace_back(std::make_unique<FactorGraph>());
    for (int r = 0; r < 3; ++r) {
      graph->AddVariable(problem.keys[r],
                         GroupValue<lie::SE2>{problem.truth[r] *
                                              lie::SE2::Exp(Eigen::Vector3d(0.2, -0.1, 0.15 * r))});
    }
    for (const auto& factor : problem.factors) graph->AddFactor(factor);
    // Both converge linearly here (the residuals at the minimum are not
    // small): a tight function tolerance, so that both end within 1e-8.
    SolveOptions options;
    options.minimizer = minimizer;
    options.function_tolerance = 1e-15;
    summaries.push_back(graph->Solve(options));
    ASSERT_TRUE(summaries.back().converged) << summaries.back().report;
  }
  EXPECT_GT(summaries[1].iterations, 1);
  EXPECT_GT(summaries[1].initial_cost, 10 * summaries[1].final_cost);
  EXPECT_NEAR(summaries[1].final_cost, summaries[0].final_cost, 1e-10 * summaries[0].final_cost);
  ExpectSamePoses(*graphs[0], *graphs[1], problem.keys, 1e-8);
}

// A tag on a lever arm, whose range to an anchor depends on the heading
// alone (the position is held by a prior): r(theta) = sqrt(5 - 4 cos theta).
// From theta = 0.1 the Gauss-Newton step is about 6 rad, past the minimum
// and back to where the range is as short; it is halved until it lowers the
// cost, and the solve ends where the range is the measured one.
TEST(FactorGraphGaussNewtonTest, HalvesAStepThatRaisesTheCost) {
  FactorGraph graph;
  const lie::SE2::Element initial = lie::SE2::Exp(Eigen::Vector3d(0.1, 0.0, 0.0));  // [phi, x, y]
  graph.AddVariable({1, 0}, GroupValue<lie::SE2>{initial});
  lie::CompositeState mean;
  mean.Add<lie::SE2>({1, 0}, initial);
  graph.AddFactor(std::make_shared<factors::Prior>(
      mean, Eigen::Vector3d(100.0, 1e-6, 1e-6).asDiagonal().toDenseMatrix()));
  const Eigen::Vector2d anchor(2.0, 0.0), arm(1.0, 0.0);
  graph.AddFactor(std::make_shared<factors::RangeToAnchor<lie::SE2>>(BlockKey{1, 0}, std::sqrt(5.0),
                                                                     anchor, 1e-4, arm));
  SolveOptions options;
  options.minimizer = Minimizer::kGaussNewton;
  const SolveSummary summary = graph.Solve(options);
  ASSERT_TRUE(summary.converged) << summary.report;
  EXPECT_GT(summary.rejected_steps, 0) << summary.report;
  const auto& x = std::get<GroupValue<lie::SE2>>(graph.Value({1, 0})).element;
  const Eigen::Vector2d tag = x.topRightCorner<2, 1>() + x.topLeftCorner<2, 2>() * arm;
  EXPECT_NEAR((tag - anchor).norm(), std::sqrt(5.0), 1e-4);  // the prior pulls by ~1e-6
  const Eigen::Vector2d position = x.topRightCorner<2, 1>();
  EXPECT_LE(position.norm(), 1e-5);
}

// The gate's statistic per factor, r^T r of the whitened residual at the
// current values: read from the solve's last linearization, it is what
// evaluating every factor again gives, to the bit, and half its sum is the
// final cost; a dropped factor and one that cannot be evaluated are NaN.
TEST(FactorGraphGaussNewtonTest, WhitenedSquaredResidualsAreTheFactorsAtTheSolution) {
  const RangeCase problem(31);
  FactorGraph graph;
  for (int r = 0; r < 3; ++r) {
    graph.AddVariable(problem.keys[r],
                      GroupValue<lie::SE2>{problem.truth[r] *
                                           lie::SE2::Exp(Eigen::Vector3d(0.1, 0.2, -0.1 * r))});
  }
  for (const auto& factor : problem.factors) graph.AddFactor(factor);
  SolveOptions options;
  options.minimizer = Minimizer::kGaussNewton;
  const SolveSummary summary = graph.Solve(options);
  ASSERT_TRUE(summary.converged) << summary.report;
  const std::vector<double> from_solve = graph.WhitenedSquaredResiduals();
  ASSERT_EQ(from_solve.size(), problem.factors.size());
  double sum = 0.0;
  for (double squared : from_solve) sum += squared;
  EXPECT_NEAR(0.5 * sum, summary.final_cost, 1e-12 * summary.final_cost);

  graph.Drop(0);  // the kept equations no longer hold the values' sums
  const std::vector<double> evaluated = graph.WhitenedSquaredResiduals();
  EXPECT_TRUE(std::isnan(evaluated[0]));
  for (size_t f = 1; f < evaluated.size(); ++f) {
    EXPECT_EQ(evaluated[f], from_solve[f]) << "factor " << f;
  }

  // Coincident tags: a range that is undefined there.
  FactorGraph coincident;
  coincident.AddVariable({1, 0}, GroupValue<lie::SE2>{lie::SE2::Identity()});
  coincident.AddVariable({2, 0}, GroupValue<lie::SE2>{lie::SE2::Identity()});
  coincident.AddFactor(std::make_shared<factors::InterRobotRange<lie::SE2>>(
      BlockKey{1, 0}, BlockKey{2, 0}, 1.0, 0.01, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()));
  EXPECT_TRUE(std::isnan(coincident.WhitenedSquaredResiduals()[0]));
}

TEST(FactorGraphGaussNewtonTest, StopsAtTheIterationLimitAndRefusesWhatItCannotDo) {
  const RangeCase problem(22);
  FactorGraph graph;
  for (int r = 0; r < 3; ++r) {
    graph.AddVariable({r + 1, 0}, GroupValue<lie::SE2>{problem.truth[r] *
                                                       lie::SE2::Exp(Eigen::Vector3d(0.3, 0, 0))});
  }
  for (const auto& factor : problem.factors) graph.AddFactor(factor);
  SolveOptions options;
  options.minimizer = Minimizer::kGaussNewton;
  options.max_iterations = 1;
  const SolveSummary one = graph.Solve(options);
  EXPECT_TRUE(one.usable);
  EXPECT_FALSE(one.converged);
  EXPECT_EQ(one.iterations, 1);
  EXPECT_LT(one.final_cost, one.initial_cost);
  EXPECT_THAT(one.report, HasSubstr("iteration limit"));

  options.max_iterations = 50;
  options.linear_algebra = LinearAlgebra::kDense;
  EXPECT_THROW(graph.Solve(options), std::invalid_argument);
  options.linear_algebra = LinearAlgebra::kSparse;
  options.record_linearization_point = true;
  EXPECT_THROW(graph.Solve(options), std::invalid_argument);

  // Coincident tags: the range cannot be evaluated at the initial values.
  FactorGraph undefined;
  for (int r = 1; r <= 2; ++r)
    undefined.AddVariable({r, 0}, GroupValue<lie::SE2>{problem.truth[0]});
  undefined.AddFactor(std::make_shared<factors::InterRobotRange<lie::SE2>>(
      BlockKey{1, 0}, BlockKey{2, 0}, 1.0, 0.01, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()));
  options.record_linearization_point = false;
  const SolveSummary none = undefined.Solve(options);
  EXPECT_FALSE(none.usable);
  EXPECT_THAT(none.report, HasSubstr("cannot be evaluated"));
}

// The normal equations a covariance kept are not reused once the values
// have moved: covariances at the initial values, a Ceres solve, and the
// covariances again are those of a graph solved before it was ever asked.
TEST(FactorGraphGaussNewtonTest, KeptNormalEquationsFollowTheValues) {
  const RangeCase problem(23);
  std::vector<std::unique_ptr<FactorGraph>> graphs;
  for (int g = 0; g < 2; ++g) {
    auto& graph = graphs.emplace_back(std::make_unique<FactorGraph>());
    for (int r = 0; r < 3; ++r) {
      graph->AddVariable(
          problem.keys[r],
          GroupValue<lie::SE2>{problem.truth[r] * lie::SE2::Exp(Eigen::Vector3d(0.3, 0.2, -0.1))});
    }
    for (const auto& factor : problem.factors) graph->AddFactor(factor);
  }
  const std::vector<std::vector<BlockKey>> each = {
      {problem.keys[0]}, {problem.keys[1]}, {problem.keys[2]}};
  const auto at_start = graphs[0]->MarginalCovariances(each);
  ASSERT_TRUE(at_start.has_value());
  for (auto& graph : graphs) ASSERT_TRUE(graph->Solve().converged);
  const auto kept = graphs[0]->MarginalCovariances(each);
  const auto fresh = graphs[1]->MarginalCovariances(each);
  ASSERT_TRUE(kept.has_value() && fresh.has_value());
  for (size_t i = 0; i < each.size(); ++i) {
    EXPECT_GT(((*at_start)[i] - (*fresh)[i]).cwiseAbs().maxCoeff(),
              1e-3 * (*fresh)[i].cwiseAbs().maxCoeff());  // the values did move
    EXPECT_EQ((*kept)[i], (*fresh)[i]) << lie::ToString(problem.keys[i]);
  }
}

// At a solution, Gauss-Newton stops at once on the gradient.
TEST(FactorGraphGaussNewtonTest, StopsAtOnceAtALinearProblemsSolution) {
  std::mt19937 rng(24);
  FactorGraph graph;
  for (int v = 1; v <= 3; ++v) graph.AddVariable({v, 0}, Vector(Eigen::VectorXd::Zero(2)));
  for (const auto& [a, b] : std::vector<std::pair<int, int>>{{1, 2}, {2, 3}, {1, 3}, {1, 1}}) {
    if (a == b) {
      graph.AddFactor(Linear({{a, 0}}, {2}, rng));
    } else {
      graph.AddFactor(Linear({{a, 0}, {b, 0}}, {2, 2}, rng));
    }
  }
  SolveOptions options;
  options.minimizer = Minimizer::kGaussNewton;
  const SolveSummary first = graph.Solve(options);
  ASSERT_TRUE(first.converged) << first.report;
  const SolveSummary again = graph.Solve(options);
  EXPECT_TRUE(again.converged);
  EXPECT_EQ(again.iterations, 0) << again.report;
  EXPECT_NEAR(again.final_cost, first.final_cost, 1e-12 * first.final_cost);
}

// A solve, more factors, and a solve again is a graph that had them all.
TEST(FactorGraphGaussNewtonTest, ASecondSolveAfterNewFactorsIsAFreshOne) {
  const RangeCase problem(25);
  SolveOptions options;
  options.minimizer = Minimizer::kGaussNewton;
  options.function_tolerance = 1e-15;
  std::vector<std::unique_ptr<FactorGraph>> graphs;
  for (int g = 0; g < 2; ++g) {
    auto& graph = graphs.emplace_back(std::make_unique<FactorGraph>());
    for (int r = 0; r < 3; ++r)
      graph->AddVariable(problem.keys[r], GroupValue<lie::SE2>{problem.truth[r]});
    const size_t first = g == 0 ? problem.factors.size() - 2 : problem.factors.size();
    for (size_t f = 0; f < first; ++f) graph->AddFactor(problem.factors[f]);
    if (g == 0) {
      ASSERT_TRUE(graph->Solve(options).converged);
      for (size_t f = first; f < problem.factors.size(); ++f) graph->AddFactor(problem.factors[f]);
    }
    ASSERT_TRUE(graph->Solve(options).converged);
  }
  ExpectSamePoses(*graphs[0], *graphs[1], problem.keys, 1e-8);
}

// Ceres' problem is built at the first Ceres solve: one after Gauss-Newton
// solves, new factors and a drop is that of a graph built with the same
// factors and values at once.
TEST(FactorGraphGaussNewtonTest, ACeresSolveAfterGaussNewtonSolvesIsAFreshOne) {
  const RangeCase problem(27);
  SolveOptions gauss_newton;
  gauss_newton.minimizer = Minimizer::kGaussNewton;
  SolveOptions ceres;
  ceres.function_tolerance = 1e-15;
  const size_t first = problem.factors.size() - 2, dropped = 1;
  FactorGraph graph;
  for (int r = 0; r < 3; ++r) {
    graph.AddVariable(problem.keys[r],
                      GroupValue<lie::SE2>{problem.truth[r] *
                                           lie::SE2::Exp(Eigen::Vector3d(0.1, 0.05, -0.1 * r))});
  }
  for (size_t f = 0; f < first; ++f) graph.AddFactor(problem.factors[f]);
  ASSERT_TRUE(graph.Solve(gauss_newton).converged);
  for (size_t f = first; f < problem.factors.size(); ++f) graph.AddFactor(problem.factors[f]);
  graph.Drop(dropped);
  ASSERT_TRUE(graph.Solve(gauss_newton).converged);
  FactorGraph fresh;
  for (const BlockKey& key : problem.keys) fresh.AddVariable(key, graph.Value(key));
  for (size_t f = 0; f < problem.factors.size(); ++f) {
    if (f != dropped) fresh.AddFactor(problem.factors[f]);
  }
  const SolveSummary ours = graph.Solve(ceres);
  const SolveSummary theirs = fresh.Solve(ceres);
  ASSERT_TRUE(ours.converged && theirs.converged) << ours.report << "; " << theirs.report;
  EXPECT_NEAR(ours.final_cost, theirs.final_cost, 1e-12 * theirs.final_cost);
  ExpectSamePoses(graph, fresh, problem.keys, 1e-9);
}

// One range to an anchor leaves a pose's heading and one direction of its
// position free: H fails the pivot test, and Levenberg-Marquardt's damping
// takes the solve on from there.
TEST(FactorGraphGaussNewtonTest, HandsAnUnconstrainedProblemToLevenbergMarquardt) {
  FactorGraph graph;
  graph.AddVariable({1, 0}, GroupValue<lie::SE2>{lie::SE2::Exp(Eigen::Vector3d(0.2, 1.0, 1.0))});
  graph.AddFactor(std::make_shared<factors::RangeToAnchor<lie::SE2>>(
      BlockKey{1, 0}, 2.0, Eigen::Vector2d::Zero(), 1e-4));
  SolveOptions options;
  options.minimizer = Minimizer::kGaussNewton;
  const SolveSummary summary = graph.Solve(options);
  EXPECT_TRUE(summary.usable) << summary.report;
  EXPECT_THAT(summary.report, HasSubstr("Levenberg-Marquardt from there"));
  const auto& x = std::get<GroupValue<lie::SE2>>(graph.Value({1, 0})).element;
  const Eigen::Vector2d position = x.topRightCorner<2, 1>();
  EXPECT_NEAR(position.norm(), 2.0, 1e-6);
}

// The sparse covariances from the normal equations at a linearization point
// (the window's first-estimate Jacobians, consensus/window_estimator.h)
// equal the dense ones from J there, for single variables and for a set
// that pairs them.
TEST(FactorGraphGaussNewtonTest, SparseCovariancesAtALinearizationPointAreTheDenseOnes) {
  const RangeCase problem(26);
  FactorGraph graph;
  for (int r = 0; r < 3; ++r)
    graph.AddVariable(problem.keys[r], GroupValue<lie::SE2>{problem.truth[r]});
  for (const auto& factor : problem.factors) graph.AddFactor(factor);
  ASSERT_TRUE(graph.Solve().converged);
  FactorGraph::Values point;  // two of the three variables, elsewhere
  for (int r = 0; r < 2; ++r) {
    point.emplace(problem.keys[r],
                  GroupValue<lie::SE2>{problem.truth[r] *
                                       lie::SE2::Exp(Eigen::Vector3d(0.2, -0.3, 0.1 * (r + 1)))});
  }
  const std::vector<std::vector<BlockKey>> sets = {{problem.keys[0]},
                                                   {problem.keys[2], problem.keys[1]}};
  SolveOptions dense;
  dense.linear_algebra = LinearAlgebra::kDense;
  const auto expected = graph.MarginalCovariances(sets, dense, &point);
  const auto sparse = graph.MarginalCovariances(sets, SolveOptions{}, &point);
  const auto at_solution = graph.MarginalCovariances(sets, SolveOptions{});
  ASSERT_TRUE(expected.has_value() && sparse.has_value() && at_solution.has_value());
  for (size_t i = 0; i < sets.size(); ++i) {
    const double scale = (*expected)[i].cwiseAbs().maxCoeff();
    EXPECT_LE(((*sparse)[i] - (*expected)[i]).cwiseAbs().maxCoeff(), 1e-12 * scale);
    EXPECT_GT(((*at_solution)[i] - (*expected)[i]).cwiseAbs().maxCoeff(), 1e-4 * scale);
  }
}

const Eigen::VectorXd& VectorOf(const FactorGraph& graph, const BlockKey& key) {
  return std::get<GroupValue<EuclideanX>>(graph.Value(key)).element;
}

// A linear-Gaussian problem marginalized away from its optimum: the rest of
// the problem then has the full problem's solution and covariances (the
// marginal is exact for linear factors, its offset carries the gradient the
// marginalized factors had), and the marginalized factors' indices are no
// longer factors.
TEST(FactorGraphMarginalizeTest, ALinearProblemKeepsTheSolutionAndCovariancesOfTheRest) {
  const std::vector<BlockKey> keys = {{1, 0}, {2, 0}, {3, 0}, {4, 0}};
  const std::vector<int> sizes = {2, 3, 1, 2};
  std::mt19937 rng(21);
  std::vector<std::shared_ptr<const factors::Factor>> factors;
  for (const std::vector<size_t>& blocks :
       std::vector<std::vector<size_t>>{{0}, {0, 1}, {1, 2}, {0, 2}, {2, 3}, {3}, {1}}) {
    std::vector<BlockKey> factor_keys;
    std::vector<int> factor_sizes;
    for (size_t b : blocks) {
      factor_keys.push_back(keys[b]);
      factor_sizes.push_back(sizes[b]);
    }
    factors.push_back(Linear(factor_keys, factor_sizes, rng));
  }
  const auto build = [&] {
    auto graph = std::make_unique<FactorGraph>();
    std::mt19937 values(5);
    for (size_t i = 0; i < keys.size(); ++i) {
      graph->AddVariable(keys[i], Vector(RandomMatrix(sizes[i], 1, values)));
    }
    for (const auto& factor : factors) graph->AddFactor(factor);
    return graph;
  };
  const auto full = build();
  ASSERT_TRUE(full->Solve().converged);
  const auto full_covariance = full->MarginalCovariances({{keys[2], keys[3]}});
  ASSERT_TRUE(full_covariance.has_value());

  const auto reduced = build();
  const std::shared_ptr<const factors::Factor> prior = reduced->Marginalize({keys[1], keys[0]});
  ASSERT_NE(prior, nullptr);
  ASSERT_EQ(prior->blocks().size(), 1u);  // the blanket: the factors' other variable
  EXPECT_EQ(prior->blocks()[0].key, keys[2]);
  EXPECT_EQ(reduced->Keys(), (std::vector<BlockKey>{keys[2], keys[3]}));
  EXPECT_THROW(reduced->Value(keys[0]), std::invalid_argument);
  ASSERT_TRUE(reduced->Solve().converged);
  const auto covariance = reduced->MarginalCovariances({{keys[2], keys[3]}});
  ASSERT_TRUE(covariance.has_value());
  const double scale = (*full_covariance)[0].cwiseAbs().maxCoeff();
  EXPECT_LE(((*covariance)[0] - (*full_covariance)[0]).cwiseAbs().maxCoeff(), 1e-9 * scale);
  for (size_t i = 2; i < keys.size(); ++i) {
    EXPECT_LE((VectorOf(*reduced, keys[i]) - VectorOf(*full, keys[i])).cwiseAbs().maxCoeff(), 1e-9)
        << lie::ToString(keys[i]);
  }
  // Factor 1 (over the marginalized pair) is no longer a factor: dropping
  // it changes nothing; factor 4 (between the remaining two) still is one.
  const auto d_covariance = [&](FactorGraph& graph) {
    return (*graph.MarginalCovariances({{keys[3]}}))[0];
  };
  reduced->Drop(1);
  EXPECT_LE((d_covariance(*reduced) - d_covariance(*full)).cwiseAbs().maxCoeff(), 1e-9 * scale);
  reduced->Drop(4);
  EXPECT_GT((d_covariance(*reduced) - d_covariance(*full)).cwiseAbs().maxCoeff(), 1e-3 * scale);
  // A variable whose factors involve nothing else leaves no prior.
  EXPECT_EQ(reduced->Marginalize({keys[2], keys[3]}), nullptr);
  EXPECT_TRUE(reduced->Keys().empty());
}

TEST(FactorGraphMarginalizeTest, RejectsUnknownRepeatedAndUnconstrainedVariables) {
  std::mt19937 rng(22);
  FactorGraph graph;
  graph.AddVariable({1, 0}, Vector(RandomMatrix(2, 1, rng)));
  graph.AddVariable({2, 0}, Vector(RandomMatrix(2, 1, rng)));
  graph.AddFactor(Linear({{1, 0}, {2, 0}}, {2, 2}, rng));
  graph.AddFactor(Linear({{1, 0}}, {2}, rng));
  ExpectInvalidArgument(
      [&] {
        graph.Marginalize({{3, 0}});
      },
      {"FactorGraph::Marginalize", "(robot 3, part 0)"});
  ExpectInvalidArgument([&] { graph.Marginalize({{1, 0}, {1, 0}}); }, {"named twice"});
  // A variable no factor involves is not constrained; nothing changes on a
  // refusal.
  graph.AddVariable({3, 0}, Vector(RandomMatrix(2, 1, rng)));
  try {
    graph.Marginalize({{3, 0}});
    ADD_FAILURE() << "no std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("not fully constrained"));
  }
  EXPECT_EQ(graph.Keys().size(), 3u);
  EXPECT_NE(graph.Marginalize({{1, 0}}), nullptr);
  EXPECT_EQ(graph.Keys().size(), 2u);
}

// A nonlinear problem (SE(2) poses, priors, ranges) at its optimum: the
// Schur-complement prior that replaces pose 1 and its factors gives the
// other poses the covariance of the full linearized problem, to 1e-9, and
// leaves their optimum where it was.
TEST(FactorGraphMarginalizeTest, TheSchurPriorIsTheDenseMarginalOfTheLinearizedProblem) {
  for (int seed = 30; seed < 35; ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    const RangeCase problem(seed);
    FactorGraph graph;
    for (int r = 0; r < 3; ++r)
      graph.AddVariable(problem.keys[r], GroupValue<lie::SE2>{problem.truth[r]});
    for (const auto& factor : problem.factors) graph.AddFactor(factor);
    SolveOptions options;
    options.linear_algebra = LinearAlgebra::kDense;
    ASSERT_TRUE(graph.Solve(options).converged);
    const auto full = graph.MarginalCovariances({{problem.keys[1], problem.keys[2]}}, options);
    ASSERT_TRUE(full.has_value());
    std::vector<lie::SE2::Element> optimum;
    for (const BlockKey& key : problem.keys) {
      optimum.push_back(std::get<GroupValue<lie::SE2>>(graph.Value(key)).element);
    }

    ASSERT_NE(graph.Marginalize({problem.keys[0]}), nullptr);
    const auto marginal = graph.MarginalCovariances({{problem.keys[1], problem.keys[2]}}, options);
    ASSERT_TRUE(marginal.has_value());
    EXPECT_LE(((*marginal)[0] - (*full)[0]).cwiseAbs().maxCoeff(),
              1e-9 * (*full)[0].cwiseAbs().maxCoeff());
    ASSERT_TRUE(graph.Solve(options).usable);
    for (int r = 1; r < 3; ++r) {
      const auto& x = std::get<GroupValue<lie::SE2>>(graph.Value(problem.keys[r])).element;
      EXPECT_LE(lie::SE2::Minus(x, optimum[r]).norm(), 1e-9) << lie::ToString(problem.keys[r]);
    }
  }
}

lie::BlockValue RandomValue(const factors::BlockSpec& spec, std::mt19937& rng) {
  switch (spec.kind) {
    case lie::GroupKind::kSO2:
      return GroupValue<lie::SO2>{lie::SO2::Random(rng)};
    case lie::GroupKind::kSE2:
      return GroupValue<lie::SE2>{lie::SE2::Random(rng)};
    case lie::GroupKind::kSO3:
      return GroupValue<lie::SO3>{lie::SO3::Random(rng)};
    case lie::GroupKind::kSE3:
      return GroupValue<lie::SE3>{lie::SE3::Random(rng)};
    case lie::GroupKind::kSE23:
      return GroupValue<lie::SE23>{lie::SE23::Random(rng)};
    case lie::GroupKind::kEuclidean:
      break;
  }
  return GroupValue<EuclideanX>{EuclideanX::Random(rng, spec.dof)};
}

// One factor of every kind, over blocks of several groups.
std::vector<std::shared_ptr<const factors::Factor>> EveryKindOfFactor(std::mt19937& rng) {
  using Vector3 = Eigen::Vector3d;
  lie::CompositeState mean;
  mean.Add<lie::SE2>({1, 0}, lie::SE2::Random(rng));
  mean.Add<EuclideanX>({1, 1}, EuclideanX::Random(rng, 3));
  factors::Se2Rmi se2_rmi;
  se2_rmi.delta = lie::SE2::Exp(Vector3(0.1, 0.5, -0.2));
  se2_rmi.covariance = RandomSpd(3, rng);
  se2_rmi.duration = 0.5;
  factors::ImuRmi imu_rmi;
  imu_rmi.delta = lie::SE23::Random(rng);
  imu_rmi.covariance = RandomSpd(15, rng);
  imu_rmi.bias_jacobian = RandomMatrix(9, 6, rng);
  imu_rmi.bias = RandomMatrix(6, 1, rng);
  imu_rmi.duration = 0.2;
  return {
      std::make_shared<factors::Prior>(mean, RandomSpd(6, rng)),
      std::make_shared<factors::RangeToAnchor<lie::SE3>>(BlockKey{2, 0}, 3.0, Vector3(1, 2, 0),
                                                         0.01, Vector3(0.1, 0, 0)),
      std::make_shared<factors::InterRobotRange<lie::SE2>>(BlockKey{1, 0}, BlockKey{2, 0}, 2.0,
                                                           0.01, Eigen::Vector2d(0.2, 0.1),
                                                           Eigen::Vector2d(-0.2, 0.1)),
      std::make_shared<factors::GlobalPosition<lie::SE23>>(BlockKey{3, 0}, Vector3(1, 2, 3),
                                                           RandomSpd(3, rng), Vector3(0, 0, 0.1)),
      std::make_shared<factors::AltitudeWithBias<lie::SE3>>(BlockKey{2, 0}, BlockKey{2, 1}, 1.5,
                                                            0.04),
      std::make_shared<factors::BiasRandomWalk>(BlockKey{3, 1}, BlockKey{3, 1, 1},
                                                RandomSpd(6, rng)),
      std::make_shared<factors::RelativeMotion>(BlockKey{1, 0}, BlockKey{1, 0, 1}, se2_rmi),
      std::make_shared<factors::ImuRelativeMotion>(BlockKey{3, 0}, BlockKey{3, 1},
                                                   BlockKey{3, 0, 1}, imu_rmi),
  };
}

struct Evaluation {
  bool ok = false;
  Eigen::VectorXd residual;
  std::vector<factors::DynamicRowMajorJacobian> jacobians;
};

Evaluation Evaluate(const factors::Factor& factor, const std::vector<lie::BlockValue>& values) {
  Evaluation out;
  out.residual.resize(factor.num_residuals());
  std::vector<const double*> parameters;
  std::vector<double*> jacobians;
  for (size_t i = 0; i < values.size(); ++i) {
    parameters.push_back(lie::AmbientData(values[i]));
    out.jacobians.emplace_back(factor.num_residuals(), factor.blocks()[i].dof);
  }
  for (auto& jacobian : out.jacobians) jacobians.push_back(jacobian.data());
  out.ok = factor.Evaluate(parameters.data(), out.residual.data(), jacobians.data());
  return out;
}

// Rekeyed is the same function of other blocks: the residual, Jacobians and
// noise of the original, to the bit, at the same values.
TEST(FactorRekeyedTest, GivesTheSameResidualAndJacobiansOverTheNewKeys) {
  std::mt19937 rng(3);
  for (const auto& factor : EveryKindOfFactor(rng)) {
    SCOPED_TRACE(factor->type());
    std::vector<BlockKey> keys;
    std::vector<lie::BlockValue> values;
    for (const factors::BlockSpec& spec : factor->blocks()) {
      keys.push_back({spec.key.robot + 10, spec.key.part, spec.key.step + 7});
      values.push_back(RandomValue(spec, rng));
    }
    const factors::BlockSpecs original_blocks = factor->blocks();
    const std::unique_ptr<factors::Factor> moved = factor->Rekeyed(keys);
    ASSERT_EQ(moved->blocks().size(), keys.size());
    for (size_t i = 0; i < keys.size(); ++i) {
      EXPECT_EQ(moved->blocks()[i].key, keys[i]);
      EXPECT_EQ(moved->blocks()[i].kind, original_blocks[i].kind);
      EXPECT_EQ(moved->blocks()[i].dof, original_blocks[i].dof);
      EXPECT_EQ(moved->blocks()[i].ambient_size, original_blocks[i].ambient_size);
      EXPECT_EQ(factor->blocks()[i].key, original_blocks[i].key);  // the original keeps its own
    }
    EXPECT_EQ(moved->type(), factor->type());
    EXPECT_EQ(moved->noise().covariance(), factor->noise().covariance());
    EXPECT_EQ(moved->measurement(), factor->measurement());
    const Evaluation want = Evaluate(*factor, values);
    const Evaluation got = Evaluate(*moved, values);
    ASSERT_TRUE(want.ok);
    ASSERT_TRUE(got.ok);
    EXPECT_EQ(got.residual, want.residual);
    for (size_t i = 0; i < keys.size(); ++i) EXPECT_EQ(got.jacobians[i], want.jacobians[i]);
  }
}

TEST(FactorRekeyedTest, RejectsAWrongNumberOfKeysAndARepeatedKey) {
  factors::Se2Rmi rmi;
  rmi.covariance = Eigen::Matrix3d::Identity();
  const factors::RelativeMotion factor({1, 0}, {1, 0, 1}, rmi);
  ExpectInvalidArgument(
      [&] {
        factor.Rekeyed({{1, 0, 4}});
      },
      {"relative_motion factor: Rekeyed: 1 keys for its 2 blocks"});
  ExpectInvalidArgument(
      [&] {
        factor.Rekeyed({{1, 0, 4}, {1, 0, 5}, {1, 0, 6}});
      },
      {"3 keys for its 2 blocks"});
  ExpectInvalidArgument(
      [&] {
        factor.Rekeyed({{1, 0, 4}, {1, 0, 4}});
      },
      {"blocks 0 and 1 would both be (robot 1, part 0, step 4)"});
  // AtStep moves a factor of one instant; a relative motion spans two.
  ExpectInvalidArgument([&] { factor.AtStep(3); }, {"would both be (robot 1, part 0, step 3)"});
  const factors::InterRobotRange<lie::SE2> range({1, 0}, {2, 0}, 1.0, 0.01);
  const std::unique_ptr<factors::Factor> at_step = range.AtStep(3);
  EXPECT_EQ(at_step->blocks()[0].key, (BlockKey{1, 0, 3}));
  EXPECT_EQ(at_step->blocks()[1].key, (BlockKey{2, 0, 3}));
}

}  // namespace
}  // namespace dclipse::filters
