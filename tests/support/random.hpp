// Reproducible test inputs: n floats uniform in [-1, 1) from a seeded Mersenne Twister.
#pragma once
#include <random>
#include <vector>

namespace transgesture::test {

inline std::vector<float> rnd(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> v(n);
  for (auto& x : v) x = u(rng);
  return v;
}

}  // namespace transgesture::test
