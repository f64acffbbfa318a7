// Resampling on fixed-point weights: the integer helpers, Neff, the systematic and multinomial
// draws (exactness, unbiasedness with fixed seeds), the thesis's Table 3.1 and the in-place copy
// plan.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "estimator/capacity.hpp"
#include "estimator/resample.hpp"
#include "estimator/rng.hpp"

using namespace poleslam::estimator;

namespace {

/// A fixed sequence of 64-bit values (LCG): test inputs, not filter draws.
struct Lcg {
  uint64_t z = 12345;
  uint64_t next() {
    z = z * 6364136223846793005ull + 1442695040888963407ull;
    return z;
  }
  double unit() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
};

std::vector<uint64_t> fixed_weights(const std::vector<double>& w) {
  const int32_t bits = weight_fixed_bits(static_cast<int32_t>(w.size()));
  const double max = *std::max_element(w.begin(), w.end());
  std::vector<uint64_t> q;
  for (double x : w) q.push_back(weight_to_fixed(x / max, bits));
  return q;
}

/// Systematic counts of q for the random words (hi, lo), and the CDF.
std::vector<int32_t> systematic(const std::vector<uint64_t>& q, uint32_t hi, uint32_t lo,
                                std::vector<uint64_t>* cdf_out = nullptr) {
  const int32_t m = static_cast<int32_t>(q.size());
  std::vector<uint64_t> cdf(q.size());
  const uint64_t total = fixed_cdf(q.data(), m, cdf.data());
  std::vector<int32_t> count(q.size());
  systematic_counts(cdf.data(), m, systematic_grid(total, m, hi, lo), count.data());
  if (cdf_out) *cdf_out = cdf;
  return count;
}

}  // namespace

TEST_CASE("128-bit products and sums are exact") {
  Lcg g;
  for (int i = 0; i < 100000; ++i) {
    const uint64_t a = g.next() >> (i % 40);
    const uint64_t b = g.next() >> (i % 23);
    __extension__ typedef unsigned __int128 u128;
    const u128 ref = static_cast<u128>(a) * b;
    const U128 p = u128_mul(a, b);
    REQUIRE(p.lo == static_cast<uint64_t>(ref));
    REQUIRE(p.hi == static_cast<uint64_t>(ref >> 64));
    const U128 s = u128_add(p, U128{0, ~uint64_t{0}});
    const u128 rs = ref + ~uint64_t{0};
    REQUIRE(s.lo == static_cast<uint64_t>(rs));
    REQUIRE(s.hi == static_cast<uint64_t>(rs >> 64));
  }
  CHECK(mulhi_u64(~uint64_t{0}, ~uint64_t{0}) == ~uint64_t{0} - 1);
}

TEST_CASE("fixed-point weights: scale, clamps, Neff") {
  CHECK(weight_fixed_bits(1) == 62);
  CHECK(weight_fixed_bits(1024) == 52);
  CHECK(weight_fixed_bits(1025) == 51);
  CHECK(weight_fixed_bits(kMaxParticles) == 40);
  CHECK(weight_to_fixed(1.0, 52) == (uint64_t{1} << 52));
  CHECK(weight_to_fixed(0.5, 52) == (uint64_t{1} << 51));
  CHECK(weight_to_fixed(2.0, 52) == (uint64_t{1} << 52));
  CHECK(weight_to_fixed(std::nan(""), 52) == 0u);
  CHECK(weight_to_fixed(-1.0, 52) == 0u);
  CHECK(weight_to_fixed(1e-17, 52) == 0u);
  CHECK(relative_weight(0.0f) == 1.0);
  CHECK(relative_weight(std::nanf("")) == 0.0);
  CHECK(relative_weight(-1000.0f) == 0.0);
  // Neff: equal weights -> m; one dominant -> 1; w proportional to 1, 1, 2 -> 8/3.
  auto neff = [](const std::vector<double>& w) {
    const std::vector<uint64_t> q = fixed_weights(w);
    uint64_t t = 0;
    U128 s2{0, 0};
    for (uint64_t x : q) {
      t += x;
      s2 = u128_add(s2, u128_mul(x, x));
    }
    return neff_from_fixed(t, s2);
  };
  CHECK(neff(std::vector<double>(8, 0.3)) == doctest::Approx(8.0));
  std::vector<double> one_hot(8, 1e-30);
  one_hot[3] = 1.0;
  CHECK(neff(one_hot) == doctest::Approx(1.0));
  CHECK(neff({1.0, 1.0, 2.0}) == doctest::Approx(8.0 / 3.0).epsilon(1e-12));
  CHECK(neff_from_fixed(0, U128{0, 0}) == 0.0);
}

