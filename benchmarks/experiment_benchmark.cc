// One 60 s trial of the paper's experiment on the 3D simulator (miluv_0b:
// three quadrotors, 200 Hz IMUs, UWB to anchors and between robots, an
// altimeter, consensus at 3 Hz with the fixed CI weight 0.5) per estimator:
// the wall time of a whole run, and for the distributed estimators the share
// of it spent in the protocol's exchanges (consensus: messages, direct and
// passive fusion, reconditioning) against filtering (propagation, RMIs,
// measurement updates). The trial is simulated once, outside the timing.
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "consensus/ci.h"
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
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
