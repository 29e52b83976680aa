#include "experiments/centralized.h"

#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <variant>

#include "datasets/sim2d_models.h"
#include "experiments/simulated_trial.h"
#include "factors/prior.h"
#include "factors/relative_motion.h"
#include "filters/preintegration.h"

namespace dclipse::experiments {
namespace {

using datasets::MakeGpsFactor;
using datasets::MakeRangeFactor;
using datasets::MakeUnicycleModel;
using datasets::PoseKey;

std::vector<int> AllRobots(int num_robots) {
  std::vector<int> robots(num_robots);
  std::iota(robots.begin(), robots.end(), 1);
  return robots;
}

// The odometry step index of a time on the trial's grid.
long Step(const datasets::Sim2dTrial& trial, double t) { return std::lround(t / trial.truth_dt); }

}  // namespace

EstimatorOutput CentralizedEkf::Run(const Trial& trial,
                                    const std::vector<double>& eval_times) const {
  const std::vector<int> robots = AllRobots(trial.num_robots());
  const filters::Belief initial = trial.InitialBelief(robots);
  filters::Ekf ekf(initial.mean, initial.covariance, 0.0, options_);
  const std::shared_ptr<const consensus::RobotModel> model = trial.robot_model();
  EstimatorOutput out;
  out.beliefs = EmptyBeliefs(0, robots, eval_times.size());

  const auto on_event = [&](const TeamEvent& event) {
    std::visit(Overloaded{
                   [&](const RobotInput& input) {
                     ekf.Predict(model->Propagate(ekf.state(), input.robot, input.u, input.dt),
                                 event.time);
                   },
                   [&](const RobotMeasurement& measurement) {
                     ekf.Update(*measurement.factor, event.time);
                   },
                   [&](const ExchangeSlot&) {},
               },
               event.data);
  };
  const auto on_evaluate = [&](int) {
    for (TrackedBelief& belief : out.beliefs) Record(ekf.state(), ekf.covariance(), belief);
  };
  Replay(trial, eval_times, on_event, on_evaluate);
  out.rejected = ekf.stats().rejected;
  return out;
}

EstimatorOutput CentralizedBatch::Run(const Trial& team_trial,
                                      const std::vector<double>& eval_times) const {
  const datasets::Sim2dTrial& trial = dynamic_cast<const Sim2dTeamTrial&>(team_trial).data();
  const std::vector<int> robots = AllRobots(trial.config.num_robots);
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
    batch.AddFactor(std::make_shared<factors::Prior>(factors::Prior::OnBlock<lie::SE2>(
                        PoseKey(r), mean, trial.initial_covariance)),
                    {{r, 0, 0}});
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
              // The factor's own keys only label its two blocks (the
              // variables are given next): "before" and "after".
              batch.AddFactor(std::make_shared<factors::RelativeMotion>(lie::BlockKey{r, 0},
                                                                        lie::BlockKey{r, 1}, rmi),
                              {{r, 0, last_frame[r - 1]}, {r, 0, frame}});
              last_frame[r - 1] = frame;
              preintegrator.Reset(event.time);
            },
            [&](const datasets::RangeMeasurement& range) {
              batch.AddFactor(std::make_shared<factors::InterRobotRange<lie::SE2>>(
                                  MakeRangeFactor(range, trial.config)),
                              {{range.robot_i, 0, frame}, {range.robot_j, 0, frame}});
            },
            [&](const datasets::GpsMeasurement& gps) {
              batch.AddFactor(
                  std::make_shared<factors::GlobalPosition<lie::SE2>>(MakeGpsFactor(gps)),
                  {{gps.robot, 0, frame}});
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
  out.beliefs = EmptyBeliefs(0, robots, eval_times.size());
  for (double t : eval_times) {
    const int frame = frame_of_step.at(Step(trial, t));
    for (size_t k = 0; k < robots.size(); ++k) {
      const filters::VariableKey key{robots[k], 0, frame};
      out.beliefs[k].mean.push_back(batch.Value(key));
      out.beliefs[k].covariance.push_back(batch.Covariance(key));
    }
  }
  return out;
}

}  // namespace dclipse::experiments
