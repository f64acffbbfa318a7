// Resampling: unbiasedness (statistical, fixed seeds), the thesis tree, Neff.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "estimator/resample.hpp"
#include "estimator/rng.hpp"

using namespace poleslam::estimator;

TEST_CASE("Neff from log weights") {
  std::vector<double> w(8);
  std::vector<float> equal(8, -3.0f);
  CHECK(normalize_log_weights(equal.data(), 8, w.data()) == doctest::Approx(8.0));
  std::vector<float> one_hot(8, -1000.0f);
  one_hot[3] = 0.0f;
  CHECK(normalize_log_weights(one_hot.data(), 8, w.data()) == doctest::Approx(1.0));
  CHECK(w[3] == doctest::Approx(1.0));
  // w proportional to 1, 1, 2: normalised .25 .25 .5 -> Neff = 1 / (1/16 + 1/16 + 1/4) = 8/3
  std::vector<float> lw = {0.0f, 0.0f, std::log(2.0f)};
  CHECK(normalize_log_weights(lw.data(), 3, w.data()) == doctest::Approx(8.0 / 3.0).epsilon(1e-6));
  // Huge log weights do not overflow (max is subtracted first).
  std::vector<float> big = {80000.0f, 80000.0f};
  CHECK(normalize_log_weights(big.data(), 2, w.data()) == doctest::Approx(2.0));
}

TEST_CASE("systematic resampling copies each particle floor or ceil of M w times") {
  const std::vector<double> w = {0.1, 0.35, 0.05, 0.3, 0.2};
  const int32_t m = 5;
  std::vector<int32_t> idx(m);
  for (int trial = 0; trial < 200; ++trial) {
    const RngKey key{11, static_cast<uint64_t>(trial), 0, RngStream::kResample};
    const auto r = rng_block(key, 0);
    resample_systematic(w.data(), m, u64_to_unit(r.v[0], r.v[1]), idx.data());
    std::vector<int> count(m, 0);
    for (int i = 0; i < m; ++i) {
      count[idx[i]]++;
      if (i > 0) CHECK(idx[i] >= idx[i - 1]);
    }
    for (int i = 0; i < m; ++i) {
      CHECK(count[i] >= static_cast<int>(std::floor(m * w[i])));
      CHECK(count[i] <= static_cast<int>(std::ceil(m * w[i])));
    }
  }
}

TEST_CASE("systematic counts are exactly the histogram of the systematic indices") {
  // Weights with zeros, a dominant particle, ties and round-off in the running sum; positions
  // from many u0 including the ends of [0, 1).
  uint64_t z = 12345;
  auto next = [&z]() {
    z = z * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
  };
  for (int32_t m : {1, 2, 3, 7, 64, 1000, 1024}) {
    std::vector<double> w(m);
    std::vector<int32_t> idx(m);
    std::vector<int32_t> count(m);
    for (int trial = 0; trial < 300; ++trial) {
      double sum = 0.0;
      for (int32_t i = 0; i < m; ++i) {
        const double u = next();
        w[i] = trial % 5 == 0 ? 1.0 : (u < 0.3 ? 0.0 : (u < 0.31 ? 1e3 : u));
        sum += w[i];
      }
      if (sum == 0.0) w[0] = sum = 1.0;
      for (double& x : w) x /= sum;
      const double u0 = trial == 0 ? 0.0 : (trial == 1 ? 1.0 - 1e-16 : next());
      resample_systematic(w.data(), m, u0, idx.data());
      resample_systematic_counts(w.data(), m, u0, count.data());
      std::vector<int32_t> hist(m, 0);
      for (int32_t i = 0; i < m; ++i) hist[idx[i]]++;
      INFO("m " << m << " trial " << trial);
      REQUIRE(hist == count);
    }
  }
}

TEST_CASE("systematic resampling is unbiased: mean copies = M w (fixed seed)") {
  const int32_t m = 64;
  std::vector<double> w(m);
  double sum = 0.0;
  for (int i = 0; i < m; ++i) sum += (w[i] = 1.0 + (i % 7) * (i % 3));
  for (double& x : w) x /= sum;
  std::vector<double> mean(m, 0.0);
  std::vector<int32_t> idx(m);
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    const auto r = rng_block(RngKey{5, static_cast<uint64_t>(t), 0, RngStream::kResample}, 0);
    resample_systematic(w.data(), m, u64_to_unit(r.v[0], r.v[1]), idx.data());
    for (int i = 0; i < m; ++i) mean[idx[i]] += 1.0 / trials;
  }
  for (int i = 0; i < m; ++i) {
    // Per trial the count is floor or ceil of M w: Bernoulli spread <= 0.5, so 4000 trials give
    // a standard error <= 0.008; 0.05 is > 6 sigma.
    CHECK(std::fabs(mean[i] - m * w[i]) < 0.05);
  }
}

TEST_CASE("thesis sum tree reproduces the thesis's Table 3.1") {
  const double w[4] = {0.15, 0.5, 0.1, 0.25};
  double tree[7];
  build_sum_tree(w, 4, 4, tree);
  // Figure 3.3b: 1 0.65 0.35 0.15 0.5 0.1 0.25
  CHECK(tree[0] == doctest::Approx(1.0));
  CHECK(tree[1] == doctest::Approx(0.65));
  CHECK(tree[2] == doctest::Approx(0.35));
  CHECK(tree[3] == doctest::Approx(0.15));
  // Table 3.1: random numbers 0.325 0.901 0.546 0.118 select particles 2 4 2 1 (1-based).
  CHECK(sum_tree_search(tree, 4, 0.325) == 1);
  CHECK(sum_tree_search(tree, 4, 0.901) == 3);
  CHECK(sum_tree_search(tree, 4, 0.546) == 1);
  CHECK(sum_tree_search(tree, 4, 0.118) == 0);
}

TEST_CASE("tree search never picks zero-weight padding or zero-weight particles") {
  const double w[5] = {0.2, 0.0, 0.3, 0.5, 0.0};
  double tree[15];
  build_sum_tree(w, 5, 8, tree);
  for (int i = 0; i < 1000; ++i) {
    const int32_t k = sum_tree_search(tree, 8, (i + 0.5) / 1000.0);
    CHECK(k >= 0);
    CHECK(k < 5);
    CHECK(w[k] > 0.0);
  }
  CHECK(sum_tree_search(tree, 8, 0.999999999) == 3);
}

TEST_CASE("multinomial tree resampling frequencies pass a chi-square test (fixed seed)") {
  const int32_t n = 6;
  const double w[n] = {0.05, 0.1, 0.15, 0.2, 0.2, 0.3};
  const int32_t n2 = next_pow2(n);
  std::vector<double> tree(2 * n2 - 1);
  build_sum_tree(w, n, n2, tree.data());
  std::vector<int> count(n, 0);
  const int draws = 60000;
  for (int i = 0; i < draws; ++i) {
    const auto r = rng_block(RngKey{3, 9, static_cast<uint32_t>(i), RngStream::kResample}, 0);
    count[sum_tree_search(tree.data(), n2, u64_to_unit(r.v[0], r.v[1]))]++;
  }
  double chi2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double e = draws * w[i];
    chi2 += (count[i] - e) * (count[i] - e) / e;
  }
  CHECK(chi2 < 20.5);  // chi2(5) at p = 0.001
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
