#include "filters/preintegration.h"

#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "filters/input_checks.h"
#include "lie/matrix_checks.h"

namespace dclipse::filters {
namespace {

void CheckStartTime(double start_time, const char* where) {
  if (!std::isfinite(start_time)) {
    std::ostringstream message;
    message << where << ": start_time must be finite, got " << start_time;
    throw std::invalid_argument(message.str());
  }
}

void CheckDuration(double duration, const char* where) {
  internal::CheckNonNegative(duration, where, "duration");
}

template <class Derived>
void CheckVarianceRate(const Eigen::MatrixBase<Derived>& rate, const char* where) {
  lie::RequireFinite(rate, where, "variance_rate");
  if ((rate.array() < 0.0).any()) {
    std::ostringstream message;
    message << where << ": variance_rate must be >= 0, got [" << rate.transpose() << "]";
    throw std::invalid_argument(message.str());
  }
}

// Q_pq <- A Q_pq A^T + Q with one step's A and Q over the whole RMI
// covariance (the filter's covariance step). Throws std::invalid_argument,
// leaving the covariance unchanged, when the step cannot be applied: A or Q
// not finite (e.g. a huge input, or a dt so small that s^2 / dt overflows)
// or the product overflowing.
template <int N>
void PropagateRmiCovariance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& q,
                            CovariancePropagator* propagator,
                            Eigen::Matrix<double, N, N>* covariance, const char* where) {
  static const std::vector<int> kAllIndices = [] {
    std::vector<int> indices(N);
    std::iota(indices.begin(), indices.end(), 0);
    return indices;
  }();
  if (propagator->Apply(a, q, kAllIndices, *covariance) != CovariancePropagator::Result::kApplied) {
    std::ostringstream message;
    message << where << ": the step's Jacobian or noise is not finite, or propagating the RMI "
            << "covariance with them overflows (input or 1/dt too large)";
    throw std::invalid_argument(message.str());
  }
}

void CheckRmi(const Se2Rmi& rmi, const char* where) {
  lie::RequireFinite(rmi.delta, where, "RMI delta");
  lie::RequireFinite(rmi.covariance, where, "RMI covariance");
  CheckDuration(rmi.duration, where);
}

void CheckRmi(const ImuRmi& rmi, const char* where) {
  lie::RequireFinite(rmi.delta, where, "RMI delta");
  lie::RequireFinite(rmi.covariance, where, "RMI covariance");
  lie::RequireFinite(rmi.bias_jacobian, where, "RMI bias Jacobian");
  lie::RequireFinite(rmi.bias, where, "RMI bias");
  lie::RequireFinite(rmi.gravity, where, "RMI gravity");
  CheckDuration(rmi.duration, where);
}

}  // namespace

UnicyclePreintegrator::UnicyclePreintegrator(const UnicycleModel& model, double start_time)
    : model_(model) {
  Reset(start_time);
}

void UnicyclePreintegrator::Reset(double start_time) {
  CheckStartTime(start_time, "UnicyclePreintegrator::Reset");
  rmi_ = Se2Rmi{};
  rmi_.start_time = start_time;
  num_steps_ = 0;
}

void UnicyclePreintegrator::Integrate(const UnicycleModel::Input& u, double dt) {
  // Everything is computed (and checked) before the RMI changes; the
  // covariance step changes it only when it succeeds.
  step_jacobian_ = model_.StateJacobian(u, dt);
  step_noise_ = model_.ProcessNoise(u, dt);
  const lie::SE2::Element step = lie::SE2::Exp(dt * UnicycleModel::TwistOf(u));
  PropagateRmiCovariance(step_jacobian_, step_noise_, &propagator_, &rmi_.covariance,
                         "UnicyclePreintegrator::Integrate");
  rmi_.delta = rmi_.delta * step;
  rmi_.duration += dt;
  ++num_steps_;
}

Se2Rmi UnicyclePreintegrator::Zero(double start_time, double duration,
                                   const Eigen::Vector3d& variance_rate) {
  CheckStartTime(start_time, "UnicyclePreintegrator::Zero");
  CheckDuration(duration, "UnicyclePreintegrator::Zero");
  CheckVarianceRate(variance_rate, "UnicyclePreintegrator::Zero");
  Se2Rmi rmi;
  rmi.start_time = start_time;
  rmi.duration = duration;
  rmi.covariance = (duration * variance_rate).asDiagonal();
  return rmi;
}

ImuPreintegrator::ImuPreintegrator(const ImuModel& model, const Bias& bias, double start_time)
    : model_(model) {
  Reset(bias, start_time);
}

void ImuPreintegrator::Reset(const Bias& bias, double start_time) {
  CheckStartTime(start_time, "ImuPreintegrator::Reset");
  lie::RequireFinite(bias, "ImuPreintegrator::Reset", "bias");
  rmi_ = ImuRmi{};
  rmi_.bias = bias;
  rmi_.gravity = model_.gravity();
  rmi_.start_time = start_time;
  num_steps_ = 0;
}

