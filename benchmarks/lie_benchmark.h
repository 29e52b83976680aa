// The benchmarks of lie_benchmark (lie_benchmark.cc): Exp, Log, Jr, JrInv,
// Adjoint and Compose of a group on random inputs (rotation angles uniform
// in [0, pi), translations ~ N(0, 1)), each reporting `heap_allocs`
// (benchmarks/heap_allocs.h), the heap allocations per iteration: it must
// be 0. DCLIPSE_LIE_BENCHMARKS(G) registers them as G/Exp, G/Log, ...
//
// Each group is registered in its own translation unit (lie_benchmark_*.cc):
// GCC stops inlining in a unit once it has grown by 40% (its
// inline-unit-growth), so that in a unit shared by several groups one
// group's code changed what was inlined, and how fast another group ran.
#ifndef DCLIPSE_BENCHMARKS_LIE_BENCHMARK_H_
#define DCLIPSE_BENCHMARKS_LIE_BENCHMARK_H_

#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "benchmarks/heap_allocs.h"

namespace dclipse::benchmarks {

inline constexpr int kLiePoolSize = 1024;  // inputs cycled through, to defeat caching of results

template <class G>
std::vector<typename G::Tangent> TangentPool() {
  std::mt19937 rng(7);
  std::vector<typename G::Tangent> pool;
  for (int i = 0; i < kLiePoolSize; ++i) pool.push_back(G::Log(G::Random(rng)));
  return pool;
}

template <class G>
std::vector<typename G::Element> ElementPool() {
  std::mt19937 rng(8);
  std::vector<typename G::Element> pool;
  for (int i = 0; i < kLiePoolSize; ++i) pool.push_back(G::Random(rng));
  return pool;
}

template <class F>
void RunOverPool(benchmark::State& state, F&& f) {
  int i = 0;
  RunCountingAllocs(state, [&] {
    f(i);
    i = (i + 1) & (kLiePoolSize - 1);
  });
}

template <class G>
void BM_Exp(benchmark::State& state) {
  const auto pool = TangentPool<G>();
  RunOverPool(state, [&](int i) { benchmark::DoNotOptimize(G::Exp(pool[i])); });
}
template <class G>
void BM_Log(benchmark::State& state) {
  const auto pool = ElementPool<G>();
  RunOverPool(state, [&](int i) { benchmark::DoNotOptimize(G::Log(pool[i])); });
}
template <class G>
void BM_Jr(benchmark::State& state) {
  const auto pool = TangentPool<G>();
  RunOverPool(state, [&](int i) { benchmark::DoNotOptimize(G::Jr(pool[i])); });
}
template <class G>
void BM_JrInv(benchmark::State& state) {
  const auto pool = TangentPool<G>();
  RunOverPool(state, [&](int i) { benchmark::DoNotOptimize(G::JrInv(pool[i])); });
}
template <class G>
void BM_Adjoint(benchmark::State& state) {
  const auto pool = ElementPool<G>();
  RunOverPool(state, [&](int i) { benchmark::DoNotOptimize(G::Adjoint(pool[i])); });
}
template <class G>
void BM_Compose(benchmark::State& state) {
  const auto pool = ElementPool<G>();
  RunOverPool(state, [&](int i) {
    benchmark::DoNotOptimize(G::Compose(pool[i], pool[(i + 1) & (kLiePoolSize - 1)]));
  });
}

}  // namespace dclipse::benchmarks

// Within namespace dclipse::benchmarks; G names the group in the output.
#define DCLIPSE_LIE_BENCHMARKS(G)                         \
  BENCHMARK_TEMPLATE(BM_Exp, G)->Name(#G "/Exp");         \
  BENCHMARK_TEMPLATE(BM_Log, G)->Name(#G "/Log");         \
  BENCHMARK_TEMPLATE(BM_Jr, G)->Name(#G "/Jr");           \
  BENCHMARK_TEMPLATE(BM_JrInv, G)->Name(#G "/JrInv");     \
  BENCHMARK_TEMPLATE(BM_Adjoint, G)->Name(#G "/Adjoint"); \
  BENCHMARK_TEMPLATE(BM_Compose, G)->Name(#G "/Compose")

#endif  // DCLIPSE_BENCHMARKS_LIE_BENCHMARK_H_
