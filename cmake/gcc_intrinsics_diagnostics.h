// Force-included into every translation unit when the compiler is GCC
// (cmake/DclipseCompileOptions.cmake). It includes the x86 intrinsics
// headers with four of GCC's flow-based warnings off, so that these warnings
// are silenced for the code of those headers only; our own code keeps all of
// them. The header guards make every later #include <immintrin.h> (Eigen's)
// a no-op, and GCC checks the pragma state at the location a warning points
// to, which for the false positives below lies in the intrinsics headers.
//
// Each is a false positive of GCC 12.2 (Debian 12) on Eigen's vectorized
// code, seen wherever Eigen's packet functions are inlined into ours:
//   -Wuninitialized, -Wmaybe-uninitialized ('__Y' is used uninitialized,
//     avx512fintrin.h; x86-64-v4, or native on an AVX-512 CPU): AVX-512
//     intrinsics with an unused merge source pass _mm512_undefined_pd() and
//     its kind, `__m512d __Y = __Y;`, undefined on purpose; the mask is all
//     ones, so it is never read (GCC bug 105593).
//   -Warray-bounds ('__m512d_u[0]' is partly outside array bounds),
//   -Wstringop-overread (reading 64 or more bytes from a region of size 48),
//     avx512fintrin.h / avxintrin.h, at -O3 with AVX or AVX-512: Eigen copies
//     a fixed-size vector (3 or 6 doubles) into a dynamic-size block with a
//     packet loop guarded by the runtime size; GCC warns about the packet
//     load on the path that the guard makes unreachable.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Warray-bounds"
#pragma GCC diagnostic ignored "-Wstringop-overread"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif
