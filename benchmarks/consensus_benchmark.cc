// The consensus step's cost: one MLG fusion (consensus::FuseBeliefs: the
// Ceres problem, its solve and the fused covariance P*) of two beliefs over
// k SE(2) blocks, as a pair of robots fuses its shared state after CI. The
// beliefs differ by a few centimetres and hundredths of a radian, as two
// robots' estimates of the same blocks do in the simulations. k = 2 is the
// shared state of every pair in S1 (a star around robot 1: the pair (1, j)
// shares robots 1 and j), k = 3 that of S2's pairs, k = 9 for scale.
// items_per_second is the number of fusions per second. BM_FuseBeliefs is
// the default (direct) solver, BM_FuseBeliefsCeres the general path;
// BM_CiWeight the CI weight search that precedes each fusion.
#include <random>

#include <benchmark/benchmark.h>

#include "consensus/ci.h"
#include "consensus/fusion.h"
#include "lie/se2.h"

namespace dclipse::consensus {
namespace {

using lie::SE2;

Eigen::MatrixXd RandomCovariance(int n, double scale, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = normal(rng);
  return scale * (a * a.transpose() / n + 0.2 * Eigen::MatrixXd::Identity(n, n));
}

// Two beliefs over blocks (1, 0) .. (k, 0), the second one perturbed.
std::vector<filters::Belief> TwoBeliefs(int blocks) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  filters::Belief a, b;
  for (int r = 1; r <= blocks; ++r) {
    const SE2::Element x = SE2::Random(rng);
    const SE2::Tangent offset(0.02 * normal(rng), 0.05 * normal(rng), 0.05 * normal(rng));
    a.mean.Add<SE2>({r, 0}, x);
    b.mean.Add<SE2>({r, 0}, SE2::Plus(x, offset));
  }
  a.covariance = RandomCovariance(3 * blocks, 0.01, rng);
  b.covariance = RandomCovariance(3 * blocks, 0.02, rng);
  return {a, b};
}

// The fusion by `solver` (consensus/fusion.h).
void FuseWith(FusionSolver solver, benchmark::State& state) {
  const std::vector<filters::Belief> beliefs = TwoBeliefs(static_cast<int>(state.range(0)));
  FusionOptions options;
  options.solver = solver;
  for (auto _ : state) {
    FusionResult result = FuseBeliefs(beliefs, options);
    benchmark::DoNotOptimize(result.fused.covariance.data());
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_FuseBeliefs(benchmark::State& state) { FuseWith(FusionSolver::kDirect, state); }
BENCHMARK(BM_FuseBeliefs)->Arg(1)->Arg(2)->Arg(3)->Arg(9);

void BM_FuseBeliefsCeres(benchmark::State& state) { FuseWith(FusionSolver::kCeres, state); }
BENCHMARK(BM_FuseBeliefsCeres)->Arg(1)->Arg(2)->Arg(3)->Arg(9);

// The trace-optimal CI weight of the same two covariances, which precedes
// every fusion of an exchange.
void BM_CiWeight(benchmark::State& state) {
  const std::vector<filters::Belief> beliefs = TwoBeliefs(static_cast<int>(state.range(0)));
  const CiOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(CiWeight(beliefs[0].covariance, beliefs[1].covariance, options));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CiWeight)->Arg(1)->Arg(2)->Arg(3)->Arg(9);

}  // namespace
}  // namespace dclipse::consensus

BENCHMARK_MAIN();
