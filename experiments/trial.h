// One trial of a team as every estimator sees it, whatever produced it (the
// 2D or the 3D simulator, a data set): who the robots are, what kind of
// robot they are, the scenario's communication graph, the shared initial
// belief, the truth, and one time-ordered stream of events in the
// estimators' own terms:
//
//   RobotInput        robot r's own interoceptive sample u, held over
//                     (t - dt, t] (odometry, IMU);
//   RobotMeasurement  a reading as a factor over the blocks it involves, and
//                     the robots that have it (an inter-robot range is heard
//                     by both robots, a GPS fix by its robot only);
//   ExchangeSlot      the k-th slot of the protocol's schedule.
//
// A data source writes one adapter to this interface (experiments/
// simulated_trial.h, ...); the centralized EKF, the batch and the distributed
// estimators are written once against it.
//
// Contract: ForEachEvent delivers the events in time order (ties in the
// source's deterministic order) and every call delivers the same events. The
// event, and anything taken from it by reference (its observers, its factor's
// address, measurement() or noise views), is valid during the visit only: a
// source may build the next event's factor in the storage of one no consumer
// kept (experiments/simulated_trial.cc). To keep a factor, keep a copy of its
// shared_ptr; a kept factor does not change. Keys: robot r's blocks are
// robot_models()[r - 1]->Keys(r), block (r, 0) is its pose (SE2 or SE23), the block
// every metric is computed on (ARCHITECTURE.md, "Metrics").
#ifndef DCLIPSE_EXPERIMENTS_TRIAL_H_
#define DCLIPSE_EXPERIMENTS_TRIAL_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "consensus/robot_model.h"
#include "factors/factor.h"
#include "filters/ekf.h"
#include "lie/composite.h"

namespace dclipse::experiments {

// An input sample of at most 6 entries ([omega, v] or [gyro; accel]),
// stored without a heap allocation.
using InputSample = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;

struct RobotInput {
  int robot = 0;
  InputSample u;
  double dt = 0.0;
};

struct RobotMeasurement {
  std::shared_ptr<const factors::Factor> factor;
  std::vector<int> observers;  // the robots that have the reading
};

struct ExchangeSlot {
  long index = 0;
};

struct TeamEvent {
  using Data = std::variant<RobotInput, RobotMeasurement, ExchangeSlot>;
  double time = 0.0;
  Data data;
};

// std::visit over an event's data with one lambda per alternative.
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

class Trial {
 public:
  // Trial m of a study and the study's seed: an estimator's own random draws
  // (message loss) are seeded with std::seed_seq{seed, m, purpose}, so that,
  // like the data, they depend on (seed, m) only. Set by the function that
  // makes the study's trials.
  struct Key {
    std::uint64_t seed = 0;
    int index = 0;
  };

  virtual ~Trial() = default;

  const Key& key() const { return key_; }
  void set_key(Key key) { key_ = key; }

  virtual int num_robots() const = 0;
  // Every robot's model (robot r's at r - 1), all of one kind.
  virtual consensus::TeamModels robot_models() const = 0;
  // The scenario's communication graph in schedule order (consensus::CommGraph).
  virtual std::vector<std::pair<int, int>> edges() const = 0;
  // The shared initial belief of the given robots (ascending ids): their
  // blocks in that order, block-diagonal covariance.
  virtual filters::Belief InitialBelief(const std::vector<int>& robots) const = 0;
  // Robot r's true pose block (r, 0) at time t; throws std::out_of_range if
  // t is not a time of the truth.
  virtual lie::BlockValue TruePose(int robot, double t) const = 0;
  virtual void ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const = 0;

 private:
  Key key_;
};

// Evaluation times 0, 1/rate, .., duration; throws std::invalid_argument if
// the rate is not positive or does not divide `grid_rate_hz`, the rate of the
// data's time grid (the inputs' rate), so that every evaluation time is a
// time of the truth.
std::vector<double> EvaluationTimes(double duration_s, double grid_rate_hz, double rate_hz);

// The trial's events as one list, for stepping through a trial by hand
// (tests); the estimators stream them with ForEachEvent.
std::vector<TeamEvent> AllEvents(const Trial& trial);

// Feeds the trial's events to on_event in order and calls on_evaluate(k)
// once every event with time <= eval_times[k] has been fed, for every k.
void Replay(const Trial& trial, const std::vector<double>& eval_times,
            const std::function<void(const TeamEvent&)>& on_event,
            const std::function<void(int)>& on_evaluate);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_TRIAL_H_
