// Proves the "no allocation after init" contract: global operator new (every form) and, outside
// sanitizer builds, malloc/calloc/realloc are replaced by counting versions; 1,000 steps after
// init must not call any of them.
#include <doctest/doctest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "estimator/particle_filter_cpu.hpp"
#include "fakes/synthetic_world.hpp"

// The replacements pair malloc with free on purpose; GCC cannot see that operator new is ours.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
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

using namespace poleslam::estimator;

TEST_CASE("no allocation in 1,000 steps after init (both modes, 1 and 2 threads)") {
  poleslam::test::SyntheticWorld w;
  const auto data = w.generate(1000, 7);  // generated before counting starts
  for (Mode mode : {Mode::kFastSlam1, Mode::kThesis}) {
    for (int threads : {1, 2}) {
      ParticleFilterCpu f;
      FilterConfig c;
      c.mode = mode;
      c.particles = 512;
      c.threads = threads;
      REQUIRE(f.init(c) == Status::kOk);
      g_allocations = 0;
      g_counting = true;
      int ok = 0;
      for (const auto& s : data) {
        ok += f.predict(s.wheels) == Status::kOk;
        ok += f.update(s.scan) == Status::kOk;
      }
      (void)f.reset(Pose2{});
      g_counting = false;
      CHECK(ok == 2000);
      CHECK(g_allocations.load() == 0);
      CHECK(f.stats().resamples == 0);  // reset() cleared stats; allocation count is the point
    }
  }
}

TEST_CASE("the counter itself works (so the zero above means something)") {
  g_allocations = 0;
  g_counting = true;
  int* p = new int(3);
  g_counting = false;
  delete p;
  CHECK(g_allocations.load() >= 1);
}
