// lie_benchmark's benchmarks of SE3 (benchmarks/lie_benchmark.h), in a
// translation unit of their own.
#include "benchmarks/lie_benchmark.h"
#include "lie/lie.h"

namespace dclipse::benchmarks {
namespace {

using lie::SE3;
DCLIPSE_LIE_BENCHMARKS(SE3);

}  // namespace
}  // namespace dclipse::benchmarks
