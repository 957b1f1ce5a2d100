#pragma once
// Counts heap allocations made by the current thread while a counter is alive. The global
// operator new/delete and the C allocation functions (malloc, calloc, realloc, aligned_alloc,
// posix_memalign: Eigen allocates through these) are replaced in alloc_counter.cpp (linked into
// every test binary; under AddressSanitizer only operator new is counted).
#include <cstddef>

namespace trackmpc::test {

/// Scope guard: `AllocationCounter c; work(); EXPECT_EQ(c.count(), 0u);`
class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  /// Heap allocations (operator new/new[], malloc and friends) since construction on this thread.
  std::size_t count() const noexcept;

 private:
  std::size_t start_;
  bool previous_;
};

}  // namespace trackmpc::test
