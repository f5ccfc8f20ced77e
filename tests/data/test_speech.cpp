// Speech activity of the corpus: the VAD on synthetic speech whose script knows the pauses,
// the synth's word-timing tsv against its script, and what `prepare` stores in the cache.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "audio/vad.hpp"
#include "audio/words.hpp"
#include "data/dataset.hpp"
#include "data/synth.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/npy.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

fs::path fresh_dir(const std::string& name) { return test::fresh_dir("tg_speech", name); }

SynthConfig take_config(double minutes) {
  SynthConfig c;
  c.take_minutes = minutes;
  c.seed = 99;
  return c;
}

// 1 inside an utterance (onset of its first syllable to end of its last), else 0.
std::vector<uint8_t> script_speech(const SynthScript& s, size_t frames) {
  std::vector<uint8_t> out(frames, 0);
  for (const SynthUtterance& u : s.utterances)
    for (size_t f = size_t(std::ceil(u.start * 30)); f < frames && f < size_t(std::ceil(u.end * 30)); ++f) out[f] = 1;
  return out;
}

}  // namespace

TEST(SpeechVad, AgreesWithTheSynthScriptsPauses) {
  for (int i = 0; i < 3; ++i) {
    const SynthTake t = synth_take(take_config(0.75), i, 1000 + i);
    const std::vector<uint8_t> vad = detect_speech(t.audio, MfccConfig{});
    const std::vector<uint8_t> truth = script_speech(t.script, vad.size());
    // Frames well inside utterances are speech; frames well inside pauses (0.35 s past the
    // end, beyond the hangover, to 0.1 s before the next) are not.
    int in_speech = 0, speech_hit = 0, in_pause = 0, pause_hit = 0, agree = 0;
    for (size_t f = 0; f < vad.size(); ++f) {
      agree += vad[f] == truth[f];
      const double t0 = f / 30.0;
      bool deep_speech = false, deep_pause = t0 < t.script.utterances.front().start - 0.1;
      const auto& us = t.script.utterances;
      for (size_t u = 0; u < us.size(); ++u) {
        const double next = u + 1 < us.size() ? us[u + 1].start : t.script.duration;
        deep_speech |= t0 > us[u].start + 0.1 && t0 < us[u].end - 0.1;
        deep_pause |= t0 > us[u].end + 0.35 && t0 < next - 0.1;
      }
      if (deep_speech) ++in_speech, speech_hit += vad[f];
      if (deep_pause) ++in_pause, pause_hit += !vad[f];
    }
    ASSERT_GT(in_speech, 300);
    ASSERT_GT(in_pause, 100);
    EXPECT_GT(double(speech_hit) / in_speech, 0.97) << "take " << i;
    EXPECT_GT(double(pause_hit) / in_pause, 0.97) << "take " << i;
    EXPECT_GT(double(agree) / vad.size(), 0.9) << "take " << i;
  }
}

TEST(SpeechWords, SynthWordsGroupItsSyllables) {
  const SynthTake t = synth_take(take_config(0.5), 1, 77);
  const auto& syl = t.script.syllables;
  const auto& w = t.script.words;
  ASSERT_GT(w.size(), 20u);
  ASSERT_LT(w.size(), syl.size());
  // Every syllable is in exactly one word; words start at stressed syllables or utterance
  // starts and end at a syllable's end.
  size_t k = 0;
  for (const SynthWord& x : w) {
    ASSERT_LT(k, syl.size());
    EXPECT_DOUBLE_EQ(x.start, syl[k].onset);
    int n = 0;
    while (k < syl.size() && syl[k].end <= x.end + 1e-12) ++k, ++n;
    EXPECT_GE(n, 1);
    EXPECT_LE(n, 3);
    EXPECT_DOUBLE_EQ(x.end, syl[k - 1].end);
    EXPECT_FALSE(x.text.empty());
  }
  EXPECT_EQ(k, syl.size());
  for (size_t i = 0; i + 1 < syl.size(); ++i)
    if (syl[i + 1].stressed) {
      bool starts = false;
      for (const SynthWord& x : w) starts |= x.start == syl[i + 1].onset;
      EXPECT_TRUE(starts) << "a stressed syllable starts a word";
    }
}

