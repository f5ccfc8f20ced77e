// The packed small-M GEMM of the training engine (src/nn/packed.hpp) against a plain
// double-precision triple loop: every tile height, full and partial panels, bias, accumulate,
// both packings and a split of the panels (as over threads); the float kernel on every SIMD
// target this build has and this CPU runs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "nn/packed.hpp"
#include "support/random.hpp"
#include "support/simd_targets.hpp"

using transgesture::nn::PackedMatrix;
using transgesture::nn::packed_gemm;
using transgesture::test::rnd;

namespace {

// y[m, out] = x[m, in] W^T + b (W [out, in]) in double.
std::vector<double> ref_forward(int m, int in, int out, const std::vector<float>& x,
                                const std::vector<float>& w, const float* b) {
  std::vector<double> y(size_t(m) * out);
  for (int r = 0; r < m; ++r)
    for (int j = 0; j < out; ++j) {
      double s = b ? b[j] : 0.0;
      for (int k = 0; k < in; ++k) s += double(x[r * in + k]) * w[j * in + k];
      y[r * out + j] = s;
    }
  return y;
}

void expect_close(const std::vector<float>& got, const std::vector<double>& want, int k) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i)
    ASSERT_NEAR(got[i], want[i], 1e-5 * k) << "element " << i;
}

}  // namespace

TEST(PackedGemm, ForwardMatchesReferenceForAllShapes) {
  transgesture::test::ForEachTarget([](const std::string&) {
  for (int m : {1, 2, 3, 4, 5, 6, 7, 11, 16, 32})
    for (auto [in, out] : {std::pair{256, 768}, std::pair{54, 256}, std::pair{256, 54},
                           std::pair{7, 5}, std::pair{16, 33}}) {
      SCOPED_TRACE(testing::Message() << "m " << m << " in " << in << " out " << out);
      auto x = rnd(size_t(m) * in, 1), w = rnd(size_t(out) * in, 2), b = rnd(out, 3);
      PackedMatrix<float> p;
      p.pack_transposed(w.data(), out, in);
      EXPECT_EQ(p.k, in);
      EXPECT_EQ(p.n, out);
      std::vector<float> y(size_t(m) * out, 99.0f);
      packed_gemm<float>(m, x.data(), in, p, y.data(), out, b.data(), false);
      expect_close(y, ref_forward(m, in, out, x, w, b.data()), in);
      packed_gemm<float>(m, x.data(), in, p, y.data(), out, nullptr, false);
      expect_close(y, ref_forward(m, in, out, x, w, nullptr), in);
    }
  });
}

TEST(PackedGemm, PlainPackingComputesInputGradientAndAccumulates) {
  const int m = 16, in = 40, out = 70;  // dx[m, in] (+)= dy[m, out] W, W [out, in]
  auto dy = rnd(size_t(m) * out, 4), w = rnd(size_t(out) * in, 5), dx0 = rnd(size_t(m) * in, 6);
  PackedMatrix<float> p;
  p.pack_plain(w.data(), out, in);
  EXPECT_EQ(p.k, out);
  EXPECT_EQ(p.n, in);
  std::vector<double> want(size_t(m) * in);
  for (int r = 0; r < m; ++r)
    for (int j = 0; j < in; ++j) {
      double s = dx0[r * in + j];
      for (int k = 0; k < out; ++k) s += double(dy[r * out + k]) * w[k * in + j];
      want[r * in + j] = s;
    }
  transgesture::test::ForEachTarget([&](const std::string&) {
    std::vector<float> dx = dx0;
    packed_gemm<float>(m, dy.data(), out, p, dx.data(), in, nullptr, true);
    expect_close(dx, want, out);
  });
}

TEST(PackedGemm, PanelSplitGivesBitwiseSameResultAndLeavesOtherColumns) {
  const int m = 13, in = 64, out = 100;
  auto x = rnd(size_t(m) * in, 7), w = rnd(size_t(out) * in, 8), b = rnd(out, 9);
  PackedMatrix<float> p;
  p.pack_transposed(w.data(), out, in);
  ASSERT_EQ(p.panels(), 7);
  transgesture::test::ForEachTarget([&](const std::string&) {
    std::vector<float> whole(size_t(m) * out), split(size_t(m) * out, -7.0f);
    packed_gemm<float>(m, x.data(), in, p, whole.data(), out, b.data(), false);
    packed_gemm<float>(m, x.data(), in, p, split.data(), out, b.data(), false, 0, 3);
    for (int r = 0; r < m; ++r)
      for (int j = 48; j < out; ++j) EXPECT_EQ(split[r * out + j], -7.0f);  // untouched
    packed_gemm<float>(m, x.data(), in, p, split.data(), out, b.data(), false, 3, 7);
    EXPECT_EQ(whole, split);
  });
}

TEST(PackedGemm, DoubleMatchesReference) {
  const int m = 5, in = 9, out = 20;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> x(m * in), w(out * in), b(out);
  for (auto* v : {&x, &w, &b})
    for (auto& e : *v) e = u(rng);
  PackedMatrix<double> p;
  p.pack_transposed(w.data(), out, in);
  std::vector<double> y(m * out);
  packed_gemm<double>(m, x.data(), in, p, y.data(), out, b.data(), false);
  for (int r = 0; r < m; ++r)
    for (int j = 0; j < out; ++j) {
      double s = b[j];
      for (int k = 0; k < in; ++k) s += x[r * in + k] * w[j * in + k];
      EXPECT_NEAR(y[r * out + j], s, 1e-13);
    }
}