void ImuPreintegrator::Integrate(const ImuModel::Input& u, double dt) {
  lie::RequireFinite(u, "ImuPreintegrator::Integrate", "input u = [gyro; accel]");
  // The step's U, A = [[Phi, -J], [0, I]] and Q = L Q_d L^T are the
  // process model's, and Q_pq <- A Q_pq A^T + Q is the filter's covariance
  // step (one implementation of each).
  // Linearize checks u - b and dt; the RMI changes only after the
  // covariance step has succeeded.
  lie::SE23::Element increment;
  step_jacobian_.resize(15, 15);
  step_noise_.resize(15, 15);
  model_.Linearize(u - rmi_.bias, dt, &increment, ImuModel::Matrix15Map(step_jacobian_.data()),
                   ImuModel::Matrix15Map(step_noise_.data()), "ImuPreintegrator::Integrate");
  PropagateRmiCovariance(step_jacobian_, step_noise_, &propagator_, &rmi_.covariance,
                         "ImuPreintegrator::Integrate");
  rmi_.bias_jacobian = step_jacobian_.topLeftCorner<9, 9>() * rmi_.bias_jacobian +
                       step_jacobian_.topRightCorner<9, 6>();
  rmi_.delta = factors::ImuCompose(rmi_.delta, increment, dt, Eigen::Vector3d::Zero());
  rmi_.duration += dt;
  ++num_steps_;
}

ImuRmi ImuPreintegrator::Zero(double start_time, double duration, const VarianceRate& variance_rate,
                              const Eigen::Vector3d& gravity) {
  CheckStartTime(start_time, "ImuPreintegrator::Zero");
  CheckDuration(duration, "ImuPreintegrator::Zero");
  CheckVarianceRate(variance_rate, "ImuPreintegrator::Zero");
  lie::RequireFinite(gravity, "ImuPreintegrator::Zero", "gravity");
  ImuRmi rmi;
  rmi.start_time = start_time;
  rmi.duration = duration;
  rmi.gravity = gravity;
  rmi.covariance = (duration * variance_rate).asDiagonal();
  return rmi;
}

Propagation ApplyRmi(int robot, const lie::SE2::Element& x_p, const Se2Rmi& rmi) {
  Propagation propagation;
  ApplyRmi(robot, x_p, rmi, &propagation);
  return propagation;
}

Propagation ApplyRmi(const lie::CompositeState& state, int robot, const Se2Rmi& rmi) {
  return ApplyRmi(robot, state.Get<lie::SE2>(lie::BlockKey{robot, 0}), rmi);
}

Propagation ApplyRmi(int robot, const ImuState& x_p, const ImuRmi& rmi) {
  Propagation propagation;
  ApplyRmi(robot, x_p, rmi, &propagation);
  return propagation;
}

Propagation ApplyRmi(const lie::CompositeState& state, int robot, const ImuRmi& rmi) {
  return ApplyRmi(robot, GetImuState(state, robot), rmi);
}

void ApplyRmi(int robot, const lie::SE2::Element& x_p, const Se2Rmi& rmi, Propagation* out) {
  lie::RequireFinite(x_p, "ApplyRmi", "state");
  CheckRmi(rmi, "ApplyRmi");
  out->keys.assign(1, lie::BlockKey{robot, 0});
  out->values.resize(1);
  SetValueInPlace<lie::SE2>(rmi.Predict(x_p), &out->values[0]);
  out->jacobian = rmi.StateJacobian();
  out->noise = rmi.covariance;
}

void ApplyRmi(const lie::CompositeState& state, int robot, const Se2Rmi& rmi, Propagation* out) {
  ApplyRmi(robot, state.Get<lie::SE2>(lie::BlockKey{robot, 0}), rmi, out);
}

void ApplyRmi(int robot, const ImuState& x_p, const ImuRmi& rmi, Propagation* out) {
  lie::RequireFinite(x_p.pose, "ApplyRmi", "state pose");
  lie::RequireFinite(x_p.bias, "ApplyRmi", "state bias");
  CheckRmi(rmi, "ApplyRmi");
  out->keys.assign({lie::BlockKey{robot, 0}, lie::BlockKey{robot, 1}});
  out->values.resize(2);
  SetValueInPlace<lie::SE23>(rmi.PredictPose(x_p.pose, x_p.bias), &out->values[0]);
  SetValueInPlace<lie::EuclideanX>(x_p.bias, &out->values[1]);
  out->jacobian.setIdentity(15, 15);
  out->jacobian.topLeftCorner<9, 9>() = rmi.PoseJacobian(x_p.bias);
  out->jacobian.topRightCorner<9, 6>() = rmi.CorrectedBiasJacobian(x_p.bias);
  out->noise = rmi.covariance;
}

void ApplyRmi(const lie::CompositeState& state, int robot, const ImuRmi& rmi, Propagation* out) {
  ApplyRmi(robot, GetImuState(state, robot), rmi, out);
}

}  // namespace dclipse::filters
