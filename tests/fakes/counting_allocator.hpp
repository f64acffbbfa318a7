// Counting replacements of global operator new (every form) and, outside sanitizer builds,
// malloc/calloc/realloc: an allocation test sets g_counting, runs the code under test and checks
// g_allocations. The definitions replace the global ones, so include this header in exactly one
// translation unit of an executable (its own executable: nothing else may share the counters).
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

// The replacements pair malloc with free on purpose; GCC cannot see that operator new is ours.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};  // NOLINT: one counter per executable by design
std::atomic<bool> g_counting{false};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

void* operator new(std::size_t n) {
  note();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return operator new(n, t);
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

#if !defined(__SANITIZE_ADDRESS__)
// glibc exports its allocator under __libc_* names; interposing malloc here catches C-level
// allocations too (ASan builds interpose malloc themselves, so only operator new is counted).
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  note();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
#endif

/// The counter's own check (so a zero in an allocation test means something): one `new` while
/// counting must be seen. @return true when it is.
inline bool counting_allocator_sees_new() {
  g_allocations = 0;
  g_counting = true;
  int* p = new int(3);
  g_counting = false;
  delete p;
  return g_allocations.load() >= 1;
}
