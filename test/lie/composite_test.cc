// The composite state: layout bookkeeping, blockwise Plus/Minus against the
// groups' own, block-diagonal Jacobians, subsets and index maps, and errors.
#include <random>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include <gtest/gtest.h>

#include "lie/composite.h"

namespace dclipse::lie {
namespace {

// Robot 1 (SE2), robot 2 (SE23 + a 6-vector bias), robot 3 (SO3), robot 4
// (SE3), robot 5 (SO2): every kind of block, dimension 3 + 9 + 6 + 3 + 6 + 1.
CompositeState MakeState(std::mt19937& rng) {
  CompositeState x;
  x.Add<SE2>({1, 0}, SE2::Random(rng));
  x.Add<SE23>({2, 0}, SE23::Random(rng));
  x.Add<EuclideanX>({2, 1}, EuclideanX::Random(rng, 6));
  x.Add<SO3>({3, 0}, SO3::Random(rng));
  x.Add<SE3>({4, 0}, SE3::Random(rng));
  x.Add<SO2>({5, 0}, SO2::Random(rng));
  return x;
}

Eigen::VectorXd RandomTangent(int n, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 0.5);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = normal(rng);
  return v;
}

TEST(CompositeStateTest, LayoutOffsetsAndDimensions) {
  std::mt19937 rng(1);
  const CompositeState x = MakeState(rng);
  EXPECT_EQ(x.NumBlocks(), 6);
  EXPECT_EQ(x.Dim(), 28);
  EXPECT_EQ(x.Offset({1, 0}), 0);
  EXPECT_EQ(x.Offset({2, 0}), 3);
  EXPECT_EQ(x.Offset({2, 1}), 12);
  EXPECT_EQ(x.Offset({3, 0}), 18);
  EXPECT_EQ(x.Offset({4, 0}), 21);
  EXPECT_EQ(x.Offset({5, 0}), 27);
  EXPECT_EQ(x.BlockDim({2, 1}), 6);
  EXPECT_EQ(x.Robots(), (std::vector<int>{1, 2, 3, 4, 5}));
}

TEST(CompositeStateTest, PlusAndMinusAreBlockwise) {
  std::mt19937 rng(2);
  const CompositeState x = MakeState(rng);
  const Eigen::VectorXd xi = RandomTangent(x.Dim(), rng);
  const CompositeState y = x.Plus(xi);
  EXPECT_LT((y.Minus(x) - xi).norm(), 1e-12);
  const SE23::Tangent xi2 = xi.segment<9>(3);
  EXPECT_LT((y.Get<SE23>({2, 0}) - SE23::Plus(x.Get<SE23>({2, 0}), xi2)).norm(), 1e-15);
  EXPECT_LT((y.Get<EuclideanX>({2, 1}) - x.Get<EuclideanX>({2, 1}) - xi.segment(12, 6)).norm(),
            1e-15);
}

TEST(CompositeStateTest, JacobiansAreBlockDiagonalGroupJacobians) {
  std::mt19937 rng(3);
  const CompositeState x = MakeState(rng);
  const Eigen::VectorXd xi = RandomTangent(x.Dim(), rng);
  const Eigen::MatrixXd jr = x.Jr(xi);
  const Eigen::MatrixXd jr_inv = x.JrInv(xi);
  EXPECT_LT((jr * jr_inv - Eigen::MatrixXd::Identity(x.Dim(), x.Dim())).norm(), 1e-12);
  const SE3::Tangent xi4 = xi.segment<6>(21);
  EXPECT_EQ(Eigen::MatrixXd(jr.block(21, 21, 6, 6)), Eigen::MatrixXd(SE3::Jr(xi4)));
  EXPECT_EQ(jr.block(21, 0, 6, 21).norm(), 0.0);
  EXPECT_EQ(jr.block(0, 3, 3, 25).norm(), 0.0);
}

TEST(CompositeStateTest, SubsetsAndIndexMaps) {
  std::mt19937 rng(4);
  const CompositeState x = MakeState(rng);
  const CompositeState shared = x.SubsetByRobots({4, 2});
  // In the full state's order: robot 2's two blocks, then robot 4.
  ASSERT_EQ(shared.NumBlocks(), 3);
  EXPECT_EQ(shared.Keys()[0], (BlockKey{2, 0}));
  EXPECT_EQ(shared.Keys()[1], (BlockKey{2, 1}));
  EXPECT_EQ(shared.Keys()[2], (BlockKey{4, 0}));
  EXPECT_EQ(shared.Dim(), 21);
  const std::vector<int> indices = x.TangentIndices(shared.Keys());
  ASSERT_EQ(indices.size(), 21u);
  EXPECT_EQ(indices.front(), 3);
  EXPECT_EQ(indices[14], 17);
  EXPECT_EQ(indices[15], 21);
  // A perturbation of the subset equals the full perturbation restricted to it.
  Eigen::VectorXd xi = Eigen::VectorXd::Zero(x.Dim());
  const Eigen::VectorXd xs = RandomTangent(shared.Dim(), rng);
  for (size_t k = 0; k < indices.size(); ++k) xi(indices[k]) = xs(static_cast<int>(k));
  const CompositeState moved = x.Plus(xi).SubsetByRobots({2, 4});
  EXPECT_LT((moved.Minus(shared.Plus(xs))).norm(), 1e-14);

  const CompositeState reordered = x.Subset({{5, 0}, {1, 0}});
  EXPECT_EQ(reordered.Keys()[0], (BlockKey{5, 0}));
  EXPECT_EQ(reordered.Offset({1, 0}), 1);
}

TEST(CompositeStateTest, RemoveShiftsOffsets) {
  std::mt19937 rng(5);
  CompositeState x = MakeState(rng);
  x.Remove({2, 0});
  EXPECT_EQ(x.Dim(), 19);
  EXPECT_EQ(x.Offset({2, 1}), 3);
  EXPECT_FALSE(x.Contains({2, 0}));
}

TEST(CompositeStateTest, BadUseThrowsWithTheOffendingBlock) {
  std::mt19937 rng(6);
  CompositeState x = MakeState(rng);
  EXPECT_THROW(x.Add<SE2>({1, 0}, SE2::Identity()), std::invalid_argument);
  EXPECT_THROW(x.Remove({9, 0}), std::invalid_argument);
  EXPECT_THROW(x.Get<SE3>({1, 0}), std::invalid_argument);
  EXPECT_THROW(x.Plus(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(x.Minus(x.SubsetByRobots({1})), std::invalid_argument);
  EXPECT_THROW(x.Subset({{1, 0}, {1, 0}}), std::invalid_argument);
  EXPECT_THROW(x.SubsetByRobots({7}), std::invalid_argument);
  try {
    x.Get<SE3>({1, 0});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("(robot 1, part 0) holds SE2"), std::string::npos)
        << e.what();
  }
}

// Distance of a block from its group: |Exp(Log(X)) - X|, zero exactly on
// the group (Exp lands on it) and of the order of the offset off it.
double DistanceFromGroup(const BlockValue& value) {
  return std::visit(
      [](const auto& v) {
        using G = typename std::decay_t<decltype(v)>::Group;
        return (G::Exp(G::Log(v.element)) - v.element).norm();
      },
      value);
}

TEST(CompositeStateTest, ProjectKeepsEveryBlockOnItsGroup) {
  std::mt19937 rng(7);
  const CompositeState x = MakeState(rng);
  // Every ambient entry of every block moved by ~1e-6, homogeneous rows too.
  std::normal_distribution<double> normal(0.0, 1e-6);
  CompositeState perturbed;
  for (const CompositeState::Block& block : x.blocks()) {
    BlockValue value = block.value;
    double* data = MutableAmbientData(value);
    for (int i = 0; i < AmbientSize(value); ++i) data[i] += normal(rng);
    if (KindOf(value) != GroupKind::kEuclidean) {
      ASSERT_GT(DistanceFromGroup(value), 1e-8) << ToString(block.key) << " is still on its group";
    }
    perturbed.AddValue(block.key, value);
  }
  perturbed.Project();
  for (const CompositeState::Block& block : perturbed.blocks()) {
    EXPECT_LT(DistanceFromGroup(block.value), 1e-13) << ToString(block.key);
    // A projection, not a reset: the block stays next to the original.
    const BlockValue& original = x.GetBlock(block.key).value;
    const Eigen::Map<const Eigen::VectorXd> before(AmbientData(original), AmbientSize(original));
    const Eigen::Map<const Eigen::VectorXd> after(AmbientData(block.value),
                                                  AmbientSize(block.value));
    EXPECT_LT((after - before).norm(), 1e-5) << ToString(block.key);
  }
}

}  // namespace
}  // namespace dclipse::lie
