// Arm symmetry and activity measures on constructed motion: mirrored arms correlate ~1,
// independent arms ~0, and the activity split follows the given speech frames.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "eval/metrics.hpp"
#include "eval/symmetry.hpp"
#include "motion/genea.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;

namespace {

// GENEA rest motion whose arms follow left(t) and right(t): degrees added to each arm's
// flexion and elbow (mirrored channels, as in synth_gesture).
template <typename L, typename R>
Motion arms(int frames, L left, R right) {
  Motion m = genea2022_rest_motion();
  const Skeleton& sk = m.skeleton;
  const int nc = sk.NumChannels();
  const std::vector<double> rest(m.values.begin(), m.values.begin() + nc);
  m.frame_time = 1.0 / 30;
  m.num_frames = frames;
  m.values.resize(static_cast<size_t>(frames) * nc);
  auto add = [&](double* frame, const char* joint, Channel c, double v) {
    const Joint& j = sk.joints[sk.Require(joint)];
    for (size_t i = 0; i < j.channels.size(); ++i)
      if (j.channels[i] == c) frame[j.first_channel + i] += v;
  };
  for (int f = 0; f < frames; ++f) {
    double* fr = m.Frame(f);
    std::copy(rest.begin(), rest.end(), fr);
    const double l = left(f), r = right(f);
    add(fr, "b_l_arm", Channel::Zrotation, -(90 - 5 - 0.3 * l));
    add(fr, "b_l_arm", Channel::Yrotation, -(5 + l));
    add(fr, "b_l_forearm", Channel::Yrotation, -(15 + l));
    add(fr, "b_r_arm", Channel::Zrotation, 90 - 5 - 0.3 * r);
    add(fr, "b_r_arm", Channel::Yrotation, 5 + r);
    add(fr, "b_r_forearm", Channel::Yrotation, 15 + r);
  }
  return m;
}

// A random smooth signal (sum of random sinusoids), in degrees.
std::function<double(int)> random_wave(unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::array<double, 3>> w;
  for (int i = 0; i < 6; ++i) w.push_back({0.2 + 1.5 * u(g), 2 * std::numbers::pi * u(g), 5 + 15 * u(g)});
  return [w](int f) {
    double v = 30;
    for (const auto& [fr, ph, a] : w) v += a * std::sin(2 * std::numbers::pi * fr * f / 30.0 + ph);
    return v;
  };
}

}  // namespace

TEST(Symmetry, PearsonOfKnownSeries) {
  EXPECT_NEAR(pearson({1, 2, 3, 4}, {2, 4, 6, 8}), 1.0, 1e-12);
  EXPECT_NEAR(pearson({1, 2, 3, 4}, {8, 6, 4, 2}), -1.0, 1e-12);
  EXPECT_TRUE(std::isnan(pearson({1, 1, 1}, {1, 2, 3})));
  EXPECT_TRUE(std::isnan(pearson({1}, {1})));
  EXPECT_THROW(pearson({1, 2}, {1}), Error);
}

TEST(Symmetry, MirroredArmsCorrelateIndependentArmsDoNot) {
  const auto a = random_wave(1), b = random_wave(2);
  const ArmMeasures mirrored = arm_measures(arms(3000, a, a), {}, 10);
  EXPECT_NEAR(mirrored.speed_corr, 1.0, 1e-4);  // the skeleton is not exactly symmetric
  EXPECT_NEAR(mirrored.height_corr, 1.0, 1e-4);
  const ArmMeasures independent = arm_measures(arms(3000, a, b), {}, 10);
  EXPECT_LT(std::abs(independent.speed_corr), 0.2);
  EXPECT_LT(std::abs(independent.height_corr), 0.2);
  // One arm still: no correlation is defined for a constant series.
  const ArmMeasures one = arm_measures(arms(300, a, [](int) { return 0.0; }), {}, 10);
  EXPECT_TRUE(std::isnan(one.speed_corr));
}

TEST(Symmetry, ActivitySplitsBySpeech) {
  // The left arm swings in the first half (speech), both rest in the second (silence).
  const auto wave = [](int f) { return f < 300 ? 40 * std::sin(2 * std::numbers::pi * f / 30.0) : 0.0; };
  const Motion m = arms(600, wave, [](int) { return 0.0; });
  std::vector<uint8_t> speech(600, 0);
  std::fill(speech.begin(), speech.begin() + 300, 1);
  const ArmMeasures r = arm_measures(m, speech, 10);
  EXPECT_GT(r.active_speech, 0.8);
  EXPECT_LT(r.active_silence, 0.01);
  EXPECT_NEAR(r.active, (r.active_speech + r.active_silence) / 2, 1e-12);
  EXPECT_TRUE(std::isnan(arm_measures(m, {}, 10).active_speech));
  EXPECT_THROW(arm_measures(m, std::vector<uint8_t>(10, 1), 10), Error);
  const ArmMeasures strict = arm_measures(m, speech, 1e6);
  EXPECT_EQ(strict.active_speech, 0.0) << "nothing moves faster than the threshold";
}

TEST(Symmetry, EvaluateReportsItPerClipAndOverall) {
  const auto a = random_wave(3), b = random_wave(4);
  EvalConfig c;
  c.speech = [](const std::string& name, int frames) {
    return name == "x" ? std::vector<uint8_t>(frames, 1) : std::vector<uint8_t>();
  };
  const EvalReport r = evaluate_motions({"x", "y"}, {arms(300, a, a), arms(600, a, b)}, {arms(300, a, b), arms(600, b, b)}, c);
  EXPECT_NEAR(r.clips[0].symmetry.pred.speed_corr, 1.0, 1e-4);
  EXPECT_NEAR(r.clips[1].symmetry.gt.height_corr, 1.0, 1e-4);
  EXPECT_EQ(r.clips[0].symmetry.speech_frames, 300);
  EXPECT_EQ(r.clips[1].symmetry.speech_frames + r.clips[1].symmetry.silence_frames, 0);
  const SymmetryMetrics& o = r.overall.symmetry;
  EXPECT_NEAR(o.pred.speed_corr, (300 * r.clips[0].symmetry.pred.speed_corr + 600 * r.clips[1].symmetry.pred.speed_corr) / 900, 1e-9);
  EXPECT_EQ(o.speech_frames, 300);
  EXPECT_NEAR(o.pred.active_speech, r.clips[0].symmetry.pred.active_speech, 1e-12);
  EXPECT_TRUE(std::isnan(o.pred.active_silence));
  const auto j = r.to_json();
  EXPECT_TRUE(j["overall"]["symmetry"]["pred"]["active_silence"].is_null());
  EXPECT_NE(r.table().find("L-R speed corr"), std::string::npos);
}
