// Fréchet distance against scipy.linalg.sqrtm (tests/reference/make_frechet_golden.py) on random,
// correlated and nearly singular covariances, plus properties that need no oracle.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "eval/frechet.hpp"
#include "transgesture/error.hpp"
#include "util/npy.hpp"

namespace tg = transgesture;

namespace {

tg::FrameMatrix load(const std::string& name) {
  const tg::NpyArray a = tg::read_npy(std::string(TG_TEST_DATA) + "/frechet/" + name);
  tg::FrameMatrix m(a.rows(), a.cols());
  for (size_t r = 0; r < a.rows(); ++r)
    for (size_t c = 0; c < a.cols(); ++c) m(r, c) = a.at(r, c);
  return m;
}

tg::FrameMatrix randn(int rows, int cols, std::mt19937_64& rng) {
  std::normal_distribution<double> nd;
  tg::FrameMatrix m(rows, cols);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = nd(rng);
  return m;
}

}  // namespace

TEST(Frechet, MatchesScipyOnGoldenSets) {
  for (const char* c : {"random", "correlated", "nearly_singular"}) {
    const double want = load(std::string(c) + "_fd.npy")(0, 0);
    const tg::FrameMatrix a = load(std::string(c) + "_a.npy"), b = load(std::string(c) + "_b.npy");
    for (auto route : {tg::FrechetRoute::kCovariance, tg::FrechetRoute::kSamples})
      EXPECT_NEAR(tg::frechet_distance(a, b, route), want, 1e-6 * std::abs(want)) << c << " route " << int(route);
  }
}

TEST(Frechet, Properties) {
  std::mt19937_64 rng(7);
  const tg::FrameMatrix a = randn(100, 5, rng), b = randn(80, 5, rng);
  EXPECT_NEAR(tg::frechet_distance(a, a), 0.0, 1e-9);
  EXPECT_NEAR(tg::frechet_distance(a, b), tg::frechet_distance(b, a), 1e-9);
  // A shift by v adds |v|^2 exactly (covariances unchanged).
  tg::FrameMatrix s = a;
  s.array() += 2.0;
  EXPECT_NEAR(tg::frechet_distance(a, s), 5 * 4.0, 1e-9);
  // 1-D: (m1 - m2)^2 + (sd1 - sd2)^2.
  tg::FrameMatrix x(4, 1), y(4, 1);
  x << 0, 1, 2, 3;  // mean 1.5, var 5/3
  y << 0, 2, 4, 6;  // mean 3, var 20/3
  EXPECT_NEAR(tg::frechet_distance(x, y), 2.25 + std::pow(std::sqrt(20.0 / 3) - std::sqrt(5.0 / 3), 2), 1e-12);
  // np.cov divides by N - 1.
  EXPECT_NEAR(tg::fit_gaussian(x).cov(0, 0), 5.0 / 3, 1e-12);
}

TEST(Frechet, RoutesAgreeWithFewerSamplesThanDimensions) {
  std::mt19937_64 rng(8);
  const tg::FrameMatrix a = randn(30, 60, rng), b = randn(25, 60, rng) * 1.5;
  // Rank-deficient covariances: the covariance route takes square roots of ~30 eigenvalues
  // that are 0 up to rounding (each ~1e-7 after the root), so agreement is ~1e-8 relative.
  const double cov = tg::frechet_distance(a, b, tg::FrechetRoute::kCovariance);
  EXPECT_NEAR(tg::frechet_distance(a, b, tg::FrechetRoute::kSamples), cov, 1e-7 * cov);
}

TEST(Frechet, RejectsBadInput) {
  tg::FrameMatrix one(1, 3), a(5, 3), b(5, 4);
  one.setZero();
  a.setRandom();
  b.setRandom();
  EXPECT_THROW(tg::frechet_distance(one, a), tg::Error);
  EXPECT_THROW(tg::frechet_distance(a, b), tg::Error);
  a(2, 1) = NAN;
  EXPECT_THROW(tg::frechet_distance(a, a), tg::Error);
}
