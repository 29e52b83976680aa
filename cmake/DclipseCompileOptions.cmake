# dclipse_options: the compile options every project target links (warnings,
# the target instruction set, optional sanitizers). Third-party headers are
# included as SYSTEM by their imported targets, so -Wpedantic applies to our
# code only.
add_library(dclipse_options INTERFACE)
target_compile_options(dclipse_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                 -Wnon-virtual-dtor)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12's false positives inside the x86 intrinsics headers on Eigen's
  # vectorized code, silenced for those headers only: see the header.
  target_compile_options(dclipse_options INTERFACE
                         "SHELL:-include ${CMAKE_CURRENT_LIST_DIR}/gcc_intrinsics_diagnostics.h")
endif()
if(DCLIPSE_WERROR)
  target_compile_options(dclipse_options INTERFACE -Werror)
endif()

# The instruction set: DCLIPSE_MARCH is passed to -march. The default,
# x86-64, is the baseline that Debian 12 supports (and that its libceres is
# built for): the binaries run on every x86-64 CPU and compute the same
# numbers on each. `native` (preset release-native) or x86-64-v3 trade that
# for speed; README.md, "Instruction set", has the measured difference.
target_compile_options(dclipse_options INTERFACE -march=${DCLIPSE_MARCH})
# Debian's libceres is built for baseline x86-64, where Eigen allocates
# dynamic matrices with plain malloc (16-byte aligned). With AVX enabled
# (x86-64-v3, native) or under ASan, Eigen would switch to its own
# over-aligned allocator, and a matrix allocated on one side of the library
# boundary and freed on the other (GradientChecker::ProbeResults, Covariance,
# ...) corrupts the heap. Pinning 16-byte alignment and plain malloc keeps the
# ABI; AVX still runs, with unaligned loads.
target_compile_definitions(dclipse_options INTERFACE EIGEN_MAX_ALIGN_BYTES=16
                                                     EIGEN_MALLOC_ALREADY_ALIGNED=1)
if(DCLIPSE_SANITIZE)
  target_compile_options(dclipse_options INTERFACE -fsanitize=address,undefined
                                                   -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=undefined)
  target_link_options(dclipse_options INTERFACE -fsanitize=address,undefined)
endif()
target_compile_options(dclipse_options INTERFACE $<$<CONFIG:Release>:-O3>)