TEST(SpeechWords, CorpusTsvMatchesTheScript) {
  const fs::path d = fresh_dir("tsv");
  SynthConfig c = take_config(0.2);
  c.trn_takes = 1, c.val_takes = 0, c.tst_takes = 1;
  write_synth_corpus(d, c);
  for (const char* split : {"trn", "tst"}) {
    const std::string name = synth_take_name(split, 0);
    const std::vector<WordTiming> words = read_word_tsv(d / split / "tsv" / (name + ".tsv"));
    const SynthTake t = synth_take(c, 0, synth_take_seed(c.seed, split, 0));
    ASSERT_EQ(words.size(), t.script.words.size()) << split;
    for (size_t i = 0; i < words.size(); ++i) {
      EXPECT_NEAR(words[i].start, t.script.words[i].start, 5e-4);
      EXPECT_NEAR(words[i].end, t.script.words[i].end, 5e-4);
      EXPECT_EQ(words[i].word, t.script.words[i].text);
    }
  }
  fs::remove_all(d.parent_path());
}

TEST(SpeechWords, ListeningStretchesAreLongSilentPauses) {
  SynthConfig c = take_config(3);
  c.listening = 0.5;
  const SynthTake t = synth_take(c, 0, 5);
  ASSERT_GE(t.script.listening.size(), 3u);
  for (const auto& [a, b] : t.script.listening) {
    EXPECT_GE(b - a, std::min(4.0, t.script.duration - a) - 1e-9);
    for (const SynthSyllable& s : t.script.syllables) EXPECT_FALSE(s.onset < b && s.end > a) << "speech while listening";
  }
  c.listening = 0;
  EXPECT_TRUE(synth_take(c, 0, 5).script.listening.empty());
  c.listening = 1.5;
  EXPECT_THROW(c.Validate(), Error);
}

TEST(SpeechPrepare, CacheHoldsSpeechFromTsvElseVad) {
  const fs::path d = fresh_dir("prepare");
  SynthConfig c = take_config(0.1);
  c.trn_takes = 2, c.val_takes = 1, c.tst_takes = 0;
  write_synth_corpus(d / "corpus", c);
  // One take without a tsv (VAD), one with a malformed tsv (reported, VAD).
  fs::remove(d / "corpus/trn/tsv/trn_2022_v1_001.tsv");
  write_file_atomic(d / "corpus/val/tsv/val_2022_v1_000.tsv", "0.5\t1.0\tok\n1.2\toops\tbad\n");
  PrepareConfig p;
  p.data = d / "corpus";
  p.out = d / "cache";
  p.progress = false;
  const PrepareReport r = prepare_dataset(p);
  bool reported = false;
  for (const std::string& s : r.problems) reported |= s.find("val_2022_v1_000.tsv:2") != std::string::npos;
  EXPECT_TRUE(reported) << "malformed tsv line named by file:line";
  const DatasetCache cache = read_cache(d / "cache");
  ASSERT_EQ(cache.takes.size(), 3u);
  for (const CacheTake& t : cache.takes) {
    ASSERT_TRUE(t.has_speech());
    EXPECT_EQ(t.speech_source, t.name == "trn_2022_v1_000" ? "tsv" : "vad") << t.name;
    const std::vector<uint8_t> s = load_speech(cache, t);
    ASSERT_EQ(s.size(), size_t(t.frames));
    EXPECT_NEAR(t.speech_fraction, speech_fraction(s, 0, s.size()), 1e-12);
    EXPECT_GT(t.speech_fraction, 0.3);
    EXPECT_LT(t.speech_fraction, 0.95);
  }
  // The tsv take's activity is the words'.
  const CacheTake& first = cache.takes[0];
  const auto words = read_word_tsv(d / "corpus/trn/tsv/trn_2022_v1_000.tsv");
  EXPECT_EQ(load_speech(cache, first), speech_from_words(words, first.frames, 30));
  // An index from before speech activity: a clear error asking to re-run prepare.
  nlohmann::json j = nlohmann::json::parse(read_file(d / "cache/index.json"));
  for (auto& t : j["takes"]) t.erase("speech");
  write_file_atomic(d / "cache/index.json", j.dump());
  const DatasetCache old = read_cache(d / "cache");
  try {
    load_speech(old, old.takes[0]);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("re-run prepare"), std::string::npos) << e.what();
  }
  // ... and prepare recomputes it.
  const PrepareReport again = prepare_dataset(p);
  EXPECT_EQ(again.computed, 3);
  EXPECT_TRUE(read_cache(d / "cache").takes[0].has_speech());
  fs::remove_all(d.parent_path());
}
