// Exp, Log, Jr, JrInv, Adjoint and Compose of SE2, SE3 and SE23 on random
// inputs (rotation angles uniform in [0, pi), translations ~ N(0, 1)).
// Built as lie_manif_benchmark (DCLIPSE_BENCHMARK_MANIF), it also times
// manif's SE2d on the same inputs (ManifSE2/...), in the same run.
// Every benchmark reports `heap_allocs` (benchmarks/heap_allocs.h), the heap
// allocations per iteration: it must be 0.
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "benchmarks/heap_allocs.h"
#include "lie/lie.h"
#ifdef DCLIPSE_BENCHMARK_MANIF
#include "benchmarks/manif_se2.h"
#endif

namespace dclipse::lie {
namespace {

constexpr int kPoolSize = 1024;  // inputs cycled through, to defeat caching of results

template <class G>
std::vector<typename G::Tangent> TangentPool() {
  std::mt19937 rng(7);
  std::vector<typename G::Tangent> pool;
  for (int i = 0; i < kPoolSize; ++i) pool.push_back(G::Log(G::Random(rng)));
  return pool;
}

template <class G>
std::vector<typename G::Element> ElementPool() {
  std::mt19937 rng(8);
  std::vector<typename G::Element> pool;
  for (int i = 0; i < kPoolSize; ++i) pool.push_back(G::Random(rng));
  return pool;
}

template <class F>
void Run(benchmark::State& state, F&& f) {
  int i = 0;
  benchmarks::RunCountingAllocs(state, [&] {
    f(i);
    i = (i + 1) & (kPoolSize - 1);
  });
}

template <class G>
void BM_Exp(benchmark::State& state) {
  const auto pool = TangentPool<G>();
  Run(state, [&](int i) { benchmark::DoNotOptimize(G::Exp(pool[i])); });
}
template <class G>
void BM_Log(benchmark::State& state) {
  const auto pool = ElementPool<G>();
  Run(state, [&](int i) { benchmark::DoNotOptimize(G::Log(pool[i])); });
}
template <class G>
void BM_Jr(benchmark::State& state) {
  const auto pool = TangentPool<G>();
  Run(state, [&](int i) { benchmark::DoNotOptimize(G::Jr(pool[i])); });
}
template <class G>
void BM_JrInv(benchmark::State& state) {
  const auto pool = TangentPool<G>();
  Run(state, [&](int i) { benchmark::DoNotOptimize(G::JrInv(pool[i])); });
}
template <class G>
void BM_Adjoint(benchmark::State& state) {
  const auto pool = ElementPool<G>();
  Run(state, [&](int i) { benchmark::DoNotOptimize(G::Adjoint(pool[i])); });
}
template <class G>
void BM_Compose(benchmark::State& state) {
  const auto pool = ElementPool<G>();
  Run(state, [&](int i) {
    benchmark::DoNotOptimize(G::Compose(pool[i], pool[(i + 1) & (kPoolSize - 1)]));
  });
}

#define DCLIPSE_GROUP_BENCHMARKS(G)                       \
  BENCHMARK_TEMPLATE(BM_Exp, G)->Name(#G "/Exp");         \
  BENCHMARK_TEMPLATE(BM_Log, G)->Name(#G "/Log");         \
  BENCHMARK_TEMPLATE(BM_Jr, G)->Name(#G "/Jr");           \
  BENCHMARK_TEMPLATE(BM_JrInv, G)->Name(#G "/JrInv");     \
  BENCHMARK_TEMPLATE(BM_Adjoint, G)->Name(#G "/Adjoint"); \
  BENCHMARK_TEMPLATE(BM_Compose, G)->Name(#G "/Compose")

DCLIPSE_GROUP_BENCHMARKS(SE2);
DCLIPSE_GROUP_BENCHMARKS(SE3);
DCLIPSE_GROUP_BENCHMARKS(SE23);
#ifdef DCLIPSE_BENCHMARK_MANIF
using benchmarks::ManifSE2;
DCLIPSE_GROUP_BENCHMARKS(ManifSE2);
#endif

}  // namespace
}  // namespace dclipse::lie

BENCHMARK_MAIN();
