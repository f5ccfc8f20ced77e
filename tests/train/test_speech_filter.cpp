// `train --min-speech`: chunks are kept by their fraction of speech frames.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>

#include "data/dataset.hpp"
#include "data/synth.hpp"
#include "train/train.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/npy.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

// Chunk k of `chunk` frames has exactly fractions[k] of its frames as speech.
std::vector<uint8_t> known_fractions(const std::vector<double>& fractions, int chunk) {
  std::vector<uint8_t> s;
  for (double f : fractions)
    for (int i = 0; i < chunk; ++i) s.push_back(i < static_cast<int>(f * chunk + 0.5));
  return s;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(SpeechFilter, KeepsChunksWithEnoughSpeech) {
  const std::vector<double> fr = {0.0, 0.1, 0.45, 0.5, 0.55, 1.0, 0.2};
  const std::vector<uint8_t> s = known_fractions(fr, 20);
  EXPECT_EQ(speech_chunk_starts(s, 140, 20, 20, 0.5), (std::vector<int64_t>{60, 80, 100}));
  EXPECT_EQ(speech_chunk_starts(s, 140, 20, 20, 1.0), (std::vector<int64_t>{100}));
  EXPECT_EQ(speech_chunk_starts(s, 140, 20, 20, 0.0).size(), 7u) << "0 keeps every chunk";
  const std::vector<int64_t> half = speech_chunk_starts(s, 140, 20, 10, 0.9);
  EXPECT_EQ(half, (std::vector<int64_t>{100})) << "only chunk 5 has >= 90 %";
  const std::vector<int64_t> low = speech_chunk_starts(s, 140, 20, 10, 0.45);
  EXPECT_EQ(low, (std::vector<int64_t>{30, 40, 50, 60, 70, 80, 90, 100, 110}));
}

TEST(SpeechFilter, MakeChunksFiltersTrnFromTheCache) {
  const fs::path d = transgesture::test::scratch_root("tg_filter");
  fs::remove_all(d);
  SynthConfig sc;
  sc.trn_takes = 2, sc.val_takes = 1, sc.tst_takes = 0, sc.take_minutes = 0.1, sc.seed = 3;
  write_synth_corpus(d / "corpus", sc);
  PrepareConfig p;
  p.data = d / "corpus";
  p.out = d / "cache";
  p.progress = false;
  prepare_dataset(p);
  DatasetCache cache = read_cache(d / "cache");
  // Replace each take's speech with a known pattern: 180 frames = 9 chunks of 20.
  const std::vector<double> fr = {0.0, 0.3, 0.6, 0.9, 1.0, 0.5, 0.4, 0.7, 0.1};
  for (const CacheTake* t : cache.split("trn")) {
    ASSERT_EQ(t->frames, 180);
    std::vector<float> v;
    for (uint8_t x : known_fractions(fr, 20)) v.push_back(x);
    write_npy(cache.speech_path(*t), v.data(), v.size(), 0);
  }
  std::vector<std::string> notes;
  const ChunkSet all = make_chunks(cache, "trn", 20, 20, notes);
  const ChunkSet kept = make_chunks(cache, "trn", 20, 20, notes, 0.5);
  EXPECT_EQ(all.size(), 18u);
  EXPECT_EQ(kept.size(), 10u) << "0.6 0.9 1.0 0.5 0.7 of each take";
  EXPECT_EQ(kept.starts, (std::vector<int64_t>{40, 60, 80, 100, 140, 220, 240, 260, 280, 320}));
  ASSERT_FALSE(notes.empty());
  EXPECT_NE(notes.back().find("10 of 18 chunks"), std::string::npos) << notes.back();
  // Gathered chunks hold the frames of the kept starts.
  std::vector<float> bx(size_t(20) * all.input_dim), by(size_t(20) * all.output_dim);
  const uint32_t idx = 4;
  kept.gather(&idx, 1, bx.data(), by.data());
  EXPECT_EQ(bx[0], all.x[size_t(140) * all.input_dim]);
  // val is not filtered; an unreachable threshold is an error that says what to do.
  const TrainData td = load_train_data(cache, 20, 20, 0.95);
  EXPECT_EQ(td.trn.size(), 2u);
  EXPECT_EQ(td.val.size(), 9u);
  for (const CacheTake* t : cache.split("trn")) {
    std::vector<float> zero(180, 0.f);
    write_npy(cache.speech_path(*t), zero.data(), zero.size(), 0);
  }
  EXPECT_NE(error_of([&] { load_train_data(cache, 20, 20, 0.5); }).find("--min-speech"), std::string::npos);
  // A cache without speech activity asks to re-run prepare.
  for (CacheTake& t : cache.takes) t.speech_source.clear();
  EXPECT_NE(error_of([&] { make_chunks(cache, "trn", 20, 20, notes, 0.5); }).find("re-run prepare"), std::string::npos);
  EXPECT_EQ(make_chunks(cache, "trn", 20, 20, notes, 0.0).size(), 18u) << "without the filter old caches still train";
  fs::remove_all(d);
}

TEST(SpeechFilter, ConfigValidatesAndRoundTrips) {
  TrainConfig c;
  c.data = "d", c.out = "o";
  c.min_speech = 0.4;
  c.Validate();
  EXPECT_DOUBLE_EQ(train_config_from_json(to_json(c)).min_speech, 0.4);
  EXPECT_DOUBLE_EQ(train_config_from_json(nlohmann::json::object()).min_speech, 0.0) << "old checkpoints: no filter";
  c.min_speech = 1.5;
  EXPECT_NE(error_of([&] { c.Validate(); }).find("TrainConfig.min_speech"), std::string::npos);
  TrainConfig a = c, b = c;
  a.min_speech = 0.2, b.min_speech = 0.3;
  EXPECT_NE(error_of([&] { check_resume_config(a, b, "ckpt"); }).find("min_speech"), std::string::npos);
}
