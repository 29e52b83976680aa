// lie_benchmark's benchmarks of SE23 (benchmarks/lie_benchmark.h), in a
// translation unit of their own.
#include "benchmarks/lie_benchmark.h"
#include "lie/lie.h"

namespace dclipse::benchmarks {
namespace {

using lie::SE23;
DCLIPSE_LIE_BENCHMARKS(SE23);

}  // namespace
}  // namespace dclipse::benchmarks
