// The spectral-flux onset detector on synthetic audio with known onsets: noise bursts in
// silence and tone onsets under a steady tone are found within one frame; silence and a steady
// tone have none.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "audio/onsets.hpp"
#include "transgesture/error.hpp"

namespace tg = transgesture;

namespace {

tg::Audio bursts(const std::vector<double>& times, bool tone_bed) {
  tg::Audio a;
  a.sample_rate = 16000;
  a.samples.assign(16000 * 6, 0.0f);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> nd(0, 0.3);
  for (size_t i = 0; i < a.samples.size(); ++i)
    if (tone_bed) a.samples[i] = static_cast<float>(0.05 * std::sin(2 * M_PI * 220 * i / 16000.0));
  for (double t : times)
    for (int k = 0; k < 1600; ++k) {  // 100 ms decaying burst
      const size_t i = static_cast<size_t>(t * 16000) + k;
      a.samples[i] += static_cast<float>(nd(rng) * std::exp(-k / 400.0));
    }
  return a;
}

}  // namespace

TEST(Onsets, FindsKnownBurstsWithinOneFrame) {
  const std::vector<double> times = {0.5, 1.2, 2.0, 3.1, 4.4, 5.3};
  for (bool bed : {false, true}) {
    std::vector<int64_t> on = tg::detect_onsets(bursts(times, bed), tg::MfccConfig{});
    if (bed && !on.empty() && on[0] <= 1) on.erase(on.begin());  // the tone bed's own start
    ASSERT_EQ(on.size(), times.size()) << "tone bed " << bed;
    for (size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(on[i] / 30.0, times[i], 1.0 / 30 + 1e-9) << i;
  }
}

TEST(Onsets, NoneInSilenceOrSteadyTone) {
  EXPECT_TRUE(tg::detect_onsets(bursts({}, false), tg::MfccConfig{}).empty());
  // A steady tone: flux only at its start (frame 0-1), nothing afterwards.
  const std::vector<int64_t> on = tg::detect_onsets(bursts({}, true), tg::MfccConfig{});
  for (int64_t f : on) EXPECT_LE(f, 1);
  EXPECT_THROW(tg::pick_onsets({0, 1, 0}, tg::OnsetConfig{-1}), tg::Error);
  EXPECT_EQ(tg::pick_onsets({0, 0, 5, 0, 0, 0, 0}, {}), (std::vector<int64_t>{2}));
  EXPECT_TRUE(tg::pick_onsets({0, 0, 1, 0, 0, 0, 0}, {}).empty());  // below min_strength (dB)
}
