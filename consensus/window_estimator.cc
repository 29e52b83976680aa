#include "consensus/window_estimator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <glog/logging.h>

#include <Eigen/Cholesky>

#include "factors/prior.h"
#include "lie/matrix_checks.h"

namespace dclipse::consensus {
namespace {

filters::SolveOptions SolveOptionsOf(const WindowOptions& options) {
  filters::SolveOptions solve;
  solve.max_iterations = options.max_iterations;
  solve.linear_algebra = filters::LinearAlgebra::kSparse;
  return solve;
}

// Robot r's blocks of a propagation, in the track's key order.
std::vector<lie::BlockValue> ValuesOf(const filters::Propagation& propagation,
                                      const std::vector<lie::BlockKey>& keys) {
  std::vector<lie::BlockValue> values;
  for (const lie::BlockKey& key : keys) {
    const auto it = std::find(propagation.keys.begin(), propagation.keys.end(), key);
    values.push_back(propagation.values.at(static_cast<size_t>(it - propagation.keys.begin())));
  }
  return values;
}

bool AllFinite(const std::vector<lie::BlockValue>& values) {
  for (const lie::BlockValue& value : values) {
    if (!lie::AllFinite(
            Eigen::Map<const Eigen::VectorXd>(lie::AmbientData(value), lie::AmbientSize(value)))) {
      return false;
    }
  }
  return true;
}

}  // namespace

WindowEstimator::WindowEstimator(int id, const filters::Belief& initial, TeamModels models,
                                 WindowOptions options, filters::EkfOptions gates)
    : id_(id),
      models_(std::move(models)),
      options_(options),
      gate_options_(std::move(gates)),
      gates_(gate_options_),
      state_(initial.mean) {
  if (options_.nodes < 1 || !(options_.node_rate_hz > 0.0) || options_.max_iterations < 1) {
    throw std::invalid_argument(
        "WindowEstimator: nodes and max_iterations must be >= 1 and node_rate_hz > 0, got " +
        std::to_string(options_.nodes) + ", " + std::to_string(options_.max_iterations) + ", " +
        std::to_string(options_.node_rate_hz));
  }
  lie::RequireCovariance(initial.covariance, initial.mean.Dim(), "WindowEstimator",
                         "initial covariance");
  std::vector<int> robots = initial.mean.Robots();
  robots.erase(std::unique(robots.begin(), robots.end()), robots.end());
  for (int robot : robots) tracks_.push_back({robot, models_.at(robot - 1)->Keys(robot), {}});
  own_motion_ = models_.at(id_ - 1)->MakePreintegrator();
  Restart(initial);
}

WindowEstimator::Track& WindowEstimator::TrackOf(int robot) {
  return const_cast<Track&>(static_cast<const WindowEstimator&>(*this).TrackOf(robot));
}

const WindowEstimator::Track& WindowEstimator::TrackOf(int robot) const {
  for (const Track& track : tracks_) {
    if (track.robot == robot) return track;
  }
  throw std::invalid_argument("WindowEstimator: robot " + std::to_string(robot) +
                              " is not in the state");
}

std::vector<lie::BlockKey> WindowEstimator::AtStep(const std::vector<lie::BlockKey>& keys,
                                                   int step) {
  std::vector<lie::BlockKey> out;
  for (const lie::BlockKey& key : keys) out.push_back({key.robot, key.part, step});
  return out;
}

bool WindowEstimator::IsKeyTime(double t) const {
  const double k = t * options_.node_rate_hz;
  return std::abs(k - std::round(k)) < 1e-6;
}

int WindowEstimator::num_nodes() const {
  int count = 0;
  for (const Track& track : tracks_) count += static_cast<int>(track.nodes.size());
  return count;
}

const lie::CompositeState& WindowEstimator::state() const {
  Refresh();
  return state_;
}

void WindowEstimator::Restart(const filters::Belief& belief) {
  graph_ = std::make_unique<filters::FactorGraph>();
  const int step = next_step_++;
  lie::CompositeState mean;
  for (const lie::CompositeState::Block& block : belief.mean.blocks()) {
    const lie::BlockKey key{block.key.robot, block.key.part, step};
    graph_->AddVariable(key, block.value);
    mean.AddValue(key, block.value);
  }
  graph_->AddFactor(std::make_shared<factors::Prior>(std::move(mean), belief.covariance));
  for (Track& track : tracks_) {
    const double t = track.nodes.empty() ? 0.0 : track.nodes.back().time;
    track.nodes.assign(1, Node{step, track.robot == id_ ? own_time_ : t, true});
  }
  state_ = belief.mean;
  own_motion_->Reset(state_, id_, own_time_);
  dirty_ = false;
  gate_covariance_.resize(0, 0);
  linearization_point_.clear();
}

std::vector<lie::BlockKey> WindowEstimator::Latest(const std::vector<lie::BlockKey>& keys) const {
  std::vector<lie::BlockKey> out;
  for (const lie::BlockKey& key : keys) {
    if (!state_.Contains(key)) {
      throw std::invalid_argument("WindowEstimator: block " + lie::ToString(key) +
                                  " is not in the state");
    }
    out.push_back({key.robot, key.part, TrackOf(key.robot).nodes.back().step});
  }
  return out;
}

void WindowEstimator::Refresh() const {
  if (!dirty_) return;
  // One solve, which records where its last step was linearized.
  filters::SolveOptions options = SolveOptionsOf(options_);
  options.record_linearization_point = true;
  filters::SolveSummary solved = graph_->Solve(options);
  linearization_point_ = std::move(solved.linearization_point);
  ++solves_;
  dirty_ = false;
  gate_covariance_.resize(0, 0);
  if (!solved.usable) {
    LOG_FIRST_N(WARNING, 20) << "WindowEstimator " << id_ << ": unusable solve: " << solved.report;
  }
  for (const Track& track : tracks_) {
    for (const lie::BlockKey& key : track.keys) {
      state_.SetValue(key, graph_->Value({key.robot, key.part, track.nodes.back().step}));
    }
  }
  if (own_motion_->num_steps() == 0) return;
  const RobotModel& own = *models_.at(id_ - 1);
  const filters::Propagation moved = own.ApplyRmi(state_, id_, own_motion_->rmi());
  for (size_t i = 0; i < moved.keys.size(); ++i) state_.SetValue(moved.keys[i], moved.values[i]);
}

void WindowEstimator::AddNode(Track& track, double t, const std::vector<lie::BlockValue>& values,
                              const Rmi& rmi) {
  const int previous = track.nodes.back().step;
  const int step = next_step_++;
  for (size_t i = 0; i < track.keys.size(); ++i) {
    const lie::BlockKey key{track.keys[i].robot, track.keys[i].part, step};
    graph_->AddVariable(key, values[i]);
    state_.SetValue(track.keys[i], values[i]);
  }
  const RobotModel& model = *models_.at(track.robot - 1);
  for (auto& factor : model.RmiFactors(track.robot, previous, step, rmi)) {
    graph_->AddFactor(std::move(factor));
  }
  track.nodes.push_back({step, t, IsKeyTime(t)});
  gate_covariance_.resize(0, 0);
  Slide(track);
}

void WindowEstimator::Slide(Track& track) {
  // At the solution: the marginal prior keeps its linearization point.
  const auto marginalize = [&](const Node& node) {
    Refresh();
    const std::vector<lie::BlockKey> keys = AtStep(track.keys, node.step);
    graph_->Marginalize(keys, &linearization_point_);
    for (const lie::BlockKey& key : keys) linearization_point_.erase(key);
  };
  // The node before the new one, off the grid: not kept.
  if (track.nodes.size() >= 2 && !track.nodes[track.nodes.size() - 2].key) {
    marginalize(track.nodes[track.nodes.size() - 2]);
    track.nodes.erase(track.nodes.end() - 2);
  }
  const auto key_nodes = [&] {
    return std::count_if(track.nodes.begin(), track.nodes.end(),
                         [](const Node& node) { return node.key; });
  };
  while (key_nodes() > options_.nodes && track.nodes.size() > 1) {
    marginalize(track.nodes.front());
    track.nodes.pop_front();
  }
}

bool WindowEstimator::Propagate(const RobotModel& model, int robot, const Input& u, double dt,
                                double t) {
  if (!std::isfinite(t) || t < time_ - gate_options_.time_tolerance_s) {
    Count("propagation", "older_than_filter",
          "t = " + std::to_string(t) + " < filter time " + std::to_string(time_));
    return false;
  }
  // From the own blocks as they are; a solve recomputes them from the
  // latest own node moved by own_motion_ (Refresh).
  const filters::Propagation moved = model.Propagate(state_, robot, u, dt);
  if (!AllFinite(moved.values)) {
    Count("propagation", "non_finite", "propagated state");
    return false;
  }
  own_motion_->Integrate(u, dt);
  for (size_t i = 0; i < moved.keys.size(); ++i) state_.SetValue(moved.keys[i], moved.values[i]);
  own_time_ = t;
  time_ = std::max(time_, t);
  return true;
}

bool WindowEstimator::ApplyRmi(const RobotModel& model, int robot, const Rmi& rmi) {
  if (robot == id_) {
    throw std::invalid_argument("WindowEstimator: the own blocks move with the own inputs");
  }
  Track& track = TrackOf(robot);
  const std::vector<lie::BlockValue> values =
      ValuesOf(model.ApplyRmi(state_, robot, rmi), track.keys);
  if (!AllFinite(values)) {
    Count("propagation", "non_finite", "RMI of robot " + std::to_string(robot));
    return false;
  }
  AddNode(track, EndTime(rmi), values, rmi);
  time_ = std::max(time_, EndTime(rmi));
  return true;
}

void WindowEstimator::FlushOwn() {
  if (own_motion_->num_steps() == 0) return;
  Track& track = TrackOf(id_);
  std::vector<lie::BlockValue> values;
  for (const lie::BlockKey& key : track.keys) values.push_back(state_.GetBlock(key).value);
  const Rmi rmi = own_motion_->rmi();
  AddNode(track, own_time_, values, rmi);
  own_motion_->Reset(state_, id_, own_time_);
}

void WindowEstimator::Count(const std::string& type, const std::string& reason,
                            const std::string& detail) {
  filters::CountRejection(rejected_, "WindowEstimator", type, reason, detail);
}

bool WindowEstimator::Gate(const factors::Factor& at_nodes, filters::UpdateResult& result) {
  std::vector<const double*> parameters;
  std::vector<lie::BlockKey> keys;
  for (const factors::BlockSpec& spec : at_nodes.blocks()) {
    parameters.push_back(lie::AmbientData(graph_->Value(spec.key)));
    keys.push_back({spec.key.robot, spec.key.part});
  }
  const std::optional<factors::WhitenedLinearization> linear =
      factors::LinearizeWhitened(at_nodes, parameters.data());
  const std::string& type = at_nodes.type();
  if (!linear || !lie::AllFinite(linear->residual)) {
    result = {filters::UpdateStatus::kRejected, 0.0, "non_finite_residual"};
    Count(type, "non_finite_residual", "the residual is undefined at the estimate");
    return false;
  }
  // Whitened: S = H P H^T + I, NIS = r^T S^-1 r.
  const int m = at_nodes.num_residuals();
  Eigen::MatrixXd h(m, 0);
  for (const Eigen::MatrixXd& block : linear->jacobians) {
    h.conservativeResize(m, h.cols() + block.cols());
    h.rightCols(block.cols()) = block;
  }
  if (gate_covariance_.size() == 0) gate_covariance_ = Covariance(state_.Keys());
  const std::vector<int> indices = state_.TangentIndices(keys);
  const Eigen::MatrixXd s =
      h * gate_covariance_(indices, indices) * h.transpose() + Eigen::MatrixXd::Identity(m, m);
  const double nis = linear->residual.dot(s.llt().solve(linear->residual));
  const double threshold = gates_.Threshold(type, m);
  result.nis = nis;
  if (!(nis <= threshold)) {
    result.status = filters::UpdateStatus::kGated;
    result.reason = "gated: NIS " + std::to_string(nis) + " > " + std::to_string(threshold);
    Count(type, "gated", result.reason);
    return false;
  }
  return true;
}

filters::UpdateResult WindowEstimator::Update(const factors::Factor& factor, double t) {
  filters::UpdateResult result;
  const std::string& type = factor.type();
  if (!std::isfinite(t) || t < time_ - gate_options_.time_tolerance_s) {
    result.reason = "older_than_filter";
    Count(type, result.reason,
          "measured at t = " + std::to_string(t) + " s, window at " + std::to_string(time_) + " s");
    return result;
  }
  if (!lie::AllFinite(factor.measurement())) {
    result.reason = "non_finite_measurement";
    Count(type, result.reason, "the measurement has non-finite entries");
    return result;
  }
  std::vector<lie::BlockKey> keys;
  for (const factors::BlockSpec& spec : factor.blocks()) keys.push_back(spec.key);
  Latest(keys);  // throws for a block the state does not hold, before anything changes
  FlushOwn();
  std::shared_ptr<const factors::Factor> at_nodes = factor.Rekeyed(Latest(keys));
  if (!Gate(*at_nodes, result)) return result;
  graph_->AddFactor(std::move(at_nodes));
  dirty_ = true;
  result.status = filters::UpdateStatus::kApplied;
  return result;
}

Eigen::MatrixXd WindowEstimator::Covariance(const std::vector<lie::BlockKey>& keys) const {
  filters::SolveOptions options;
  options.linear_algebra = filters::LinearAlgebra::kSparse;
  const auto covariances =
      graph_->MarginalCovariances({Latest(keys)}, options, &linearization_point_);
  if (!covariances) {
    throw std::runtime_error("WindowEstimator " + std::to_string(id_) +
                             ": the window's covariance is undefined (a rank-deficient window)");
  }
  return (*covariances)[0];
}

filters::Belief WindowEstimator::Full() const {
  Refresh();
  filters::Belief belief{state_, Covariance(state_.Keys())};
  if (own_motion_->num_steps() == 0) return belief;
  // The own inputs since the own latest node: the window's belief with a
  // node for them, which only their RMI factor constrains, is the EKF's
  // propagation of its latest nodes' belief with that RMI.
  // (state_ holds the own blocks moved by them: back to the own node.)
  const Track& own = TrackOf(id_);
  for (const lie::BlockKey& key : own.keys) {
    belief.mean.SetValue(key, graph_->Value({key.robot, key.part, own.nodes.back().step}));
  }
  EkfEstimator ekf(belief, time_, filters::EkfOptions{});
  ekf.ApplyRmi(*models_.at(id_ - 1), id_, own_motion_->rmi());
  return ekf.Full();
}

filters::Belief WindowEstimator::Marginal(const std::vector<lie::BlockKey>& keys) const {
  const filters::Belief full = Full();
  const std::vector<int> indices = full.mean.TangentIndices(keys);
  return {full.mean.Subset(keys), full.covariance(indices, indices)};
}

void WindowEstimator::SetBelief(const filters::Belief& belief) {
  if (!belief.mean.SameLayout(state_)) {
    throw std::invalid_argument(
        "WindowEstimator::SetBelief: the belief's layout is not the state's");
  }
  lie::RequireCovariance(belief.covariance, belief.mean.Dim(), "WindowEstimator::SetBelief",
                         "covariance");
  Restart(belief);
}

}  // namespace dclipse::consensus
