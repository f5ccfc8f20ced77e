// The corpus spoken by TTS voices: the engines' timings are consistent with their audio, the
// script follows them, takes are deterministic, and the gestures follow the voices' speech.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <thread>

#include "data/synth.hpp"
#include "data/synth_tts.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"

#include <unistd.h>
#include <filesystem>
#include "support/temp_dir.hpp"

using namespace transgesture;

namespace {

bool engine_missing(TtsEngine e) { return !tts_available(e); }

std::vector<TtsWordSpec> sentence(uint64_t seed) {
  SynthRng rng(seed);
  bool q = false;
  return make_sentence(rng, q);
}

double rms(const std::vector<float>& x, int fs, double a, double b) {
  double s = 0;
  size_t n = 0;
  for (size_t i = size_t(std::max(0.0, a * fs)); i < std::min(x.size(), size_t(b * fs)); ++i, ++n) s += x[i] * x[i];
  return n ? std::sqrt(s / double(n)) : 0.0;
}

// The timings of one spoken sentence are ordered, inside the audio, and cover its sound.
void check_spoken(const TtsSpoken& s, const std::vector<TtsWordSpec>& spec) {
  const double dur = double(s.samples.size()) / s.sample_rate;
  ASSERT_FALSE(s.phrases.empty());
  EXPECT_EQ(s.words.size(), spec.size());
  int stressed = 0;
  for (size_t k = 0; k < s.syllables.size(); ++k) {
    const TtsSyllable& y = s.syllables[k];
    EXPECT_LE(y.start, y.vowel_start + 1e-9);
    EXPECT_LT(y.vowel_start, y.end);
    EXPECT_LE(y.end, dur + 1e-3);
    if (k > 0) {
      EXPECT_GE(y.start, s.syllables[k - 1].start);
    }
    if (y.accented) {
      EXPECT_TRUE(y.stressed);
    }
    stressed += y.stressed;
  }
  EXPECT_GT(stressed, 0);
  EXPECT_LT(stressed, int(s.syllables.size()));  // function words and unstressed syllables exist
  // Sound inside the phrases, (near) silence before the first one.
  const double inside = rms(s.samples, s.sample_rate, s.phrases.front().first, s.phrases.back().second);
  const double before = rms(s.samples, s.sample_rate, 0, std::max(0.0, s.phrases.front().first - 0.02));
  EXPECT_GT(inside, 0.02);
  EXPECT_LT(before, 0.2 * inside);
}

}  // namespace

TEST(TtsVoices, TableInterleavesEnginesAndRejectsUnknownNames) {
  EXPECT_THROW(tts_voices({"festival"}), Error);
  EXPECT_THROW(tts_voices({}), Error);
  if (engine_missing(TtsEngine::flite) || engine_missing(TtsEngine::espeak))
    GTEST_SKIP() << "this build lacks flite or espeak-ng (scripts/setup installs both)";
  const auto v = tts_voices({"flite", "espeak"});
  ASSERT_EQ(v.size(), 7u);
  for (size_t i = 0; i + 1 < 6; ++i) EXPECT_NE(v[i].engine, v[i + 1].engine) << i;
}

TEST(TtsVoices, SentencesComeFromTheLexicon) {
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const auto w = sentence(seed);
    EXPECT_GE(w.size(), 3u);
    EXPECT_LE(w.size(), 18u);
    for (const auto& x : w) {
      EXPECT_GE(x.syllables, 1);
      EXPECT_LT(x.stress, x.syllables);
    }
  }
  EXPECT_EQ(tts_text({{"well", 1, 0, true}, {"yes", 1, 0, false}}, true), "well, yes?");
}

TEST(TtsVoices, FliteTimingsMatchItsAudio) {
  if (engine_missing(TtsEngine::flite)) GTEST_SKIP() << "this build has no flite (scripts/setup installs flite1-dev)";
  for (const char* name : {"rms", "slt", "awb"}) {
    const auto spec = sentence(7);
    const TtsSpoken s = tts_speak({TtsEngine::flite, name, false, 120}, spec, {});
    SCOPED_TRACE(name);
    check_spoken(s, spec);
    // A slower rate gives a longer sentence.
    const TtsSpoken slow = tts_speak({TtsEngine::flite, name, false, 120}, spec, {0.7, 1.0, 1.0});
    EXPECT_GT(slow.words.back().end, 1.2 * s.words.back().end);
  }
}

