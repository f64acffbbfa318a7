// The short unseen-world suite (platform/sim/suite/short.yaml) meets its goals: a few worlds of
// both simulators, over seeds and two noise settings, through the product loop.
#include <doctest/doctest.h>

#include "suite/evaluate.hpp"
#include "suite/suite_file.hpp"

using namespace poleslam;

TEST_CASE("the short suite meets its goals") {
  suite::Suite s;
  std::string err;
  REQUIRE_MESSAGE(suite::load_suite(std::string(POLESLAM_SUITE_DIR) + "/short.yaml", &s, &err),
                  err);
#if defined(__SANITIZE_ADDRESS__)
  // Sanitizer builds run ~20x slower: the first seed at the true noise still checks every
  // goal (a bound on the worst over seeds holds for any subset of them).
  s.seeds.resize(1);
  s.noise_scales = {1.0};
#endif
  const suite::EvalResult r = suite::evaluate(s, suite::EvalOptions{});
  const std::string report = suite::text_report(s, r);
  INFO(report);
  CHECK(r.errors.empty());
  size_t checked = 0;
  for (const suite::GoalResult& g : r.goals) {
    if (g.outcome == suite::GoalResult::Outcome::kNotChecked) continue;
    ++checked;
    CHECK_MESSAGE(g.outcome == suite::GoalResult::Outcome::kPass,
                  s.worlds[g.world].label << " x" << g.noise_scale << ": " << g.goal->describe()
                                          << " (" << g.value << ")");
  }
  CHECK(checked >= s.worlds.size() * s.noise_scales.size() * 2);
  CHECK(r.passed());
}
