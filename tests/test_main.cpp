// Shared doctest main. A test whose environment is missing (no GPU, no AF_CAN) calls
// poleslam::test::request_skip(); the executable then exits 77, which ctest reports as
// "Skipped" (SKIP_RETURN_CODE), never as passed. Keep such tests in their own executable.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>

#include "test_support.hpp"

namespace poleslam::test {
namespace {
const char* g_skip_reason = nullptr;
}
void request_skip(const char* why) {
  g_skip_reason = why;
  std::fprintf(stderr, "skip requested: %s\n", why);
}
const char* skip_reason() {
  return g_skip_reason;
}
}  // namespace poleslam::test

int main(int argc, char** argv) {
  doctest::Context context(argc, argv);
  const int rc = context.run();
  if (context.shouldExit()) return rc;
  if (rc == 0 && poleslam::test::skip_reason() != nullptr) {
    std::printf("SKIPPED: %s\n", poleslam::test::skip_reason());
    return 77;
  }
  return rc;
}
