#include "consensus/robot_model.h"

#include <stdexcept>
#include <string>

namespace dclipse::consensus {
namespace {

filters::UnicycleModel::Input UnicycleInput(const Eigen::VectorXd& u) {
  if (u.size() != 2) {
    throw std::invalid_argument("PlanarUnicycleRobot: the input is [omega, v], got " +
                                std::to_string(u.size()) + " values");
  }
  return u;
}

class UnicycleRmiPreintegrator final : public RmiPreintegrator {
 public:
  UnicycleRmiPreintegrator(const filters::UnicycleModel& model, double start_time)
      : preintegrator_(model, start_time) {}
  void Reset(const lie::CompositeState& /*x*/, int /*robot*/, double t) override {
    preintegrator_.Reset(t);
  }
  void Integrate(const Eigen::VectorXd& u, double dt) override {
    preintegrator_.Integrate(UnicycleInput(u), dt);
  }
  int num_steps() const override { return preintegrator_.num_steps(); }
  const Rmi& rmi() const override { return preintegrator_.rmi(); }

 private:
  filters::UnicyclePreintegrator preintegrator_;
};

}  // namespace

PlanarUnicycleRobot::PlanarUnicycleRobot(filters::UnicycleModel model,
                                         Eigen::Vector3d zero_rmi_variance_rate)
    : model_(std::move(model)), zero_rmi_variance_rate_(std::move(zero_rmi_variance_rate)) {}

std::vector<lie::BlockKey> PlanarUnicycleRobot::Keys(int robot) const {
  return {lie::BlockKey{robot, 0}};
}

filters::Propagation PlanarUnicycleRobot::Propagate(const lie::CompositeState& x, int robot,
                                                    const Eigen::VectorXd& u, double dt) const {
  return model_.Propagate(x, robot, UnicycleInput(u), dt);
}

std::unique_ptr<RmiPreintegrator> PlanarUnicycleRobot::MakePreintegrator(double start_time) const {
  return std::make_unique<UnicycleRmiPreintegrator>(model_, start_time);
}

filters::Propagation PlanarUnicycleRobot::ApplyRmi(const lie::CompositeState& x, int robot,
                                                   const Rmi& rmi) const {
  return filters::ApplyRmi(x, robot, rmi);
}

Rmi PlanarUnicycleRobot::ZeroRmi(double start_time, double duration) const {
  return filters::UnicyclePreintegrator::Zero(start_time, duration, zero_rmi_variance_rate_);
}

}  // namespace dclipse::consensus