TEST_CASE("systematic: counts are the positions' histogram and floor or ceil of M w") {
  // Weights with zeros, a dominant particle and ties; many random words including the extremes.
  Lcg g;
  for (int32_t m : {1, 2, 3, 7, 64, 1000, 1024}) {
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<double> w(static_cast<size_t>(m));
      for (double& x : w) {
        const double u = g.unit();
        x = trial % 5 == 0 ? 1.0 : (u < 0.3 ? 0.0 : (u < 0.31 ? 1e3 : u));
      }
      w[0] = std::max(w[0], 1e-3);
      const std::vector<uint64_t> q = fixed_weights(w);
      const uint32_t hi = trial == 0 ? 0u : (trial == 1 ? ~0u : static_cast<uint32_t>(g.next()));
      const uint32_t lo = trial == 1 ? ~0u : static_cast<uint32_t>(g.next());
      std::vector<uint64_t> cdf;
      const std::vector<int32_t> count = systematic(q, hi, lo, &cdf);
      const uint64_t total = cdf.back();
      const SystematicGrid grid = systematic_grid(total, m, hi, lo);
      // Brute force: every position searched in the CDF.
      std::vector<int32_t> hist(static_cast<size_t>(m), 0);
      for (int32_t k = 0; k < m; ++k) {
        const uint64_t p = systematic_position(grid, k);
        REQUIRE(p < total);
        if (k > 0) REQUIRE(p >= systematic_position(grid, k - 1));
        hist[static_cast<size_t>(cdf_search([&](int32_t s) { return cdf[s]; }, m, p))]++;
      }
      INFO("m " << m << " trial " << trial);
      REQUIRE(hist == count);
      for (int32_t s = 0; s < m; ++s) {
        const double mw = m * static_cast<double>(q[s]) / static_cast<double>(total);
        REQUIRE(count[s] >= static_cast<int32_t>(std::floor(mw - 1e-9)));
        REQUIRE(count[s] <= static_cast<int32_t>(std::ceil(mw + 1e-9)));
        if (q[s] == 0) REQUIRE(count[s] == 0);
      }
    }
  }
}

TEST_CASE("systematic resampling is unbiased: mean copies = M w (fixed seed)") {
  const int32_t m = 64;
  std::vector<double> w(m);
  for (int i = 0; i < m; ++i) w[i] = 1.0 + (i % 7) * (i % 3);
  const std::vector<uint64_t> q = fixed_weights(w);
  uint64_t total = 0;
  for (uint64_t x : q) total += x;
  std::vector<double> mean(m, 0.0);
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    const auto r = rng_block(RngKey{5, static_cast<uint64_t>(t), 0, RngStream::kResample}, 0);
    const std::vector<int32_t> count = systematic(q, r.v[0], r.v[1]);
    for (int i = 0; i < m; ++i) mean[i] += count[i] / static_cast<double>(trials);
  }
  for (int i = 0; i < m; ++i) {
    // Per trial the count is floor or ceil of M w: Bernoulli spread <= 0.5, so 4000 trials give
    // a standard error <= 0.008; 0.05 is > 6 sigma.
    CHECK(std::fabs(mean[i] - m * static_cast<double>(q[i]) / static_cast<double>(total)) < 0.05);
  }
}

TEST_CASE("multinomial draws reproduce the thesis's Table 3.1") {
  const std::vector<double> w = {0.15, 0.5, 0.1, 0.25};
  const std::vector<uint64_t> q = fixed_weights(w);
  std::vector<uint64_t> cdf(4);
  const uint64_t total = fixed_cdf(q.data(), 4, cdf.data());
  // Table 3.1: random numbers 0.325 0.901 0.546 0.118 select particles 2 4 2 1 (1-based).
  const double u[4] = {0.325, 0.901, 0.546, 0.118};
  const int32_t expect[4] = {1, 3, 1, 0};
  for (int i = 0; i < 4; ++i) {
    const uint64_t d = static_cast<uint64_t>(u[i] * static_cast<double>(total));
    CHECK(cdf_search([&](int32_t s) { return cdf[s]; }, 4, d) == expect[i]);
  }
  // The draw maps 64 random bits onto [0, Q).
  CHECK(multinomial_draw(total, 0u, 0u) == 0u);
  CHECK(multinomial_draw(total, ~0u, ~0u) == total - 1);
  CHECK(multinomial_draw(total, 0x80000000u, 0u) == total / 2);
}

