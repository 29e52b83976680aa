// The sliding-window estimator's contract on a small planar team: its
// options and bad input, the nodes it keeps, and a belief set and read
// back. (Its equivalences and consistency on whole trials are in
// test/experiments/window_test.cc.)
#include "consensus/window_estimator.h"

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include <gtest/gtest.h>

#include "factors/global_position.h"
#include "factors/inter_robot_range.h"

namespace dclipse::consensus {
namespace {

using lie::BlockKey;

constexpr int kOwn = 1;
constexpr int kNeighbour = 2;

TeamModels Models() {
  filters::UnicycleNoise noise;
  noise.gyro_std = 0.01;
  noise.speed_std = 0.01;
  noise.lateral_std = 0.005;
  return SameModel(std::make_shared<PlanarUnicycleRobot>(filters::UnicycleModel(noise),
                                                         Eigen::Vector3d(0.25, 1.0, 1.0)),
                   2);
}

// Robots 1 and 2 at t = 0, 1 m apart, independent.
filters::Belief Initial() {
  filters::Belief belief;
  belief.mean.Add<lie::SE2>({kOwn, 0}, lie::SE2::Identity());
  belief.mean.Add<lie::SE2>({kNeighbour, 0}, lie::SE2::Make(0.0, Eigen::Vector2d(1.0, 0.0)));
  belief.covariance = 1e-4 * Eigen::MatrixXd::Identity(6, 6);
  return belief;
}

WindowEstimator MakeWindow(WindowOptions options = {}) {
  return WindowEstimator(kOwn, Initial(), Models(), options, filters::EkfOptions{});
}

// Both robots moving at 1 m/s for `steps` steps of 10 ms up to t, the
// neighbour's motion as one RMI ending at t.
void Move(WindowEstimator& window, int steps, double& t) {
  const TeamModels models = Models();
  auto neighbour = models[kNeighbour - 1]->MakePreintegrator();
  neighbour->Reset(window.state(), kNeighbour, t);
  const Eigen::Vector2d u(0.0, 1.0);
  for (int k = 0; k < steps; ++k) {
    t += 0.01;
    ASSERT_TRUE(window.Propagate(*models[kOwn - 1], kOwn, u, 0.01, t));
    neighbour->Integrate(u, 0.01);
  }
  ASSERT_TRUE(window.ApplyRmi(*models[kNeighbour - 1], kNeighbour, neighbour->rmi()));
}

factors::InterRobotRange<lie::SE2> Range(double range) {
  return factors::InterRobotRange<lie::SE2>({kOwn, 0}, {kNeighbour, 0}, range, 0.0025,
                                            Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero());
}

TEST(WindowEstimatorTest, RejectsOptionsOutOfRangeAndABadBelief) {
  EXPECT_THROW(MakeWindow({0, 50.0, 10}), std::invalid_argument);
  EXPECT_THROW(MakeWindow({10, 0.0, 10}), std::invalid_argument);
  EXPECT_THROW(MakeWindow({10, 50.0, 0}), std::invalid_argument);
  filters::Belief bad = Initial();
  bad.covariance(0, 0) = -1.0;
  EXPECT_THROW(WindowEstimator(kOwn, bad, Models(), {}, {}), std::invalid_argument);
}

TEST(WindowEstimatorTest, BadInputIsRefusedAndCounted) {
  WindowEstimator window = MakeWindow();
  double t = 0.0;
  Move(window, 2, t);
  const filters::Belief before = window.Full();
  // Older than the window, a robot outside the state, the own blocks moved
  // by an RMI, a step back in time.
  EXPECT_EQ(window.Update(Range(1.0), t - 1.0).status, filters::UpdateStatus::kRejected);
  EXPECT_EQ(window.rejected().at("inter_robot_range/older_than_filter"), 1);
  EXPECT_THROW(window.Update(factors::InterRobotRange<lie::SE2>({kOwn, 0}, {3, 0}, 1.0, 0.0025,
                                                                Eigen::Vector2d::Zero(),
                                                                Eigen::Vector2d::Zero()),
                             t),
               std::invalid_argument);
  EXPECT_THROW(window.ApplyRmi(*Models()[0], kOwn, factors::Se2Rmi{}), std::invalid_argument);
  EXPECT_FALSE(window.Propagate(*Models()[0], kOwn, Eigen::Vector2d(0.0, 1.0), 0.01, t - 0.5));
  EXPECT_EQ(window.rejected().at("propagation/older_than_filter"), 1);
  // A range 10 m off is gated, as the EKF gates it.
  EXPECT_EQ(window.Update(Range(11.0), t).status, filters::UpdateStatus::kGated);
  EXPECT_EQ(window.rejected().at("inter_robot_range/gated"), 1);
  // The same belief (the own inputs now a node of their own: to rounding).
  const filters::Belief after = window.Full();
  EXPECT_LT(after.mean.Minus(before.mean).norm(), 1e-12);
  EXPECT_LT((after.covariance - before.covariance).cwiseAbs().maxCoeff(),
            1e-12 * before.covariance.cwiseAbs().maxCoeff());
}

// Each robot keeps K key nodes; a node off the grid leaves when the next
// comes; a range moves the belief and shrinks its variance.
TEST(WindowEstimatorTest, KeepsKKeyNodesPerRobot) {
  WindowEstimator window = MakeWindow({3, 50.0, 10});
  double t = 0.0;
  for (int epoch = 0; epoch < 10; ++epoch) {
    Move(window, 2, t);  // a neighbour node at every 20 ms: on the grid
    const filters::Belief before = window.Full();
    ASSERT_EQ(window.Update(Range(1.0 + 0.001 * epoch), t).status, filters::UpdateStatus::kApplied);
    const filters::Belief after = window.Full();
    EXPECT_LT(after.covariance.trace(), before.covariance.trace());
    EXPECT_LE(window.num_nodes(), 2 * 3);
  }
  EXPECT_EQ(window.num_nodes(), 2 * 3);
  // Off the grid (t + 10 ms): kept until the robot's next node.
  Move(window, 1, t);
  EXPECT_EQ(window.num_nodes(), 2 * 3 + 1);
  Move(window, 1, t);
  EXPECT_EQ(window.num_nodes(), 2 * 3);
  EXPECT_GT(window.solves(), 0);
}

TEST(WindowEstimatorTest, ABeliefSetIsTheBeliefReadBack) {
  WindowEstimator window = MakeWindow();
  double t = 0.0;
  Move(window, 2, t);
  ASSERT_EQ(window.Update(Range(1.0), t).status, filters::UpdateStatus::kApplied);
  filters::Belief set = window.Full();
  set.mean = set.mean.Plus(Eigen::VectorXd::Constant(6, 0.01));
  set.covariance *= 0.5;
  window.SetBelief(set);
  const filters::Belief read = window.Full();
  EXPECT_LT(read.mean.Minus(set.mean).norm(), 1e-12);
  EXPECT_LT((read.covariance - set.covariance).cwiseAbs().maxCoeff(),
            1e-9 * set.covariance.cwiseAbs().maxCoeff());
  EXPECT_EQ(window.num_nodes(), 2);  // restarted: one node per robot
  filters::Belief other = set;
  other.mean.Remove({kNeighbour, 0});
  other.covariance = set.covariance.topLeftCorner(3, 3);
  EXPECT_THROW(window.SetBelief(other), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::consensus