TEST(TtsVoices, EspeakTimingsMatchItsAudioAndLexicon) {
  if (engine_missing(TtsEngine::espeak)) GTEST_SKIP() << "this build has no espeak-ng (scripts/setup installs it)";
  int words = 0, same_syllables = 0;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    const auto spec = sentence(seed);
    const TtsSpoken s = tts_speak({TtsEngine::espeak, "en-us+m3", false, 110}, spec, {});
    check_spoken(s, spec);
    // espeak-ng's vowels per word agree with the lexicon's syllable counts for most words.
    size_t k = 0;
    for (size_t w = 0; w < s.words.size(); ++w) {
      int n = 0;
      while (k < s.syllables.size() && s.syllables[k].start < s.words[w].end - 1e-6) ++k, ++n;
      ++words;
      same_syllables += n == spec[w].syllables;
    }
  }
  EXPECT_GT(same_syllables, 0.8 * words) << same_syllables << " of " << words;
}

TEST(TtsVoices, BothEnginesFromManyThreadsAreSafe) {
  if (engine_missing(TtsEngine::flite) || engine_missing(TtsEngine::espeak)) GTEST_SKIP() << "needs flite and espeak-ng";
  const auto spec = sentence(3);
  const TtsVoice e{TtsEngine::espeak, "en+f4", true, 200}, f{TtsEngine::flite, "slt", true, 175};
  const TtsSpoken ref_e = tts_speak(e, spec, {}), ref_f = tts_speak(f, spec, {});
  std::vector<TtsSpoken> out(6);
  std::vector<std::thread> th;
  for (int i = 0; i < 6; ++i) th.emplace_back([&, i] { out[size_t(i)] = tts_speak(i % 2 ? e : f, spec, {}); });
  for (auto& t : th) t.join();
  for (int i = 0; i < 6; ++i) {
    const TtsSpoken& ref = i % 2 ? ref_e : ref_f;
    if (i % 2 == 0) {  // flite: the same bytes
      EXPECT_EQ(out[size_t(i)].samples, ref.samples);
    }
    // espeak-ng keeps some state between texts: the same words, lengths within 1 %.
    EXPECT_EQ(out[size_t(i)].words.size(), ref.words.size());
    EXPECT_NEAR(double(out[size_t(i)].samples.size()), double(ref.samples.size()), 0.01 * double(ref.samples.size()));
  }
}

TEST(SynthVoices, TakeIsDeterministicAndFollowsTheEngineTimings) {
  if (engine_missing(TtsEngine::flite) || engine_missing(TtsEngine::espeak)) GTEST_SKIP() << "needs flite and espeak-ng";
  SynthConfig c;
  c.take_minutes = 0.4;
  c.voices = {"flite", "espeak"};
  for (int i = 0; i < 2; ++i) {  // speaker 0: flite, speaker 1: espeak-ng
    const SynthTake a = synth_take(c, i, synth_take_seed(c.seed, "trn", i));
    const SynthTake b = synth_take(c, i, synth_take_seed(c.seed, "trn", i));
    if (i == 0) {  // flite: byte-reproducible
      EXPECT_EQ(a.audio.samples, b.audio.samples);
    }
    EXPECT_EQ(a.script.words.size(), b.script.words.size());
    EXPECT_EQ(a.voice, i == 0 ? "flite:rms" : "espeak:en-us+m3");
    ASSERT_EQ(a.audio.samples.size(), size_t(std::llround(a.script.duration * c.sample_rate)));
    ASSERT_FALSE(a.script.words.empty());
    // Words inside the take, in order; listening stretches silent.
    for (size_t w = 1; w < a.script.words.size(); ++w) EXPECT_GE(a.script.words[w].start, a.script.words[w - 1].end - 1e-6);
    EXPECT_LE(a.script.words.back().end, a.script.duration);
    const int fs = a.audio.sample_rate;
    double speech = 0, pause = 0;
    for (const SynthUtterance& u : a.script.utterances) speech += rms(a.audio.samples, fs, u.start, u.end) / a.script.utterances.size();
    for (const auto& [s, e] : a.script.listening) pause = std::max(pause, rms(a.audio.samples, fs, s + 0.1, e - 0.1));
    EXPECT_GT(speech, 10 * std::max(pause, 1e-4)) << speech << " vs " << pause;
  }
}

