// lie_manif_benchmark's benchmarks of manif's SE2d (ManifSE2/..., on the
// same inputs as SE2/...), in a translation unit of their own, so that
// manif's code changes nothing of dclipse's.
#include "benchmarks/lie_benchmark.h"
#include "benchmarks/manif_se2.h"

namespace dclipse::benchmarks {
namespace {

DCLIPSE_LIE_BENCHMARKS(ManifSE2);

}  // namespace
}  // namespace dclipse::benchmarks
