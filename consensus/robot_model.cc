#include "consensus/robot_model.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "factors/bias_random_walk.h"
#include "factors/relative_motion.h"

namespace dclipse::consensus {
namespace {

// The fixed-size input of a model from the layer's runtime one.
template <class ModelInput>
ModelInput SizedInput(const Input& u, const char* model, const char* names) {
  if (u.size() != ModelInput::RowsAtCompileTime) {
    throw std::invalid_argument(std::string(model) + ": the input is " + names + ", got " +
                                std::to_string(u.size()) + " values");
  }
  return u;
}

// The RMI of a kind, or an error naming the robot model.
template <class R>
const R& RmiOf(const Rmi& rmi, const char* model) {
  const R* r = std::get_if<R>(&rmi);
  if (r == nullptr) throw std::invalid_argument(std::string(model) + ": an RMI of another kind");
  return *r;
}

// A filters/ preintegrator (UnicyclePreintegrator or ImuPreintegrator) as
// the layer's RmiPreintegrator.
template <class Preintegrator>
class RmiPreintegratorOf final : public RmiPreintegrator {
 public:
  using ModelInput = typename std::decay_t<decltype(std::declval<Preintegrator>().model())>::Input;

  RmiPreintegratorOf(Preintegrator preintegrator, const char* model, const char* input_names)
      : preintegrator_(std::move(preintegrator)), model_(model), input_names_(input_names) {}
  void Reset(const lie::CompositeState& x, int robot, double t) override {
    if constexpr (std::is_same_v<Preintegrator, filters::ImuPreintegrator>) {
      preintegrator_.Reset(filters::GetImuState(x, robot).bias, t);
    } else {
      preintegrator_.Reset(t);
    }
  }
  void Integrate(const Input& u, double dt) override {
    preintegrator_.Integrate(SizedInput<ModelInput>(u, model_, input_names_), dt);
  }
  int num_steps() const override { return preintegrator_.num_steps(); }
  Rmi rmi() const override { return preintegrator_.rmi(); }