TEST(SynthVoices, WristSpeedFollowsTheVoicesRecentEnergy) {
  if (engine_missing(TtsEngine::flite) || engine_missing(TtsEngine::espeak)) GTEST_SKIP() << "needs flite and espeak-ng";
  SynthConfig c;
  c.take_minutes = 0.5;
  c.voices = {"flite", "espeak"};
  std::vector<double> energy, speed;
  for (int i = 0; i < 2; ++i) {
    const SynthTake t = synth_take(c, i, synth_take_seed(c.seed, "trn", i));
    const FrameMatrix p = joint_positions(t.motion);
    const int lw = t.motion.skeleton.Require("b_l_wrist"), rw = t.motion.skeleton.Require("b_r_wrist");
    const size_t hop = size_t(t.audio.sample_rate / 30);
    std::vector<double> frame_rms(size_t(p.rows()));
    for (size_t f = 0; f < frame_rms.size(); ++f) frame_rms[f] = rms(t.audio.samples, t.audio.sample_rate, f / 30.0, (f + 1) / 30.0);
    (void)hop;
    for (Eigen::Index f = 10; f < p.rows(); ++f) {
      double e = 0;
      for (Eigen::Index k = f - 8; k <= f - 4; ++k) e += frame_rms[size_t(k)] / 5;
      energy.push_back(e);
      double v = 0;
      for (int j : {lw, rw}) v += (p.row(f).segment<3>(3 * j) - p.row(f - 1).segment<3>(3 * j)).norm();
      speed.push_back(v);
    }
  }
  const double n = double(energy.size());
  const double me = std::accumulate(energy.begin(), energy.end(), 0.0) / n, ms = std::accumulate(speed.begin(), speed.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < energy.size(); ++i) {
    sxy += (energy[i] - me) * (speed[i] - ms);
    sxx += (energy[i] - me) * (energy[i] - me);
    syy += (speed[i] - ms) * (speed[i] - ms);
  }
  const double r = sxy / std::sqrt(sxx * syy);
  RecordProperty("correlation_lagged", std::to_string(r));
  EXPECT_GT(r, 0.25) << r;
}

// synth --emphasis-db: the stressed vowels get louder against the unstressed ones by about
// the dB asked (each sentence is scaled to its peak afterwards); the script stays the same.
TEST(SynthVoices, EmphasisRaisesTheStressedVowels) {
  if (engine_missing(TtsEngine::flite)) GTEST_SKIP() << "this build has no flite (scripts/setup installs flite1-dev)";
  SynthConfig c;
  c.take_minutes = 0.4;
  c.voices = {"flite"};
  auto stress_ratio = [](const SynthTake& t) {
    double st = 0, un = 0;
    int ns = 0, nu = 0;
    for (const SynthSyllable& y : t.script.syllables) {
      const double r = rms(t.audio.samples, t.audio.sample_rate, y.vowel_onset + 0.015, y.end - 0.015);
      (y.stressed ? st : un) += r, ++(y.stressed ? ns : nu);
    }
    return (st / std::max(ns, 1)) / (un / std::max(nu, 1));
  };
  const SynthTake plain = synth_take(c, 0, synth_take_seed(c.seed, "trn", 0));
  c.emphasis_db = 6;
  const SynthTake loud = synth_take(c, 0, synth_take_seed(c.seed, "trn", 0));
  ASSERT_EQ(plain.script.syllables.size(), loud.script.syllables.size());
  for (size_t k = 0; k < plain.script.syllables.size(); ++k)
    EXPECT_EQ(plain.script.syllables[k].vowel_onset, loud.script.syllables[k].vowel_onset) << "syllable " << k;
  EXPECT_NE(plain.audio.samples, loud.audio.samples);
  const double gain = stress_ratio(loud) / stress_ratio(plain);
  RecordProperty("stressed_gain", std::to_string(gain));
  EXPECT_GT(gain, 1.5) << "6 dB is a factor of 2";
  EXPECT_LT(gain, 2.2);
  for (double bad : {-1.0, 13.0, std::nan(""), 6.0}) {
    c.emphasis_db = bad;
    if (bad == 6.0) c.voices.clear();  // the pulse-train speech has no TTS vowels to raise
    try {
      c.Validate();
      ADD_FAILURE() << "emphasis_db " << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("emphasis_db"), std::string::npos) << e.what();
    }
  }
}

TEST(SynthVoices, CorpusBytesDoNotDependOnThreads) {
  if (engine_missing(TtsEngine::flite) || engine_missing(TtsEngine::espeak)) GTEST_SKIP() << "needs flite and espeak-ng";
  namespace fs = std::filesystem;
  const fs::path d = transgesture::test::scratch_root("tg_test_voices");
  fs::remove_all(d);
  SynthConfig c;
  c.trn_takes = 3;
  c.val_takes = 0;
  c.tst_takes = 0;
  c.take_minutes = 0.1;
  c.voices = {"flite"};  // espeak-ng is not byte-reproducible (docs/synth.md)
  c.threads = 1;
  write_synth_corpus(d / "a", c);
  c.threads = 3;
  write_synth_corpus(d / "b", c);
  for (const char* f : {"trn/wav/trn_2022_v1_000.wav", "trn/wav/trn_2022_v1_001.wav", "trn/bvh/trn_2022_v1_002.bvh",
                        "trn/tsv/trn_2022_v1_001.tsv", "trn_metadata.csv"})
    EXPECT_EQ(read_file(d / "a" / f), read_file(d / "b" / f)) << f;
  EXPECT_NE(read_file(d / "a/trn_metadata.csv").find("flite:slt"), std::string::npos);
  fs::remove_all(d);
}
