# dclipse_set_options(<target>): warnings, optional sanitizers and native
# tuning for a project target. Third-party headers are included as SYSTEM by
# their imported targets, so -Wpedantic applies to our code only.
add_library(dclipse_options INTERFACE)
target_compile_options(dclipse_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                 -Wnon-virtual-dtor)
# GCC 12 at -O3 with AVX reports -Warray-bounds / -Wstringop-overread inside
# Eigen's vectorized copies of fixed-size vectors into dynamic blocks: a known
# false positive on code paths that the size checks make unreachable.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12)
  target_compile_options(dclipse_options INTERFACE -Wno-array-bounds -Wno-stringop-overread)
endif()
if(DCLIPSE_WERROR)
  target_compile_options(dclipse_options INTERFACE -Werror)
endif()
if(DCLIPSE_NATIVE AND NOT DCLIPSE_SANITIZE)
  target_compile_options(dclipse_options INTERFACE -march=native)
endif()
# Debian's libceres is built for baseline x86-64, where Eigen allocates
# dynamic matrices with plain malloc (16-byte aligned). With -march=native (AVX)
# or under ASan, Eigen would switch to its own over-aligned allocator, and a
# matrix allocated on one side of the library boundary and freed on the other
# (GradientChecker::ProbeResults, Covariance, ...) corrupts the heap. Pinning
# 16-byte alignment and plain malloc keeps the ABI; AVX still runs, with
# unaligned loads.
target_compile_definitions(dclipse_options INTERFACE EIGEN_MAX_ALIGN_BYTES=16
                                                     EIGEN_MALLOC_ALREADY_ALIGNED=1)
if(DCLIPSE_SANITIZE)
  target_compile_options(dclipse_options INTERFACE -fsanitize=address,undefined
                                                   -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=undefined)
  target_link_options(dclipse_options INTERFACE -fsanitize=address,undefined)
endif()
target_compile_options(dclipse_options INTERFACE $<$<CONFIG:Release>:-O3>)
