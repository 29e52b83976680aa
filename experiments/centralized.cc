#include "experiments/centralized.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include "consensus/agent.h"
#include "factors/prior.h"

namespace dclipse::experiments {
namespace {

std::vector<int> AllRobots(int num_robots) {
  std::vector<int> robots(num_robots);
  std::iota(robots.begin(), robots.end(), 1);
  return robots;
}

// The centralized EKF over every robot's state: what CentralizedEkf
// reports, and the batch's initial values. With the joint update, the
// measurements of one instant are held until the next event of another
// kind or time (a measurement the thinning skips is not one), or until the
// filter is read, and applied as one Ekf::UpdateJointly.
class CentralizedFilter {
 public:
  // With a thinning period > 0 (the batch's initializer) the filter fuses
  // only what internal::InitializerThinning lets through.
  CentralizedFilter(const Trial& trial, const filters::EkfOptions& options,
                    CentralizedUpdate update = CentralizedUpdate::kSequential,
                    double thinning_period_s = 0.0)
      : models_(trial.robot_models()),
        ekf_(MakeEkf(trial, options)),
        update_(update),
        thinning_(trial.num_robots(), thinning_period_s) {
    consensus::RequireOneKind(models_, "CentralizedFilter");
  }

  void OnEvent(const TeamEvent& event) {
    const auto* held = std::get_if<RobotMeasurement>(&event.data);
    if (held != nullptr && !thinning_.Fuses(*held->factor, event.time)) return;
    if (held != nullptr && update_ == CentralizedUpdate::kJoint) {
      if (!pending_.empty() && event.time - pending_time_ > consensus::kSameInstant) Flush();
      pending_time_ = event.time;
      pending_.push_back(held->factor);  // the event's factor may not outlive it
      return;
    }
    Flush();
    std::visit(Overloaded{
                   [&](const RobotInput& input) {
                     models_.at(input.robot - 1)
                         ->Propagate(ekf_.state(), input.robot, input.u, input.dt, &propagation_);
                     ekf_.Predict(propagation_, event.time);
                   },
                   [&](const RobotMeasurement& measurement) {
                     ekf_.Update(*measurement.factor, event.time);
                   },
                   [&](const ExchangeSlot&) {},
               },
               event.data);
  }
  // The filter with every event so far applied.
  const filters::Ekf& ekf() {
    Flush();
    return ekf_;
  }

 private:
  static filters::Ekf MakeEkf(const Trial& trial, const filters::EkfOptions& options) {
    const filters::Belief initial = trial.InitialBelief(AllRobots(trial.num_robots()));
    return filters::Ekf(initial.mean, initial.covariance, 0.0, options);
  }
  void Flush() {
    if (pending_.empty()) return;
    factors_.clear();
    for (const auto& factor : pending_) factors_.push_back(factor.get());
    ekf_.UpdateJointly(factors_, pending_time_);
    pending_.clear();
  }

  consensus::TeamModels models_;
  filters::Ekf ekf_;
  filters::Propagation propagation_;  // reused from input to input
  CentralizedUpdate update_;
  internal::InitializerThinning thinning_;
  // The joint update's factors, measured at pending_time_.
  std::vector<std::shared_ptr<const factors::Factor>> pending_;
  std::vector<const factors::Factor*> factors_;
  double pending_time_ = 0.0;
};

// The key frames of each robot's trajectory in the batch: t = 0, every
// evaluation time and the time of every measurement that involves the
// robot, ascending (a robot gets no variable where nothing observes it).
class KeyFrames {
 public:
  // A pass of its own over the trial's events.
  KeyFrames(const Trial& trial, const std::vector<double>& eval_times)
      : times_(static_cast<size_t>(trial.num_robots()), eval_times) {
    for (std::vector<double>& times : times_) times.push_back(0.0);
    trial.ForEachEvent([&](const TeamEvent& event) {
      const auto* measurement = std::get_if<RobotMeasurement>(&event.data);
      if (measurement == nullptr) return;
      for (const factors::BlockSpec& block : measurement->factor->blocks()) {
        std::vector<double>& times = times_.at(static_cast<size_t>(block.key.robot - 1));
        // A robot's measurements of one instant share its time: once is
        // enough for the sort (S1, 17 robots: 1.7 million times, 3% of the
        // batch, before).
        if (times.back() != event.time) times.push_back(event.time);
      }
    });
    for (std::vector<double>& times : times_) {
      std::sort(times.begin(), times.end());
      times.erase(std::unique(times.begin(), times.end(),
                              [](double a, double b) { return b - a < consensus::kSameInstant; }),
                  times.end());
    }
  }
  // Robot r's frame at t, or -1 if t is not one of its key frames' times.
  int FrameOf(int robot, double t) const {
    const std::vector<double>& times = times_.at(static_cast<size_t>(robot - 1));
    const auto it = std::lower_bound(times.begin(), times.end(), t - consensus::kSameInstant);
    if (it == times.end() || *it - t > consensus::kSameInstant) return -1;
    return static_cast<int>(it - times.begin());
  }
  // A measurement factor at time t over its blocks' key frames.
  std::shared_ptr<const factors::Factor> AtFrames(const factors::Factor& factor, double t) const {
    std::vector<lie::BlockKey> keys;
    keys.reserve(factor.blocks().size());
    for (const factors::BlockSpec& block : factor.blocks()) {
      keys.push_back({block.key.robot, block.key.part, FrameOf(block.key.robot, t)});
    }
    return factor.Rekeyed(std::move(keys));
  }

 private:
  std::vector<std::vector<double>> times_;  // per robot, index r - 1
};

// One robot's part of the batch: the preintegration since its last key
// frame, that frame.
struct Trajectory {
  std::unique_ptr<consensus::RmiPreintegrator> preintegrator;
  int last_frame = 0;
};

void AddVariables(const lie::CompositeState& state, int frame, filters::BatchEstimator& batch) {
  for (const lie::CompositeState::Block& block : state.blocks()) {
    batch.AddVariable(lie::BlockKey{block.key.robot, block.key.part, frame}, block.value);
  }
}

// Closes robot r's preintegration at key frame `frame` (time t): the next
// variables, initialized at the centralized filter's estimate `x` (dead
// reckoning drifts metres in seconds with IMU biases, and a range-only
// robot's problem is not convex), and the RMI's factors from the last
// frame; the next RMI is integrated at the filter's bias.
void AddMotion(const consensus::RobotModel& model, const lie::CompositeState& x, int robot,
               int frame, double t, Trajectory& trajectory, filters::BatchEstimator& batch) {
  const consensus::Rmi rmi = trajectory.preintegrator->rmi();
  AddVariables(x.SubsetByRobots({robot}), frame, batch);
  for (auto& factor : model.RmiFactors(robot, trajectory.last_frame, frame, rmi)) {
    batch.AddFactor(std::move(factor));
  }
  trajectory.last_frame = frame;
  trajectory.preintegrator->Reset(x, robot, t);
}

}  // namespace

CentralizedBatch::CentralizedBatch(filters::BatchOptions options, double initializer_period_s)
    : options_(std::move(options)), initializer_period_s_(initializer_period_s) {
  internal::InitializerThinning::RequireValidPeriod(initializer_period_s);
}

namespace internal {

InitializerThinning::InitializerThinning(int num_robots, double period_s)
    : num_robots_(num_robots), period_s_(period_s) {
  RequireValidPeriod(period_s);
}

void InitializerThinning::RequireValidPeriod(double period_s) {
  if (!(period_s >= 0.0) || !std::isfinite(period_s)) {
    std::ostringstream message;
    message << "the batch's initializer period must be finite and >= 0, got " << period_s;
    throw std::invalid_argument(message.str());
  }
}

bool InitializerThinning::Fuses(const factors::Factor& factor, double t) {
  if (period_s_ <= consensus::kSameInstant) return true;
  int i = 0;
  int j = 0;
  for (const factors::BlockSpec& block : factor.blocks()) {
    const int r = block.key.robot;
    if (r < 1 || r > num_robots_) return true;
    if (i == 0 || r == i) {
      i = r;
    } else if (j == 0 || r == j) {
      j = r;
    } else {
      return true;  // a third robot
    }
  }
  if (j == 0) return true;  // one robot's
  if (i > j) std::swap(i, j);
  auto streams = std::find_if(streams_.begin(), streams_.end(),
                              [&](const Streams& s) { return s.type == factor.type(); });
  if (streams == streams_.end()) {
    const auto n = static_cast<size_t>(num_robots_);
    streams_.push_back({factor.type(), std::vector<Fused>(n * n)});
    streams = streams_.end() - 1;
  }
  Fused& last = streams->last_fused[static_cast<size_t>((i - 1) * num_robots_ + j - 1)];
  if (std::abs(t - last.time) <= consensus::kSameInstant) return true;  // the fused instant's
  const double window = std::floor((t + consensus::kSameInstant) / period_s_);
  if (window <= last.window) return false;
  last = {window, t};
  return true;
}

}  // namespace internal

std::string ToString(CentralizedUpdate update) {
  return update == CentralizedUpdate::kJoint ? "joint" : "sequential";
}

CentralizedUpdate ParseCentralizedUpdate(const std::string& name) {
  if (name == "sequential") return CentralizedUpdate::kSequential;
  if (name == "joint") return CentralizedUpdate::kJoint;
  throw std::invalid_argument("unknown centralized update '" + name +
                              "' (known: sequential, joint)");
}

EstimatorOutput CentralizedEkf::Run(const Trial& trial,
                                    const std::vector<double>& eval_times) const {
  CentralizedFilter filter(trial, options_, update_);
  EstimatorOutput out;
  out.beliefs = EmptyBeliefs(0, AllRobots(trial.num_robots()), eval_times.size());
  const auto on_event = [&](const TeamEvent& event) { filter.OnEvent(event); };
  const auto on_evaluate = [&](int) {
    for (TrackedBelief& belief : out.beliefs) {
      Record(filter.ekf().state(), filter.ekf().covariance(), belief);
    }
  };
  Replay(trial, eval_times, on_event, on_evaluate);
  out.rejected = filter.ekf().stats().rejected;
  return out;
}

EstimatorOutput CentralizedBatch::Run(const Trial& trial,
                                      const std::vector<double>& eval_times) const {
  const std::vector<int> robots = AllRobots(trial.num_robots());
  const consensus::TeamModels models = trial.robot_models();
  // Two passes over the events, rather than a list of them all (S1 with 17
  // robots: 1.7 million events): the key frames need every measurement's
  // time before the first factor is added.
  const KeyFrames frames(trial, eval_times);

  filters::BatchEstimator batch;
  std::vector<Trajectory> trajectories;
  for (int r : robots) {
    const filters::Belief initial = trial.InitialBelief({r});
    AddVariables(initial.mean, 0, batch);
    batch.AddFactor(std::make_shared<factors::Prior>(initial.mean, initial.covariance));
    Trajectory trajectory{models.at(r - 1)->MakePreintegrator(), 0};
    trajectory.preintegrator->Reset(initial.mean, r, 0.0);
    trajectories.push_back(std::move(trajectory));
  }
  CentralizedFilter filter(trial, filters::EkfOptions{}, CentralizedUpdate::kJoint,
                           initializer_period_s_);
  trial.ForEachEvent([&](const TeamEvent& event) {
    filter.OnEvent(event);
    std::visit(Overloaded{
                   [&](const RobotInput& input) {
                     Trajectory& trajectory = trajectories.at(input.robot - 1);
                     trajectory.preintegrator->Integrate(input.u, input.dt);
                     const int frame = frames.FrameOf(input.robot, event.time);
                     if (frame > 0) {
                       AddMotion(*models.at(input.robot - 1), filter.ekf().state(), input.robot,
                                 frame, event.time, trajectory, batch);
                     }
                   },
                   [&](const RobotMeasurement& measurement) {
                     batch.AddMeasurement(frames.AtFrames(*measurement.factor, event.time));
                   },
                   [&](const ExchangeSlot&) {},
               },
               event.data);
  });

  filters::BatchOptions options = options_;
  options.compute_covariances = true;
  for (double t : eval_times) {
    for (int r : robots) options.covariance_keys.push_back({r, 0, frames.FrameOf(r, t)});
  }
  const filters::BatchResult result = batch.Solve(options);
  if (!result.usable || !result.covariances_computed) {
    throw std::runtime_error("CentralizedBatch: the solver returned no usable solution: " +
                             result.report);
  }
  EstimatorOutput out;
  out.rejected = result.gated;
  out.beliefs = EmptyBeliefs(0, robots, eval_times.size());
  for (double t : eval_times) {
    for (TrackedBelief& belief : out.beliefs) {
      const lie::BlockKey key{belief.target, 0, frames.FrameOf(belief.target, t)};
      belief.mean.push_back(batch.Value(key));
      belief.covariance.push_back(batch.Covariance(key));
    }
  }
  return out;
}

long CentralizedBatch::CountMeasurements(const Trial& trial) {
  long count = 0;
  trial.ForEachEvent([&](const TeamEvent& event) {
    count += std::holds_alternative<RobotMeasurement>(event.data) ? 1 : 0;
  });
  return count;
}

}  // namespace dclipse::experiments
