#include "consensus/agent.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <glog/logging.h>

#include "lie/matrix_checks.h"

namespace dclipse::consensus {
namespace {

std::unique_ptr<StateEstimator> MakeEstimator(int id, const filters::Belief& initial,
                                              const TeamModels& models,
                                              const AgentOptions& options) {
  if (options.window) {
    return std::make_unique<WindowEstimator>(id, initial, models, *options.window, options.ekf);
  }
  return std::make_unique<EkfEstimator>(initial, 0.0, options.ekf);
}

}  // namespace

Agent::Agent(int id, std::vector<int> robots, const filters::Belief& initial, TeamModels models,
             AgentOptions options)
    : id_(id), robots_(std::move(robots)), models_(std::move(models)) {
  RequireOneKind(models_, "Agent " + std::to_string(id_));
  if (!std::is_sorted(robots_.begin(), robots_.end()) || !Holds(id_) || robots_.front() < 1 ||
      robots_.back() > num_robots()) {
    throw std::invalid_argument("Agent " + std::to_string(id_) +
                                ": the full state must be ascending robots of the team and hold "
                                "the agent");
  }
  estimator_ = MakeEstimator(id_, initial, models_, options);
  preintegrator_ = Model(id_).MakePreintegrator();
  preintegrator_->Reset(estimator_->state(), id_, 0.0);
  for (int r : robots_) block_time_[r] = 0.0;
}

std::vector<lie::BlockKey> Agent::Keys(const std::vector<int>& robots) const {
  std::vector<lie::BlockKey> keys;
  for (int r : robots) {
    for (const lie::BlockKey& key : Model(r).Keys(r)) keys.push_back(key);
  }
  return keys;
}

bool Agent::Holds(int robot) const {
  return std::binary_search(robots_.begin(), robots_.end(), robot);
}

double Agent::BlockTime(int robot) const { return block_time_.at(robot); }

void Agent::OnInput(const Input& u, double dt, double t) {
  // Checked here, so that neither the model nor the preintegrator throws on
  // a bad sample after the other has taken it.
  // (The filter checks t.)
  if (!lie::AllFinite(u) || !std::isfinite(dt) || !(dt > 0.0)) {
    Reject("input",
           {"non_finite", "input or dt = " + std::to_string(dt) + " is not finite (or dt <= 0)"});
    return;
  }
  // A step the estimator refuses (counted by it) is not shared either.
  if (!estimator_->Propagate(Model(id_), id_, u, dt, t)) return;
  preintegrator_->Integrate(u, dt);
  block_time_[id_] = t;
}

std::optional<RmiMessage> Agent::TakeRmi(double t) {
  if (preintegrator_->num_steps() == 0) return std::nullopt;
  RmiMessage message;
  message.sender = id_;
  message.time = t;
  message.rmi = preintegrator_->rmi();
  // The next RMI starts where this one ends: at the own blocks' time (the
  // last input), which the broadcast time t may be later than.
  preintegrator_->Reset(estimator_->state(), id_, BlockTime(id_));
  return message;
}

bool Agent::PropagateWithRmi(int robot, const Rmi& rmi) {
  if (!estimator_->ApplyRmi(Model(robot), robot, rmi)) return false;
  block_time_[robot] = EndTime(rmi);
  return true;
}

bool Agent::OnRmi(const RmiMessage& message) {
  MessageProblem problem = Check(message, num_robots());
  if (problem.ok() && (!Holds(message.sender) || message.sender == id_)) {
    problem = {"unknown_block", "agent " + std::to_string(id_) + " does not hold robot " +
                                    std::to_string(message.sender)};
  }
  if (problem.ok() && KindOf(message.rmi) != Model(id_).rmi_kind()) {
    problem = {"malformed", "an RMI of kind " +
                                std::to_string(static_cast<int>(KindOf(message.rmi))) +
                                " for robots of kind " +
                                std::to_string(static_cast<int>(Model(id_).rmi_kind()))};
  }
  // An RMI covers inputs before its broadcast: one that ends later would
  // carry a neighbour into the future.
  if (problem.ok() && EndTime(message.rmi) > message.time + kSameInstant) {
    problem = {"malformed", "RMI ends at " + std::to_string(EndTime(message.rmi)) +
                                ", after its broadcast at " + std::to_string(message.time)};
  }
  // An RMI covers the time since the sender's previous one: one that starts
  // before the block's time (a repeat, or an overlap) would apply motion
  // twice.
  const double start_time = StartTime(message.rmi);
  if (problem.ok() && start_time < BlockTime(message.sender) - kSameInstant) {
    problem = {"older_than_state", "RMI starts at " + std::to_string(start_time) +
                                       ", the block is at " +
                                       std::to_string(BlockTime(message.sender))};
  }
  if (!problem.ok()) {
    Reject("rmi", problem);
    return false;
  }
  BringForward(message.sender, start_time);
  return PropagateWithRmi(message.sender, message.rmi);
}

std::optional<Rmi> Agent::ZeroRmiTo(int robot, double t) const {
  const double gap = t - BlockTime(robot);
  if (robot == id_ || gap <= kSameInstant) return std::nullopt;
  return Model(robot).ZeroRmi(BlockTime(robot), gap);
}

void Agent::BringForward(int robot, double t) {
  if (const std::optional<Rmi> rmi = ZeroRmiTo(robot, t)) PropagateWithRmi(robot, *rmi);
}

filters::Belief Agent::BeliefAt(double t) const {
  EkfEstimator ekf(estimator_->Full(), time(), filters::EkfOptions{});
  for (int robot : robots_) {
    if (const std::optional<Rmi> rmi = ZeroRmiTo(robot, t)) ekf.ApplyRmi(Model(robot), robot, *rmi);
  }
  return ekf.Full();
}

void Agent::CatchUp(double t) {
  for (int r : robots_) BringForward(r, t);
}

bool Agent::OnMeasurement(const factors::Factor& factor, double t) {
  for (const factors::BlockSpec& spec : factor.blocks()) {
    if (!Holds(spec.key.robot)) return false;
  }
  for (const factors::BlockSpec& spec : factor.blocks()) BringForward(spec.key.robot, t);
  estimator_->Update(factor, t);
  return true;
}

filters::Belief Agent::Marginal(const std::vector<int>& robots) const {
  return estimator_->Marginal(Keys(robots));
}

filters::Belief Agent::FullBelief() const { return estimator_->Full(); }

void Agent::SetBelief(const filters::Belief& belief) { estimator_->SetBelief(belief); }

filters::UpdateResult Agent::ApplyUpdate(const factors::Factor& factor, double t) {
  return estimator_->Update(factor, t);
}

MessageProblem Agent::Inspect(const SharedStateMessage& message, bool require_held) const {
  MessageProblem problem = Check(message, num_robots());
  if (!problem.ok()) return problem;
  if (require_held) {
    for (const lie::CompositeState::Block& block : message.mean.blocks()) {
      if (!estimator_->state().Contains(block.key)) {
        return {"unknown_block",
                "agent " + std::to_string(id_) + " does not hold " + lie::ToString(block.key)};
      }
    }
  }
  if (message.time < time() - kSameInstant) {
    return {"older_than_state",
            "message at " + std::to_string(message.time) + ", agent at " + std::to_string(time())};
  }
  return {};
}

void Agent::Reject(const std::string& kind, const MessageProblem& problem) {
  ++rejected_[kind + "/" + problem.reason];
  LOG_FIRST_N(WARNING, 20) << "agent " << id_ << ": rejected " << kind << " message ("
                           << problem.reason << "): " << problem.detail;
}

std::map<std::string, long> Agent::rejected() const {
  std::map<std::string, long> all = rejected_;
  for (const auto& [key, count] : estimator_->rejected()) all[key] += count;
  return all;
}

}  // namespace dclipse::consensus
