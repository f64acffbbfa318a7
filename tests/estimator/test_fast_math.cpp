// The inline sine, cosine and logarithm against double precision, over the ranges the filter
// uses and beyond.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>

#include "estimator/fast_math.hpp"
#include "estimator/rng.hpp"
#include "units/angle.hpp"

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
    const double a = poleslam::units::kTwoPi * static_cast<double>(u);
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

TEST_CASE("ps_acos is within 2.5e-7 of acos on [-1, 1], relative 1.5e-7 near 1") {
  double worst = 0.0;
  float worst_x = 0.0f;
  for (int32_t i = -(1 << 21); i <= (1 << 21); ++i) {
    const float x = static_cast<float>(i) / static_cast<float>(1 << 21);
    const double e = std::fabs(ps_acos(x) - std::acos(static_cast<double>(x)));
    if (e > worst) {
      worst = e;
      worst_x = x;
    }
  }
  INFO("worst " << worst << " at x = " << worst_x);
  CHECK(worst < 2.5e-7);
  // Cosines near 1 (thesis weights): small angles keep their relative accuracy.
  double worst_rel = 0.0;
  for (int32_t i = 1; i <= 1000000; ++i) {
    const float x = 1.0f - static_cast<float>(i) * 6e-8f;
    const double ref = std::acos(static_cast<double>(x));
    worst_rel = std::fmax(worst_rel, std::fabs(ps_acos(x) - ref) / ref);
  }
  INFO("worst relative near 1: " << worst_rel);
  CHECK(worst_rel < 1.5e-7);
  CHECK(ps_acos(1.0f) == 0.0f);
  CHECK(ps_acos(-1.0f) == doctest::Approx(3.14159265358979).epsilon(1e-7));
}

TEST_CASE("ps_atan2 is within 3e-7 (1.3 ulp of pi) of atan2 in every quadrant") {
  double worst = 0.0;
  for (int32_t i = 0; i < 2000000; ++i) {
    const double a = -3.14159 + 6.28318 * i / 2000000.0;
    // Varying radius and aspect so that both reductions and every octant are covered.
    const float y = static_cast<float>(std::sin(a) * (1 + i % 7) * 1e-2);
    const float x = static_cast<float>(std::cos(a) * (1 + i % 5) * 1e-2);
    worst = std::fmax(worst, std::fabs(ps_atan2(y, x) - std::atan2(double(y), double(x))));
  }
  INFO("worst " << worst);
  CHECK(worst < 3e-7);
  CHECK(ps_atan2(0.0f, 0.0f) == 0.0f);
  CHECK(ps_atan2(0.0f, 2.0f) == 0.0f);
  CHECK(ps_atan2(1.0f, 0.0f) == doctest::Approx(1.5707963267949).epsilon(1e-7));
  CHECK(ps_atan2(-1.0f, -1.0f) == doctest::Approx(-2.35619449019234).epsilon(1e-7));
}

TEST_CASE("ps_log_d and ps_exp_d are within 4 ulp of log and exp") {
  uint64_t z = 99;
  double worst_log = 0.0;
  for (int32_t i = 0; i < 2000000; ++i) {
    z = z * 6364136223846793005ull + 1442695040888963407ull;
    // Mantissas over [0.5, 1.5), exponents from the subnormal range to 2^1000.
    const double x = std::ldexp(0.5 + static_cast<double>(z >> 11) / 9007199254740992.0,
                                static_cast<int>((z >> 3) % 2070) - 1070);
    const double ref = std::log(x);
    if (std::fabs(ref) < 1e-3) continue;  // near 1: absolute error, checked below
    worst_log = std::fmax(worst_log, std::fabs(ps_log_d(x) - ref) / std::fabs(ref));
  }
  INFO("log worst relative " << worst_log);
  CHECK(worst_log < 1e-15);
  for (int32_t i = -1000; i <= 1000; ++i) {
    const double x = 1.0 + i * 1e-6;
    CHECK(std::fabs(ps_log_d(x) - std::log(x)) < 1e-18 + 4e-16 * std::fabs(std::log(x)));
  }
  CHECK(ps_log_d(1.0) == 0.0);
  CHECK(ps_log_d(0.0) == -HUGE_VAL);
  CHECK(std::isnan(ps_log_d(-1.0)));
  CHECK(ps_log_d(HUGE_VAL) == HUGE_VAL);
  double worst_exp = 0.0;
  for (int32_t i = 0; i <= 2000000; ++i) {
    const double x = -708.0 * i / 2000000.0 + (i % 2 ? 3e-9 : 0.0);
    worst_exp = std::fmax(worst_exp, std::fabs(ps_exp_d(x) - std::exp(x)) / std::exp(x));
  }
  INFO("exp worst relative " << worst_exp);
  CHECK(worst_exp < 1e-15);
  CHECK(ps_exp_d(0.0) == 1.0);
  CHECK(ps_exp_d(-709.0) == 0.0);
  CHECK(ps_exp_d(std::nan("")) == 0.0);
  CHECK(ps_exp_d(1.0) == doctest::Approx(2.718281828459045).epsilon(1e-15));
}
