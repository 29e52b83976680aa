// What the consensus layer needs to know about one kind of robot, so that
// the agent (consensus/agent.h) and the protocol (consensus/protocol.h) are
// written once for every kind:
//
//   Keys(r)       the blocks of robot r's state in a composite state, e.g.
//                 (r, 0) for a planar pose;
//   Propagate     the process model for the robot's own interoceptive input
//                 u held over dt (ARCHITECTURE.md, "Data flow": propagation);
//   preintegrator the RMI of its inputs since the last broadcast, Eq.
//                 (neigh_odom), which it shares;
//   ApplyRmi      a neighbour's blocks propagated with the RMI it sent;
//   ZeroRmi       the RMI of a neighbour that sent none over an interval
//                 (the paper's "zero RMI", filters/preintegration.h), from the
//                 robot's motion envelope;
//   RmiFactors    the factors an RMI puts between the robot's blocks at two
//                 key frames of a batch or window problem.
//
// The measurement side needs nothing here: a sensor's reading reaches the
// agent as a factors::Factor over the blocks it involves.
//
// The two kinds: PlanarUnicycleRobot, the planar robot of the paper's
// simulations (an SE(2) pose, gyro + wheel odometry, the planar RMI), and
// ImuRobot, the quadrotor of its experiment (an SE_2(3) extended pose and
// IMU biases, the IMU RMI with its bias Jacobian).
#ifndef DCLIPSE_CONSENSUS_ROBOT_MODEL_H_
#define DCLIPSE_CONSENSUS_ROBOT_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "consensus/messages.h"
#include "factors/factor.h"
#include "filters/imu.h"
#include "filters/preintegration.h"
#include "filters/propagation.h"
#include "filters/unicycle.h"
#include "lie/composite.h"

namespace dclipse::consensus {

// A robot's interoceptive input sample (odometry [omega, v], IMU [gyro;
// accel]): a reference, so that a fixed-size sample passes without a copy.
using Input = Eigen::Ref<const Eigen::VectorXd>;

// The running preintegration of one robot's own inputs.
class RmiPreintegrator {
 public:
  virtual ~RmiPreintegrator() = default;
  // Starts a new interval at t from the robot's current estimate in x (the
  // IMU's: integrated at its current bias estimate).
  virtual void Reset(const lie::CompositeState& x, int robot, double t) = 0;
  // Appends one step of input u held over dt; throws std::invalid_argument
  // (and changes nothing) on a bad input.
  virtual void Integrate(const Input& u, double dt) = 0;
  virtual int num_steps() const = 0;
  // The RMI since the last Reset.
  virtual Rmi rmi() const = 0;
};

class RobotModel {
 public:
  virtual ~RobotModel() = default;
  virtual std::vector<lie::BlockKey> Keys(int robot) const = 0;
  // Throws std::invalid_argument if u has the wrong size. Written into *out,
  // reusing its storage (filters/propagation.h), and unchanged when it throws.
  virtual void Propagate(const lie::CompositeState& x, int robot, const Input& u, double dt,
                         filters::Propagation* out) const = 0;
  filters::Propagation Propagate(const lie::CompositeState& x, int robot, const Input& u,
                                 double dt) const {
    filters::Propagation propagation;
    Propagate(x, robot, u, dt, &propagation);
    return propagation;
  }
  // A preintegrator to Reset before its first step.
  virtual std::unique_ptr<RmiPreintegrator> MakePreintegrator() const = 0;
  // The kind of RMI this robot shares and accepts.
  virtual RmiKind rmi_kind() const = 0;
  // Throws std::invalid_argument for an RMI of another kind (callers check
  // rmi_kind() first) or non-finite values. Written into *out as Propagate.
  virtual void ApplyRmi(const lie::CompositeState& x, int robot, const Rmi& rmi,
                        filters::Propagation* out) const = 0;
  filters::Propagation ApplyRmi(const lie::CompositeState& x, int robot, const Rmi& rmi) const {
    filters::Propagation propagation;
    ApplyRmi(x, robot, rmi, &propagation);
    return propagation;
  }
  virtual Rmi ZeroRmi(double start_time, double duration) const = 0;
  // The factors of an RMI between the robot's blocks at key frames step_p
  // and step_q (lie::BlockKey::step); throws std::invalid_argument for an
  // RMI of another kind.
  virtual std::vector<std::shared_ptr<const factors::Factor>> RmiFactors(int robot, int step_p,
                                                                         int step_q,
                                                                         const Rmi& rmi) const = 0;
};

// A planar robot: pose (r, 0) on SE(2), the unicycle process model with gyro
// and wheel-odometry input u = [omega, v] (filters/unicycle.h).
class PlanarUnicycleRobot final : public RobotModel {
 public:
  // `zero_rmi_variance_rate`: per-second variance of the robot's unknown
  // motion, tangent [heading, x, y] (e.g. (max turn rate)^2, (max speed)^2).
  PlanarUnicycleRobot(filters::UnicycleModel model, Eigen::Vector3d zero_rmi_variance_rate);

