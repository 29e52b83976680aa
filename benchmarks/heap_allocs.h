// Heap allocations in a benchmark. A binary that links dclipse_heap_allocs
// (heap_allocs.cc) has glibc's malloc, calloc, realloc and aligned_alloc
// interposed by ones that count their calls (every thread's, from the start
// of the process) and forward to glibc's. Every heap allocation goes through
// them: operator new (libstdc++'s calls malloc) and Eigen's dynamic-size
// matrices (malloc, 16-byte alignment being malloc's). Its benchmarks report
// the allocations per iteration as the `heap_allocs` counter.
#ifndef DCLIPSE_BENCHMARKS_HEAP_ALLOCS_H_
#define DCLIPSE_BENCHMARKS_HEAP_ALLOCS_H_

#include <utility>

#include <benchmark/benchmark.h>

namespace dclipse::benchmarks {

// The heap allocations made so far.
long HeapAllocations();

// The benchmark loop in the steady state: calls step() once before it (not
// timed, not counted: buffers sized on first use are not counted), then once
// per iteration, and every `period` iterations (never if period <= 0) also
// reset(), timed and counted neither (e.g. restoring the initial state).
// Sets state.counters["heap_allocs"] to the heap allocations per iteration.
template <class Step, class Reset>
void RunCountingAllocs(benchmark::State& state, Step&& step, int period, Reset&& reset) {
  step();
  long uncounted = 0;
  int since_reset = 0;
  const long start = HeapAllocations();
  for (auto _ : state) {
    step();
    if (++since_reset == period) {
      const long before_reset = HeapAllocations();
      state.PauseTiming();
      reset();
      since_reset = 0;
      state.ResumeTiming();
      uncounted += HeapAllocations() - before_reset;
    }
  }
  state.counters["heap_allocs"] =
      benchmark::Counter(static_cast<double>(HeapAllocations() - start - uncounted),
                         benchmark::Counter::kAvgIterations);
}

template <class Step>
void RunCountingAllocs(benchmark::State& state, Step&& step) {
  RunCountingAllocs(state, std::forward<Step>(step), /*period=*/0, [] {});
}

}  // namespace dclipse::benchmarks

#endif  // DCLIPSE_BENCHMARKS_HEAP_ALLOCS_H_
