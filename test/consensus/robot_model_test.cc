// The robot models of the consensus layer on the IMU quadrotor: an RMI sent
// over the wire and applied by a neighbour gives the neighbour the sender's
// own belief of itself; RMIs of another kind are rejected; the zero RMI
// widens a neighbour that sent nothing.
#include "consensus/robot_model.h"

#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "consensus/agent.h"
#include "consensus/bus.h"

namespace dclipse::consensus {
namespace {

using lie::SE23;

const filters::ImuNoise kNoise{0.01, 0.05, 0.002, 0.02};

std::shared_ptr<const ImuRobot> Quadrotor() {
  filters::ImuPreintegrator::VarianceRate rate;
  rate << 1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 1.0, 1.0, 1.0, 1e-6, 1e-6, 1e-6, 1e-4, 1e-4, 1e-4;
  return std::make_shared<ImuRobot>(filters::ImuModel(kNoise), rate);
}

// Two quadrotors that hold each other, with one shared initial belief.
filters::Belief InitialBelief() {
  std::mt19937 rng(5);
  lie::CompositeState x;
  filters::ImuPreintegrator::Bias bias;
  bias << 0.01, -0.02, 0.005, 0.1, -0.05, 0.2;
  for (int r = 1; r <= 2; ++r) {
    x.Add<SE23>({r, 0}, SE23::Random(rng));
    x.Add<lie::EuclideanX>({r, 1}, bias * r);
  }
  Eigen::VectorXd sigmas(30);
  sigmas << Eigen::VectorXd::Constant(9, 0.05), Eigen::VectorXd::Constant(6, 0.01),
      Eigen::VectorXd::Constant(9, 0.02), Eigen::VectorXd::Constant(6, 0.005);
  Eigen::MatrixXd p = sigmas.array().square().matrix().asDiagonal();
  p(0, 20) = p(20, 0) = 0.2 * 0.05 * 0.02;  // some cross-covariance between the robots
  return {x, p};
}

filters::ImuModel::Input Input(int k) {
  filters::ImuModel::Input u;
  u << 0.3 * std::sin(0.1 * k), -0.2, 0.5, 0.4, 0.1 * std::cos(0.05 * k), 9.9;
  return u;
}

void ExpectSameBelief(const filters::Belief& a, const filters::Belief& b, double tol) {
  EXPECT_LE(a.mean.Minus(b.mean).norm(), tol);
  EXPECT_LE((a.covariance - b.covariance).cwiseAbs().maxCoeff(), tol);
}

TEST(ImuRobotTest, AnRmiOverTheWireGivesTheNeighbourTheSendersOwnBelief) {
  const auto robot = Quadrotor();
  Agent sender(1, {1, 2}, InitialBelief(), SameModel(robot, 2));
  Agent receiver(2, {1, 2}, InitialBelief(), SameModel(robot, 2));
  MessageBus bus;
  double t = 0.0;
  for (int interval = 0; interval < 3; ++interval) {  // three RMIs, each Reset at the bias
    for (int k = 0; k < 40; ++k) {
      t += 0.005;
      sender.OnInput(Input(40 * interval + k), 0.005, t);
    }
    const std::optional<RmiMessage> rmi = sender.TakeRmi(t);
    ASSERT_TRUE(rmi.has_value());
    ASSERT_EQ(KindOf(rmi->rmi), RmiKind::kImu);
    ASSERT_TRUE(receiver.OnRmi(bus.Send(*rmi, {receiver.id()}).message));
    // Mean and covariance of both robots' blocks and their cross terms.
    ExpectSameBelief(receiver.FullBelief(), sender.FullBelief(), 1e-9);
  }
  EXPECT_EQ(bus.stats().bytes, 3 * 1575);
  EXPECT_TRUE(receiver.rejected().empty());
}

TEST(ImuRobotTest, RmisOfAnotherKindAreRejectedAndChangeNothing) {
  Agent receiver(2, {1, 2}, InitialBelief(), SameModel(Quadrotor(), 2));
  const filters::Belief before = receiver.FullBelief();
  RmiMessage planar;
  planar.sender = 1;
  planar.time = 0.1;
  factors::Se2Rmi se2;
  se2.duration = 0.1;
  se2.covariance = 1e-6 * Eigen::Matrix3d::Identity();
  planar.rmi = se2;
  EXPECT_FALSE(receiver.OnRmi(planar));
  const filters::Belief after = receiver.FullBelief();
  for (const lie::CompositeState::Block& block : before.mean.blocks()) {
    const lie::BlockValue& value = after.mean.GetBlock(block.key).value;
    EXPECT_EQ(Eigen::Map<const Eigen::VectorXd>(lie::AmbientData(value), lie::AmbientSize(value)),
              Eigen::Map<const Eigen::VectorXd>(lie::AmbientData(block.value),
                                                lie::AmbientSize(block.value)));
  }
  EXPECT_EQ(after.covariance, before.covariance);
  EXPECT_EQ(receiver.rejected().at("rmi/malformed"), 1);
}

TEST(ImuRobotTest, TheZeroRmiWidensANeighbourThatSentNothing) {
  Agent agent(2, {1, 2}, InitialBelief(), SameModel(Quadrotor(), 2));
  const filters::Belief before = agent.Marginal({1});
  agent.CatchUp(0.5);
  EXPECT_DOUBLE_EQ(agent.BlockTime(1), 0.5);
  const filters::Belief after = agent.Marginal({1});
  // Free fall under gravity for 0.5 s, and every tangent direction widened.
  const Eigen::Vector3d v0 = before.mean.Get<SE23>({1, 0}).block<3, 1>(0, 3);
  const Eigen::Vector3d v1 = after.mean.Get<SE23>({1, 0}).block<3, 1>(0, 3);
  EXPECT_LT((v1 - v0 - 0.5 * factors::DefaultGravity()).norm(), 1e-12);
  EXPECT_GT((after.covariance - before.covariance).diagonal().minCoeff(), 0.0);
}

TEST(ImuRobotTest, InputsOfTheWrongSizeAreRejectedNamingTheModel) {
  const auto robot = Quadrotor();
  const filters::Belief belief = InitialBelief();
  try {
    robot->Propagate(belief.mean, 1, Eigen::Vector2d(0.1, 1.0), 0.01);
    ADD_FAILURE() << "accepted a 2-vector";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ImuRobot: the input is [gyro (3); accel (3)], got 2"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(robot->Keys(3), (std::vector<lie::BlockKey>{{3, 0}, {3, 1}}));
}

}  // namespace
}  // namespace dclipse::consensus
