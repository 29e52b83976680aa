// Exp, Log, Jr, JrInv, Adjoint and Compose of SE2, SE3 and SE23 on random
// inputs (benchmarks/lie_benchmark.h), each group's in its own translation
// unit (lie_benchmark_se2.cc, _se3.cc, _se23.cc); built as
// lie_manif_benchmark, with manif's SE2d too (lie_manif_se2_benchmark.cc).
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
