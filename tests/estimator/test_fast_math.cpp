// The inline sine, cosine and logarithm against double precision, over the ranges the filter
// uses and beyond.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>

#include "estimator/fast_math.hpp"
#include "estimator/rng.hpp"

using namespace poleslam::estimator;

namespace {

/// |ps_sincos - (sin, cos)| in double, the larger of the two.
double sincos_error(float x) {
  float s;
  float c;
  ps_sincos(x, &s, &c);
  return std::fmax(std::fabs(s - std::sin(static_cast<double>(x))),
                   std::fabs(c - std::cos(static_cast<double>(x))));
}

/// ps_log's error over its tolerance (3e-7 relative, 1e-7 absolute near 1).
double log_error_ratio(float x) {
  const double ref = std::log(static_cast<double>(x));
  return std::fabs(ps_log(x) - ref) / std::fmax(std::fabs(ref) * 3e-7, 1e-7);
}

}  // namespace

TEST_CASE("ps_sincos is within 2.5e-7 of sin and cos for |x| <= 1000") {
  double worst = 0.0;
  double worst_x = 0.0;
  auto check = [&](float x) {
    const double e = sincos_error(x);
    if (e > worst) {
      worst = e;
      worst_x = x;
    }
  };
  // Every 1e-4 rad over two turns either side of 0, then a coarse sweep to 1000 rad.
  for (int32_t i = -125664; i <= 125664; ++i) check(static_cast<float>(i) * 1e-4f);
  for (int32_t i = -100000; i <= 100000; ++i) check(static_cast<float>(i) * 0.01f + 0.00371f);
  INFO("worst " << worst << " at x = " << worst_x);
  CHECK(worst < 2.5e-7);
  // Exact where it must be: quadrant boundaries give the right signs.
  float s;
  float c;
  ps_sincos(0.0f, &s, &c);
  CHECK(s == 0.0f);
  CHECK(c == 1.0f);
  ps_sincos(-3.14159265f, &s, &c);
  CHECK(c == doctest::Approx(-1.0).epsilon(1e-7));
  CHECK(std::fabs(s) < 1e-6f);
}

TEST_CASE("ps_sincos_turns is within 2.5e-7 of sin and cos of 2 pi u on [0, 1]") {
  double worst = 0.0;
  for (int32_t i = 0; i <= (1 << 20); ++i) {
    const float u = static_cast<float>(i) / static_cast<float>(1 << 20);
    float s;
    float c;
    ps_sincos_turns(u, &s, &c);
    const double a = 6.283185307179586 * static_cast<double>(u);
    worst = std::fmax(worst, std::fmax(std::fabs(s - std::sin(a)), std::fabs(c - std::cos(a))));
  }
  INFO("worst " << worst);
  CHECK(worst < 2.5e-7);
}

TEST_CASE("ps_log is within 3e-7 relative of log over the normal floats") {
  double worst = 0.0;
  float worst_x = 0.0f;
  auto check = [&](uint32_t bits) {
    const float x = bits_to_float(static_cast<int32_t>(bits));
    const double r = log_error_ratio(x);
    if (r > worst) {
      worst = r;
      worst_x = x;
    }
  };
  // Every 64th float from the smallest normal to the largest finite, plus all of [0.5, 2).
  for (uint32_t bits = 0x00800000u; bits < 0x7f800000u; bits += 64u) check(bits);
  for (uint32_t bits = 0x3f000000u; bits < 0x40000000u; ++bits) check(bits);
  INFO("worst error / tolerance " << worst << " at x = " << worst_x);
  CHECK(worst < 1.0);
  CHECK(ps_log(1.0f) == 0.0f);
  CHECK(ps_log(2.0f) == doctest::Approx(0.6931471805599453).epsilon(1e-7));
}

TEST_CASE("Box-Muller draws from ps_log and ps_sincos_turns are standard normal") {
  // 2^21 draws: mean, variance, the mass within 1, 2, 3 sigma and the pair correlation against
  // their exact values, with tolerances of about 5 standard errors.
  const int32_t n = 1 << 20;
  double sum = 0.0, sum2 = 0.0, cross = 0.0;
  int64_t within[3] = {0, 0, 0};
  for (int32_t i = 0; i < n; ++i) {
    const NormalPair q =
        rng_normals2(RngKey{77, 5, static_cast<uint32_t>(i), RngStream::kMotion}, 0);
    for (const float v : {q.n0, q.n1}) {
      sum += v;
      sum2 += static_cast<double>(v) * v;
      for (int k = 0; k < 3; ++k) within[k] += std::fabs(v) < static_cast<float>(k + 1) ? 1 : 0;
    }
    cross += static_cast<double>(q.n0) * q.n1;
  }
  const double m = 2.0 * n;
  CHECK(std::fabs(sum / m) < 5.0 / std::sqrt(m));
  CHECK(std::fabs(sum2 / m - 1.0) < 5.0 * std::sqrt(2.0 / m));
  CHECK(std::fabs(cross / n) < 5.0 / std::sqrt(static_cast<double>(n)));
  const double expect[3] = {0.682689492137086, 0.954499736103642, 0.997300203936740};
  for (int k = 0; k < 3; ++k) {
    const double p = within[k] / m;
    INFO("within " << k + 1 << " sigma: " << p);
    CHECK(std::fabs(p - expect[k]) < 5.0 * std::sqrt(expect[k] * (1.0 - expect[k]) / m));
  }
}