  std::vector<lie::BlockKey> Keys(int robot) const override;
  using RobotModel::ApplyRmi;
  using RobotModel::Propagate;
  void Propagate(const lie::CompositeState& x, int robot, const Input& u, double dt,
                 filters::Propagation* out) const override;
  std::unique_ptr<RmiPreintegrator> MakePreintegrator() const override;
  RmiKind rmi_kind() const override { return RmiKind::kPlanar; }
  void ApplyRmi(const lie::CompositeState& x, int robot, const Rmi& rmi,
                filters::Propagation* out) const override;
  Rmi ZeroRmi(double start_time, double duration) const override;
  // factors::RelativeMotion between the poses.
  std::vector<std::shared_ptr<const factors::Factor>> RmiFactors(int robot, int step_p, int step_q,
                                                                 const Rmi& rmi) const override;

  // What it was built from (a robot's stream records them,
  // experiments/robot_stream.h).
  const filters::UnicycleModel& model() const { return model_; }
  const Eigen::Vector3d& zero_rmi_variance_rate() const { return zero_rmi_variance_rate_; }

 private:
  filters::UnicycleModel model_;
  Eigen::Vector3d zero_rmi_variance_rate_;
};

// A robot with an IMU: extended pose (r, 0) on SE_2(3) and biases
// [gyro; accel] (r, 1) in R^6, the IMU process model with input
// u = [gyro; accel] (filters/imu.h), RMIs integrated at the current bias
// estimate and applied with the first-order bias correction
// (filters/preintegration.h).
class ImuRobot final : public RobotModel {
 public:
  // `zero_rmi_variance_rate`: per-second variance of the robot's unknown
  // motion over [phi; v; r; b_g; b_a].
  ImuRobot(filters::ImuModel model, filters::ImuPreintegrator::VarianceRate zero_rmi_variance_rate);

  std::vector<lie::BlockKey> Keys(int robot) const override;
  using RobotModel::ApplyRmi;
  using RobotModel::Propagate;
  void Propagate(const lie::CompositeState& x, int robot, const Input& u, double dt,
                 filters::Propagation* out) const override;
  std::unique_ptr<RmiPreintegrator> MakePreintegrator() const override;
  RmiKind rmi_kind() const override { return RmiKind::kImu; }
  void ApplyRmi(const lie::CompositeState& x, int robot, const Rmi& rmi,
                filters::Propagation* out) const override;
  Rmi ZeroRmi(double start_time, double duration) const override;
  // factors::ImuRelativeMotion over (pose p, bias p, pose q) and
  // factors::BiasRandomWalk between the biases with the RMI's bias block.
  std::vector<std::shared_ptr<const factors::Factor>> RmiFactors(int robot, int step_p, int step_q,
                                                                 const Rmi& rmi) const override;

  // What it was built from.
  const filters::ImuModel& model() const { return model_; }
  const filters::ImuPreintegrator::VarianceRate& zero_rmi_variance_rate() const {
    return zero_rmi_variance_rate_;
  }

 private:
  filters::ImuModel model_;
  filters::ImuPreintegrator::VarianceRate zero_rmi_variance_rate_;
};

// The models of a team's robots, robot r's at index r - 1, all of one kind
// (their RMI kind); robots of one kind may differ in their noise (e.g. each
// IMU's densities).
using TeamModels = std::vector<std::shared_ptr<const RobotModel>>;

// The same model for each of `num_robots` robots.
TeamModels SameModel(std::shared_ptr<const RobotModel> model, int num_robots);

// Throws std::invalid_argument (message starting with `who`) unless every
// model is set and all are of one kind.
void RequireOneKind(const TeamModels& models, const std::string& who);

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_ROBOT_MODEL_H_
