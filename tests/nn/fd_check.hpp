// Helpers of the nn kernel tests: random vectors and central-difference gradient checks in
// double, shared by test_nn.cpp and test_nn_conv.cpp.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

namespace transgesture::nn::test {

using Vec = std::vector<double>;

inline Vec randn(size_t n, std::mt19937_64& rng, double s = 1.0) {
  std::normal_distribution<double> nd(0, s);
  Vec v(n);
  for (auto& x : v) x = nd(rng);
  return v;
}

inline double dot(const Vec& a, const Vec& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// Central differences of f with respect to every element of v, against grad.
inline void expect_fd(Vec& v, const Vec& grad, const std::function<double()>& f, const char* what) {
  ASSERT_EQ(v.size(), grad.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const double keep = v[i], h = 1e-6;
    v[i] = keep + h;
    const double fp = f();
    v[i] = keep - h;
    const double fm = f();
    v[i] = keep;
    const double num = (fp - fm) / (2 * h);
    EXPECT_NEAR(grad[i], num, 1e-6 * (1 + std::abs(num))) << what << "[" << i << "]";
  }
}

}  // namespace transgesture::nn::test
