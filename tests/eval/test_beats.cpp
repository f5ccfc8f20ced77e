// Beat consistency against tests/reference/make_beats_golden.py (scipy's argrelextrema on
// synthetic ellipses with known speed minima), canonical correlation against
// make_cca_golden.py (QR + SVD), L1 diversity and canonical correlation by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "eval/beats.hpp"
#include "transgesture/error.hpp"
#include "util/npy.hpp"

namespace tg = transgesture;

namespace {

tg::NpyArray golden(const std::string& name) { return tg::read_npy(std::string(TG_TEST_DATA) + "/beats/" + name); }

tg::FrameMatrix matrix(const tg::NpyArray& a) {
  tg::FrameMatrix m(a.rows(), a.cols());
  for (size_t i = 0; i < a.data.size(); ++i) m.data()[i] = a.data[i];
  return m;
}

}  // namespace

TEST(Beats, MatchesReferenceOnSyntheticEllipses) {
  const tg::FrameMatrix p = matrix(golden("positions.npy"));
  const std::vector<double> audio = golden("audio_times.npy").data;
  for (int j = 0; j < 4; ++j) {
    const std::vector<double> speed = tg::joint_speed(p, j, 30);
    double mean = 0;
    for (double s : speed) mean += s / speed.size();
    const std::vector<int64_t> got = tg::speed_minima(speed, 7, 0.1 * mean);
    const std::vector<double> want = golden("minima_j" + std::to_string(j) + ".npy").data;
    ASSERT_EQ(got.size(), want.size()) << "joint " << j;
    for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], static_cast<int64_t>(want[i])) << "joint " << j;
  }
  EXPECT_NEAR(tg::beat_consistency(p, 30, audio, {}), golden("score.npy").data[0], 1e-12);
}

TEST(Beats, AlignmentByHand) {
  // Beats exactly on motion beats score 1; 0.3 s away exp(-1/2); no motion beats 0.
  EXPECT_DOUBLE_EQ(tg::beat_alignment({1.0, 2.0}, {1.0, 2.0, 5.0}, 0.3), 1.0);
  EXPECT_NEAR(tg::beat_alignment({1.3}, {1.0, 2.0}, 0.3), std::exp(-0.5), 1e-12);
  EXPECT_EQ(tg::beat_alignment({1.0}, {}, 0.3), 0.0);
  EXPECT_THROW(tg::beat_alignment({}, {1.0}, 0.3), tg::Error);
  // Minima: strict over ±order, ends excluded, slow minima (at rest) excluded.
  const std::vector<double> v = {5, 3, 4, 6, 2, 6, 7, 0.5, 7};
  EXPECT_EQ(tg::speed_minima(v, 1, 1.0), (std::vector<int64_t>{1, 4}));
  EXPECT_EQ(tg::speed_minima(v, 2, 0.0), (std::vector<int64_t>{1, 4, 7}));  // t - 2 clips to frame 0
  EXPECT_THROW(tg::beat_consistency(tg::FrameMatrix::Zero(10, 3), 30, {0.1}, {0.3, 0, 1}), tg::Error);
  const std::vector<double> wrong = {1.0, 2.0};
  EXPECT_THROW(tg::beat_consistency(tg::FrameMatrix::Zero(10, 3), 30, {0.1}, {}, &wrong), tg::Error);
}

TEST(Beats, CanonicalCorrelationMatchesQrReference) {
  const double want = golden("cca_r.npy").data[0];
  EXPECT_NEAR(tg::canonical_correlation(matrix(golden("cca_x.npy")), matrix(golden("cca_y.npy"))), want, 1e-6);
}

TEST(Beats, DiversityAndCanonicalCorrelation) {
  tg::FrameMatrix p(4, 2);
  p << 0, 1, 2, 1, 4, 1, 6, 1;  // column 0 mean 3: |d| = 3 1 1 3; column 1 constant
  EXPECT_DOUBLE_EQ(tg::l1_diversity(p), 2.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> nd;
  tg::FrameMatrix x(500, 3), y(500, 4), z(500, 4);
  for (int i = 0; i < x.size(); ++i) x.data()[i] = nd(rng);
  for (int i = 0; i < z.size(); ++i) z.data()[i] = nd(rng);
  // y's first column is a mix of x's plus a little noise: first canonical correlation ~ 1.
  y = z * 0.01;
  y.col(0) += x.col(0) - 2 * x.col(1);
  EXPECT_GT(tg::canonical_correlation(x, y), 0.999);
  EXPECT_LT(tg::canonical_correlation(x, z), 0.3);
  // One dimension each: |Pearson correlation|.
  tg::FrameMatrix a(5, 1), b(5, 1);
  a << 1, 2, 3, 4, 5;
  b << 2, 1, 4, 3, 6;
  EXPECT_NEAR(tg::canonical_correlation(a, b), 10 / std::sqrt(148.0), 1e-6);  // cov 10, vars 10 and 14.8
  EXPECT_EQ(tg::canonical_correlation(a, tg::FrameMatrix::Ones(5, 2)), 0.0);
  EXPECT_THROW(tg::canonical_correlation(a, tg::FrameMatrix::Ones(4, 1)), tg::Error);
}
