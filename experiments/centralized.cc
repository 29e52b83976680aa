#include "experiments/centralized.h"

#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <variant>

#include "datasets/sim2d_models.h"
#include "factors/prior.h"
#include "factors/relative_motion.h"
#include "filters/preintegration.h"

namespace dclipse::experiments {
namespace {

using datasets::MakeGpsFactor;
using datasets::MakeInitialBelief;
using datasets::MakeRangeFactor;
using datasets::MakeUnicycleModel;
using datasets::PoseKey;

std::vector<int> AllRobots(const datasets::Sim2dTrial& trial) {
  std::vector<int> robots(trial.config.num_robots);
  std::iota(robots.begin(), robots.end(), 1);
  return robots;
}

std::vector<TrackedBelief> EmptyBeliefs(const std::vector<int>& robots, size_t num_times) {
  std::vector<TrackedBelief> beliefs;
  for (int r : robots) {
    TrackedBelief belief;
    belief.observer = 0;
    belief.target = r;
    belief.mean.reserve(num_times);
    belief.covariance.reserve(num_times);
    beliefs.push_back(std::move(belief));
  }
  return beliefs;
}

// The odometry step index of a time on the trial's grid.
long Step(const datasets::Sim2dTrial& trial, double t) { return std::lround(t / trial.truth_dt); }

}  // namespace

EstimatorOutput CentralizedEkf::Run(const datasets::Sim2dTrial& trial,
                                    const std::vector<double>& eval_times) const {
  const std::vector<int> robots = AllRobots(trial);
  const filters::Belief initial = MakeInitialBelief(trial, robots);
  filters::Ekf ekf(initial.mean, initial.covariance, 0.0, options_);
  const filters::UnicycleModel model = MakeUnicycleModel(trial.config);
  EstimatorOutput out;
  out.beliefs = EmptyBeliefs(robots, eval_times.size());

  const auto on_event = [&](const datasets::Event& event) {
    std::visit(Overloaded{
                   [&](const datasets::Odometry& odometry) {
                     ekf.Predict(
                         model.Propagate(ekf.state(), odometry.robot, odometry.input, odometry.dt),
                         event.time);
                   },
                   [&](const datasets::RangeMeasurement& range) {
                     ekf.Update(MakeRangeFactor(range, trial.config), event.time);
                   },
                   [&](const datasets::GpsMeasurement& gps) {
                     ekf.Update(MakeGpsFactor(gps), event.time);
                   },
                   [&](const datasets::ExchangeSlot&) {},
               },
               event.data);
  };
  const auto on_evaluate = [&](int) {
    for (size_t k = 0; k < robots.size(); ++k) {
      out.beliefs[k].mean.push_back(ekf.state().Get<lie::SE2>(PoseKey(robots[k])));
      out.beliefs[k].covariance.push_back(ekf.covariance().block<3, 3>(3 * k, 3 * k));
    }
  };
  Replay(trial, eval_times, on_event, on_evaluate);
  out.rejected = ekf.stats().rejected;
  return out;
}

EstimatorOutput CentralizedBatch::Run(const datasets::Sim2dTrial& trial,
                                      const std::vector<double>& eval_times) const {
  const std::vector<int> robots = AllRobots(trial);
  const int n = trial.config.num_robots;
  const filters::UnicycleModel model = MakeUnicycleModel(trial.config);

  // Key frames: step 0, every measurement time and every evaluation time.
  std::vector<int> frame_of_step(trial.num_steps() + 1, -1);
  frame_of_step[0] = 0;
  for (double t : eval_times) frame_of_step.at(Step(trial, t)) = 0;
  for (const datasets::Event& event : trial.events) {
    if (std::holds_alternative<datasets::RangeMeasurement>(event.data) ||
        std::holds_alternative<datasets::GpsMeasurement>(event.data)) {
      frame_of_step.at(Step(trial, event.time)) = 0;
    }
  }
  int num_frames = 0;
  for (int& frame : frame_of_step) {
    if (frame == 0) frame = num_frames++;
  }

  filters::BatchEstimator batch;
  std::vector<filters::UnicyclePreintegrator> preintegrators;
  std::vector<lie::SE2::Element> dead_reckoning;
  std::vector<int> last_frame(n, 0);
  for (int r : robots) {
    const lie::SE2::Element& mean = trial.initial_mean[r - 1];
    batch.AddVariable({r, 0, 0}, lie::GroupValue<lie::SE2>{mean});
    batch.AddFactor(std::make_shared<factors::Prior>(  // on key frame 0, PoseKey's step
        factors::Prior::OnBlock<lie::SE2>(PoseKey(r), mean, trial.initial_covariance)));
    preintegrators.emplace_back(model, 0.0);
    dead_reckoning.push_back(mean);
  }

  for (const datasets::Event& event : trial.events) {
    const int frame = frame_of_step.at(Step(trial, event.time));
    std::visit(
        Overloaded{
            [&](const datasets::Odometry& odometry) {
              const int r = odometry.robot;
              filters::UnicyclePreintegrator& preintegrator = preintegrators[r - 1];
              preintegrator.Integrate(odometry.input, odometry.dt);
              if (frame < 0) return;
              const filters::Se2Rmi& rmi = preintegrator.rmi();
              dead_reckoning[r - 1] = lie::SE2::Project(dead_reckoning[r - 1] * rmi.delta);
              batch.AddVariable({r, 0, frame}, lie::GroupValue<lie::SE2>{dead_reckoning[r - 1]});
              batch.AddFactor(std::make_shared<factors::RelativeMotion>(
                  lie::BlockKey{r, 0, last_frame[r - 1]}, lie::BlockKey{r, 0, frame}, rmi));
              last_frame[r - 1] = frame;
              preintegrator.Reset(event.time);
            },
            [&](const datasets::RangeMeasurement& range) {
              batch.AddFactor(MakeRangeFactor(range, trial.config).AtStep(frame));
            },
            [&](const datasets::GpsMeasurement& gps) {
              batch.AddFactor(MakeGpsFactor(gps).AtStep(frame));
            },
            [&](const datasets::ExchangeSlot&) {},
        },
        event.data);
  }

  filters::BatchOptions options = options_;
  options.compute_covariances = true;
  const filters::BatchResult result = batch.Solve(options);
  if (!result.usable || !result.covariances_computed) {
    throw std::runtime_error("CentralizedBatch: the solver returned no usable solution: " +
                             result.report);
  }
  EstimatorOutput out;
  out.beliefs = EmptyBeliefs(robots, eval_times.size());
  for (double t : eval_times) {
    const int frame = frame_of_step.at(Step(trial, t));
    for (size_t k = 0; k < robots.size(); ++k) {
      const lie::BlockKey key{robots[k], 0, frame};
      out.beliefs[k].mean.push_back(std::get<lie::GroupValue<lie::SE2>>(batch.Value(key)).element);
      out.beliefs[k].covariance.push_back(batch.Covariance(key));
    }
  }
  return out;
}

}  // namespace dclipse::experiments
