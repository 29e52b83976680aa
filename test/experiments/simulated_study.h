// The options of a study over simulated 2D trials, as the tests run them:
// `trials` trials of `config` (its duration) drawn from `seed`, evaluated at
// `eval_rate_hz` on the odometry's time grid.
#ifndef DCLIPSE_TEST_EXPERIMENTS_SIMULATED_STUDY_H_
#define DCLIPSE_TEST_EXPERIMENTS_SIMULATED_STUDY_H_

#include <cstdint>

#include "datasets/sim2d.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"
#include "experiments/trial.h"

namespace dclipse::experiments {

inline StudyOptions SimulatedStudy(const datasets::Sim2dConfig& config, std::uint64_t seed,
                                   int trials, int threads = 0, double eval_rate_hz = 50.0) {
  StudyOptions options;
  options.make_trial = SimulatedTrials(config, seed);
  options.eval_times = EvaluationTimes(config.duration_s, config.odometry_rate_hz, eval_rate_hz);
  options.trials = trials;
  options.threads = threads;
  return options;
}

}  // namespace dclipse::experiments

#endif  // DCLIPSE_TEST_EXPERIMENTS_SIMULATED_STUDY_H_
