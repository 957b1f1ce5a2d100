#include "alloc_counter.hpp"

#include <cstdlib>
#include <new>

// Eigen (and C code) allocate through malloc, not operator new: the C allocation functions are
// replaced too, forwarding to glibc's own entry points, so that every heap allocation of the
// thread is counted. Not under AddressSanitizer, whose runtime replaces them itself (there only
// operator new is counted).
#if defined(__SANITIZE_ADDRESS__)
#define TRACKMPC_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TRACKMPC_COUNT_MALLOC 0
#endif
#endif
#if !defined(TRACKMPC_COUNT_MALLOC) && defined(__GLIBC__)
#define TRACKMPC_COUNT_MALLOC 1
#endif
#if !defined(TRACKMPC_COUNT_MALLOC)
#define TRACKMPC_COUNT_MALLOC 0
#endif

namespace {
thread_local std::size_t g_allocations = 0;
thread_local bool g_counting = false;
}  // namespace

#if TRACKMPC_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t align, std::size_t size);

void* malloc(std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t align, std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_memalign(align, size);
}
void* memalign(std::size_t align, std::size_t size) {
  if (g_counting) ++g_allocations;
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  if (g_counting) ++g_allocations;
  void* p = __libc_memalign(align, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#define TRACKMPC_RAW_MALLOC(size) __libc_malloc(size)
#define TRACKMPC_RAW_ALIGNED(align, size) __libc_memalign(align, size)
#else
#define TRACKMPC_RAW_MALLOC(size) std::malloc(size)
#define TRACKMPC_RAW_ALIGNED(align, size) std::aligned_alloc(align, size)
#endif

namespace {
void* counted_alloc(std::size_t size) {
  if (g_counting) ++g_allocations;
  if (size == 0) size = 1;
  if (void* p = TRACKMPC_RAW_MALLOC(size)) return p;
  throw std::bad_alloc();
}

void* counted_aligned_alloc(std::size_t size, std::size_t align) {
  if (g_counting) ++g_allocations;
  if (size == 0) size = align;
  size = (size + align - 1) / align * align;
  if (void* p = TRACKMPC_RAW_ALIGNED(align, size)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t size) {
  return counted_alloc(size);
}
void* operator new[](std::size_t size) {
  return counted_alloc(size);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t al) {
  return counted_aligned_alloc(size, static_cast<std::size_t>(al));
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return counted_aligned_alloc(size, static_cast<std::size_t>(al));
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace trackmpc::test {
AllocationCounter::AllocationCounter() noexcept : start_(g_allocations), previous_(g_counting) {
  g_counting = true;
}
AllocationCounter::~AllocationCounter() {
  g_counting = previous_;
}
std::size_t AllocationCounter::count() const noexcept {
  return g_allocations - start_;
}
}  // namespace trackmpc::test
