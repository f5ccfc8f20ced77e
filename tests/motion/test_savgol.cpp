#include <gtest/gtest.h>

#include <string>

#include "motion/savgol.hpp"
#include "transgesture/error.hpp"
#include "util/npy.hpp"

using namespace transgesture;

namespace {
FrameMatrix load(const std::string& name) {
  const NpyArray a = read_npy(std::string(TG_TEST_DATA) + "/savgol/" + name);
  FrameMatrix m(a.rows(), a.cols());
  for (size_t i = 0; i < a.data.size(); ++i) m.data()[i] = a.data[i];
  return m;
}

FrameMatrix stream(const FrameMatrix& x, const SavgolConfig& cfg) {
  SavgolStream s(static_cast<int>(x.cols()), cfg);
  FrameMatrix y(x.rows(), x.cols());
  std::vector<double> out(static_cast<size_t>(s.max_output_frames()) * x.cols());
  long done = 0;
  auto take = [&](int k) {
    for (int i = 0; i < k; ++i, ++done) y.row(done) = Eigen::Map<Eigen::RowVectorXd>(out.data() + i * x.cols(), x.cols());
  };
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    take(s.push(x.row(t).data(), out.data()));
    // Frame t - m must be out by now (the leading edge only once the first window is full).
    const long m = cfg.window / 2;
    if (t >= cfg.window - 1) {
      EXPECT_EQ(done, t - m + 1);
    }
  }
  take(s.finish(out.data()));
  EXPECT_EQ(done, x.rows());
  return y;
}
}  // namespace

class SavgolGolden : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(SavgolGolden, MatchesScipyInterpMode) {
  const auto [w, p] = GetParam();
  const FrameMatrix x = load("input.npy");
  const FrameMatrix want = load("out_w" + std::to_string(w) + "_p" + std::to_string(p) + ".npy");
  const FrameMatrix got = savgol_filter(x, {w, p});
  ASSERT_EQ(got.rows(), want.rows());
  EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-10);
}

TEST_P(SavgolGolden, StreamingEqualsOfflineBitwise) {
  const auto [w, p] = GetParam();
  const FrameMatrix x = load("input.npy");
  const FrameMatrix off = savgol_filter(x, {w, p});
  const FrameMatrix on = stream(x, {w, p});
  for (Eigen::Index i = 0; i < x.size(); ++i) EXPECT_EQ(on.data()[i], off.data()[i]) << i;
}

INSTANTIATE_TEST_SUITE_P(Cases, SavgolGolden,
                         ::testing::Values(std::pair{13, 3}, std::pair{5, 2}, std::pair{7, 0}, std::pair{9, 4},
                                           std::pair{31, 5}, std::pair{3, 1}));

TEST(Savgol, InputExactlyOneWindowLong) {
  const FrameMatrix x = load("input13.npy");
  const FrameMatrix want = load("out13_w13_p3.npy");
  EXPECT_LT((savgol_filter(x, {}) - want).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((stream(x, {}) - want).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Savgol, PreservesPolynomialsUpToOrder) {
  FrameMatrix x(30, 1);
  for (int t = 0; t < 30; ++t) x(t, 0) = 2 - 0.5 * t + 0.03 * t * t - 0.001 * t * t * t;
  const FrameMatrix y = savgol_filter(x, {13, 3});
  EXPECT_LT((y - x).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Savgol, ShortInputShrinksWindow) {
  const FrameMatrix x = load("input.npy");
  // 1 and 2 frames pass through (window 1).
  for (int n : {1, 2}) {
    const FrameMatrix xs = x.topRows(n);
    EXPECT_EQ(savgol_filter(xs, {}), xs);
    EXPECT_EQ(stream(xs, {}), xs);
  }
  // 6 frames, window 13 order 3 -> window 5 order 3: equals filtering with {5, 3} directly.
  const FrameMatrix x6 = x.topRows(6);
  EXPECT_EQ(savgol_filter(x6, {}), savgol_filter(x6, {5, 3}));
  EXPECT_EQ(stream(x6, {}), savgol_filter(x6, {5, 3}));
  // 4 frames -> window 3, order 2: a parabola through 3 points is exact -> pass through.
  const FrameMatrix x4 = x.topRows(4);
  EXPECT_LT((savgol_filter(x4, {}) - x4).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Savgol, StreamCanBeReused) {
  const FrameMatrix x = load("input.npy");
  SavgolStream s(3, {});
  std::vector<double> out(13 * 3);
  for (int t = 0; t < 20; ++t) s.push(x.row(t).data(), out.data());
  s.finish(out.data());
  EXPECT_EQ(s.frames_pushed(), 0);
  EXPECT_EQ(stream(x, {}), savgol_filter(x, {}));
}

TEST(Savgol, ValidateRejectsBadConfig) {
  EXPECT_THROW((SavgolConfig{12, 3}.Validate()), Error);
  EXPECT_THROW((SavgolConfig{5, 5}.Validate()), Error);
  EXPECT_THROW((SavgolConfig{-1, 0}.Validate()), Error);
  EXPECT_THROW((SavgolStream(0, {})), Error);
  try {
    SavgolConfig{13, 13}.Validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("order"), std::string::npos);
  }
}