 private:
  Preintegrator preintegrator_;
  const char* model_;
  const char* input_names_;
};

constexpr char kPlanarName[] = "PlanarUnicycleRobot";
constexpr char kPlanarInput[] = "[omega, v]";
constexpr char kImuName[] = "ImuRobot";
constexpr char kImuInput[] = "[gyro (3); accel (3)]";

}  // namespace

PlanarUnicycleRobot::PlanarUnicycleRobot(filters::UnicycleModel model,
                                         Eigen::Vector3d zero_rmi_variance_rate)
    : model_(std::move(model)), zero_rmi_variance_rate_(std::move(zero_rmi_variance_rate)) {}

std::vector<lie::BlockKey> PlanarUnicycleRobot::Keys(int robot) const {
  return {lie::BlockKey{robot, 0}};
}

void PlanarUnicycleRobot::Propagate(const lie::CompositeState& x, int robot, const Input& u,
                                    double dt, filters::Propagation* out) const {
  model_.Propagate(
      x, robot, SizedInput<filters::UnicycleModel::Input>(u, kPlanarName, kPlanarInput), dt, out);
}

std::unique_ptr<RmiPreintegrator> PlanarUnicycleRobot::MakePreintegrator() const {
  return std::make_unique<RmiPreintegratorOf<filters::UnicyclePreintegrator>>(
      filters::UnicyclePreintegrator(model_), kPlanarName, kPlanarInput);
}

void PlanarUnicycleRobot::ApplyRmi(const lie::CompositeState& x, int robot, const Rmi& rmi,
                                   filters::Propagation* out) const {
  filters::ApplyRmi(x, robot, RmiOf<factors::Se2Rmi>(rmi, kPlanarName), out);
}

Rmi PlanarUnicycleRobot::ZeroRmi(double start_time, double duration) const {
  return filters::UnicyclePreintegrator::Zero(start_time, duration, zero_rmi_variance_rate_);
}

std::vector<std::shared_ptr<const factors::Factor>> PlanarUnicycleRobot::RmiFactors(
    int robot, int step_p, int step_q, const Rmi& rmi) const {
  return {std::make_shared<factors::RelativeMotion>(lie::BlockKey{robot, 0, step_p},
                                                    lie::BlockKey{robot, 0, step_q},
                                                    RmiOf<factors::Se2Rmi>(rmi, kPlanarName))};
}

ImuRobot::ImuRobot(filters::ImuModel model,
                   filters::ImuPreintegrator::VarianceRate zero_rmi_variance_rate)
    : model_(std::move(model)), zero_rmi_variance_rate_(std::move(zero_rmi_variance_rate)) {}

std::vector<lie::BlockKey> ImuRobot::Keys(int robot) const {
  return {lie::BlockKey{robot, 0}, lie::BlockKey{robot, 1}};
}

void ImuRobot::Propagate(const lie::CompositeState& x, int robot, const Input& u, double dt,
                         filters::Propagation* out) const {
  model_.Propagate(x, robot, SizedInput<filters::ImuModel::Input>(u, kImuName, kImuInput), dt, out);
}

std::unique_ptr<RmiPreintegrator> ImuRobot::MakePreintegrator() const {
  return std::make_unique<RmiPreintegratorOf<filters::ImuPreintegrator>>(
      filters::ImuPreintegrator(model_), kImuName, kImuInput);
}

void ImuRobot::ApplyRmi(const lie::CompositeState& x, int robot, const Rmi& rmi,
                        filters::Propagation* out) const {
  filters::ApplyRmi(x, robot, RmiOf<factors::ImuRmi>(rmi, kImuName), out);
}

Rmi ImuRobot::ZeroRmi(double start_time, double duration) const {
  return filters::ImuPreintegrator::Zero(start_time, duration, zero_rmi_variance_rate_,
                                         model_.gravity());
}

std::vector<std::shared_ptr<const factors::Factor>> ImuRobot::RmiFactors(int robot, int step_p,
                                                                         int step_q,
                                                                         const Rmi& rmi) const {
  // The discrete IMU model puts no noise of its own on the position (it
  // enters through the velocity), so a one-step RMI's navigation covariance
  // has rank 6; a factor needs it positive definite. As GTSAM's
  // PreintegrationParams::integrationCovariance, a position integration
  // variance of 1e-8 m^2 per second of the interval is added, ~1e-6 of the
  // accelerometer's contribution over one 200 Hz step.
  constexpr double kIntegrationVarianceRate = 1e-8;  // m^2/s
  factors::ImuRmi imu = RmiOf<factors::ImuRmi>(rmi, kImuName);
  imu.covariance.block<3, 3>(6, 6).diagonal().array() += kIntegrationVarianceRate * imu.duration;
  const lie::BlockKey pose_p{robot, 0, step_p}, bias_p{robot, 1, step_p};
  const lie::BlockKey pose_q{robot, 0, step_q}, bias_q{robot, 1, step_q};
  return {std::make_shared<factors::ImuRelativeMotion>(pose_p, bias_p, pose_q, imu),
          std::make_shared<factors::BiasRandomWalk>(bias_p, bias_q,
                                                    imu.covariance.bottomRightCorner<6, 6>())};
}

TeamModels SameModel(std::shared_ptr<const RobotModel> model, int num_robots) {
  return TeamModels(static_cast<size_t>(std::max(num_robots, 0)), std::move(model));
}

void RequireOneKind(const TeamModels& models, const std::string& who) {
  if (models.empty()) throw std::invalid_argument(who + ": no robot models");
  for (size_t k = 0; k < models.size(); ++k) {
    if (models[k] == nullptr) {
      throw std::invalid_argument(who + ": no model for robot " + std::to_string(k + 1));
    }
    if (models[k]->rmi_kind() != models.front()->rmi_kind()) {
      throw std::invalid_argument(who + ": robot " + std::to_string(k + 1) +
                                  " is of another kind than robot 1");
    }
  }
}

}  // namespace dclipse::consensus