TEST_CASE("multinomial frequencies pass a chi-square test; zero weights are never drawn") {
  const std::vector<double> w = {0.05, 0.0, 0.1, 0.15, 0.2, 0.2, 0.3, 0.0};
  const int32_t n = static_cast<int32_t>(w.size());
  const std::vector<uint64_t> q = fixed_weights(w);
  std::vector<uint64_t> cdf(q.size());
  const uint64_t total = fixed_cdf(q.data(), n, cdf.data());
  std::vector<int> count(q.size(), 0);
  const int draws = 60000;
  for (int i = 0; i < draws; ++i) {
    const auto r = rng_block(RngKey{3, 9, static_cast<uint32_t>(i), RngStream::kResample}, 0);
    count[cdf_search([&](int32_t s) { return cdf[s]; }, n,
                     multinomial_draw(total, r.v[0], r.v[1]))]++;
  }
  double chi2 = 0.0;
  for (int i = 0; i < n; ++i) {
    if (w[i] == 0.0) {
      CHECK(count[i] == 0);
      continue;
    }
    const double e = draws * w[i];
    chi2 += (count[i] - e) * (count[i] - e) / e;
  }
  CHECK(chi2 < 20.5);  // chi2(5) at p = 0.001
}

TEST_CASE("copy plan: survivors keep their slot, extra copies fill the holes in order") {
  const std::vector<int32_t> count = {0, 3, 1, 0, 0, 2, 1, 1};  // sums to 8, holes 0, 3, 4
  std::vector<int32_t> src(8), dst(8), anc(8);
  const int32_t n = resample_copy_plan(count.data(), 8, src.data(), dst.data(), anc.data());
  REQUIRE(n == 3);
  // Extra copies in source order (1, 1, 5) into the holes in slot order (0, 3, 4).
  CHECK(src[0] == 1);
  CHECK(dst[0] == 0);
  CHECK(src[1] == 1);
  CHECK(dst[1] == 3);
  CHECK(src[2] == 5);
  CHECK(dst[2] == 4);
  CHECK(anc == std::vector<int32_t>{1, 1, 2, 1, 5, 5, 6, 7});
}

TEST_CASE("copy plan of random counts: ancestors' histogram is the counts, sources never move") {
  Lcg g;
  for (int trial = 0; trial < 500; ++trial) {
    const int32_t m = 1 + static_cast<int32_t>(g.next() % 300);
    std::vector<int32_t> count(static_cast<size_t>(m), 0);
    for (int32_t k = 0; k < m; ++k) {
      // Draws concentrated on a few particles in some trials, spread in others.
      const uint64_t r = g.next();
      count[static_cast<size_t>(trial % 3 == 0 ? (r >> 33) % 3 : (r >> 33) % m)]++;
    }
    std::vector<int32_t> src(static_cast<size_t>(m)), dst(static_cast<size_t>(m));
    std::vector<int32_t> anc(static_cast<size_t>(m));
    const int32_t n = resample_copy_plan(count.data(), m, src.data(), dst.data(), anc.data());
    std::vector<int32_t> hist(static_cast<size_t>(m), 0);
    int32_t holes = 0;
    for (int32_t i = 0; i < m; ++i) {
      hist[static_cast<size_t>(anc[i])]++;
      if (count[i] > 0) REQUIRE(anc[i] == i);
      holes += count[i] == 0 ? 1 : 0;
    }
    REQUIRE(hist == count);
    REQUIRE(n == holes);
    for (int32_t c = 0; c < n; ++c) {
      REQUIRE(count[dst[c]] == 0);
      REQUIRE(count[src[c]] > 1);
      if (c > 0) REQUIRE(dst[c] > dst[c - 1]);
      if (c > 0) REQUIRE(src[c] >= src[c - 1]);
    }
  }
}

TEST_CASE("uniforms from Philox are in range and keyed") {
  const auto a = rng_block(RngKey{1, 2, 3, RngStream::kMotion}, 0);
  const auto b = rng_block(RngKey{1, 2, 3, RngStream::kMotion}, 0);
  const auto c = rng_block(RngKey{1, 2, 4, RngStream::kMotion}, 0);
  CHECK(a.v[0] == b.v[0]);
  CHECK(a.v[0] != c.v[0]);
  CHECK(u32_to_open01(0u) > 0.0f);
  CHECK(u32_to_open01(0xFFFFFFFFu) < 1.0f);
  CHECK(u64_to_unit(0xFFFFFFFFu, 0xFFFFFFFFu) < 1.0);
}
