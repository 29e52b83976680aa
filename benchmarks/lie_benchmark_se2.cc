// lie_benchmark's benchmarks of SE2 (benchmarks/lie_benchmark.h), in a
// translation unit of their own.
#include "benchmarks/lie_benchmark.h"
#include "lie/lie.h"

namespace dclipse::benchmarks {
namespace {

using lie::SE2;
DCLIPSE_LIE_BENCHMARKS(SE2);

}  // namespace
}  // namespace dclipse::benchmarks
