#include "benchmarks/heap_allocs.h"

#include <atomic>
#include <cstdlib>

namespace {

std::atomic<long> g_allocations{0};

void CountAllocation() { g_allocations.fetch_add(1, std::memory_order_relaxed); }

}  // namespace

// glibc's allocator under its own names, which the definitions below
// forward to (memory they return is freed by glibc's free, not replaced).
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

void* malloc(std::size_t size) noexcept {
  CountAllocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  CountAllocation();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  CountAllocation();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  CountAllocation();
  return __libc_memalign(alignment, size);
}
}  // extern "C"

namespace dclipse::benchmarks {

long HeapAllocations() { return g_allocations.load(std::memory_order_relaxed); }

}  // namespace dclipse::benchmarks
