// One 60 s trial of the paper's experiment on the 3D simulator (miluv_0b:
// three quadrotors, 200 Hz IMUs, UWB to anchors and between robots, an
// altimeter, consensus at 3 Hz with the fixed CI weight 0.5) per estimator:
// the wall time of a whole run, and for the distributed estimators the share
// of it spent in the protocol's exchanges (consensus: messages, direct and
// passive fusion, reconditioning) against filtering (propagation, RMIs,
// measurement updates). The trial is simulated once, outside the timing.
//
// And the batch of one 30 s S1 trial with N robots, minimized by the factor
// graph's Gauss-Newton (its default) and by Ceres' Levenberg-Marquardt, side
// by side on the same trial: BatchS1/robots:N/<minimizer>.
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "consensus/ci.h"
#include "datasets/sim2d.h"
#include "datasets/sim3d.h"
#include "experiments/centralized.h"
#include "experiments/distributed.h"
#include "experiments/simulated_trial.h"

namespace dclipse::experiments {
namespace {

struct Workload {
  std::unique_ptr<Trial> trial;
  std::vector<double> eval_times;
};

const Workload& Trial60s() {
  static const Workload workload = [] {
    datasets::Sim3dConfig config = datasets::Scenario3d("miluv_0b", 3.0);
    config.duration_s = 60.0;
    Workload w;
    w.trial = SimulatedTrials(config, 1)(0);
    w.eval_times = EvaluationTimes(60.0, config.imu_rate_hz, config.inter_robot_range_rate_hz);
    return w;
  }();
  return workload;
}

void RunEstimator(benchmark::State& state, const Estimator* estimator) {
  const Workload& workload = Trial60s();
  double exchange_seconds = 0.0;
  for (auto _ : state) {
    const EstimatorOutput out = estimator->Run(*workload.trial, workload.eval_times);
    exchange_seconds += out.communication.exchange_seconds;
    benchmark::DoNotOptimize(out.beliefs.data());
  }
  if (estimator->communicates()) {
    state.counters["exchange_s"] =
        benchmark::Counter(exchange_seconds, benchmark::Counter::kAvgIterations);
  }
}

const Workload& TrialS1(int robots) {
  static std::map<int, Workload> workloads;
  auto it = workloads.find(robots);
  if (it == workloads.end()) {
    const datasets::Sim2dConfig config = datasets::Scenario("S1", robots);
    Workload w;
    w.trial = SimulatedTrials(config, 1)(0);
    w.eval_times = EvaluationTimes(config.duration_s, config.odometry_rate_hz, 50.0);
    it = workloads.emplace(robots, std::move(w)).first;
  }
  return it->second;
}

void BatchS1(benchmark::State& state, int robots, filters::Minimizer minimizer) {
  const Workload& workload = TrialS1(robots);
  filters::BatchOptions options = CentralizedBatch::Gated(0.9999);
  options.minimizer = minimizer;
  const CentralizedBatch batch(options);
  for (auto _ : state) {
    const EstimatorOutput out = batch.Run(*workload.trial, workload.eval_times);
    benchmark::DoNotOptimize(out.beliefs.data());
  }
}

std::vector<std::unique_ptr<Estimator>> Estimators() {
  std::vector<std::unique_ptr<Estimator>> estimators;
  estimators.push_back(std::make_unique<CentralizedEkf>());
  estimators.push_back(std::make_unique<CentralizedBatch>());
  for (const char* name : {"proposed", "proposed_no_passive", "sota", "sota_no_passive"}) {
    estimators.push_back(
        DistributedEstimator::Make(name, consensus::ParseCiOptions("0.5"), filters::EkfOptions{}));
  }
  return estimators;
}

}  // namespace
}  // namespace dclipse::experiments

int main(int argc, char** argv) {
  static const auto estimators = dclipse::experiments::Estimators();
  for (const auto& estimator : estimators) {
    benchmark::RegisterBenchmark(("Trial3d60s/" + estimator->name()).c_str(),
                                 dclipse::experiments::RunEstimator, estimator.get())
        ->Unit(benchmark::kSecond)
        ->UseRealTime();
  }
  for (const int robots : {5, 9, 17}) {
    for (const auto& [name, minimizer] :
         {std::pair{"gauss_newton", dclipse::filters::Minimizer::kGaussNewton},
          std::pair{"ceres", dclipse::filters::Minimizer::kLevenbergMarquardt}}) {
      benchmark::RegisterBenchmark(
          ("BatchS1/robots:" + std::to_string(robots) + "/" + name).c_str(),
          [robots, minimizer = minimizer](benchmark::State& state) {
            dclipse::experiments::BatchS1(state, robots, minimizer);
          })
          ->Unit(benchmark::kSecond)
          ->UseRealTime();
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
