// Landmark slot masks: the vector pre-gate against its portable form, and the bit helpers.
#include <doctest/doctest.h>

#include <cstdint>

#include "estimator/landmark_mask.hpp"

using namespace poleslam::estimator;

TEST_CASE("near_mask gives the bits of the portable loop, padding never hits") {
  uint64_t s = 12345;
  auto uniform = [&s]() {  // deterministic, [-8, 8)
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>(static_cast<double>(s >> 11) / 9007199254740992.0 * 16.0 - 8.0);
  };
  float x[kLandmarkLanes];
  float y[kLandmarkLanes];
  float tol[kLandmarkLanes];
  int32_t hits = 0;
  for (int32_t trial = 0; trial < 2000; ++trial) {
    const int32_t n = trial % (kMaxLandmarks + 1);
    for (int32_t k = 0; k < n; ++k) {
      x[k] = uniform();
      y[k] = uniform();
      tol[k] = 0.5f * (uniform() + 8.0f);
    }
    for (int32_t k = n; k < mask_padded(n); ++k) {
      x[k] = kFarPaddingM;
      y[k] = kFarPaddingM;
      tol[k] = 0.0f;
    }
    const float ox = uniform();
    const float oy = uniform();
    const float bound = 0.5f * (uniform() + 8.0f);
    const LandmarkMask fast = near_mask(x, y, tol, n, ox, oy, bound);
    const LandmarkMask ref = near_mask_scalar(x, y, tol, n, ox, oy, bound);
    CHECK(fast == ref);
    CHECK((n >= 64 || (ref >> n) == 0));
    for (int32_t k = 0; k < n; ++k) {
      const float ex = x[k] - ox;
      const float ey = y[k] - oy;
      CHECK(((ref >> k) & 1u) == ((ex * ex + ey * ey) <= bound + tol[k] ? 1u : 0u));
    }
    hits += __builtin_popcountll(ref);
  }
  CHECK(hits > 1000);  // the comparison saw both outcomes
}

TEST_CASE("mask bit helpers") {
  CHECK(mask_lowest(0b101000) == 3);
  CHECK(mask_highest(0b101000) == 5);
  CHECK(mask_lowest(LandmarkMask{1} << 63) == 63);
  CHECK(mask_highest(~LandmarkMask{0}) == 63);
}
