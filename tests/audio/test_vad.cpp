// Voice-activity detection on constructed signals whose speech times are known, and the
// GENEA tsv word-timing reader.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "audio/vad.hpp"
#include "audio/words.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;

namespace {

// Harmonic "vowels" (f0 140 Hz, 12 harmonics falling 6 dB/octave) at `level` between the
// given times, over white noise 55 dB below a full-scale tone.
Audio bursts(const std::vector<std::pair<double, double>>& on, double seconds, double level = 0.3) {
  Audio a;
  a.sample_rate = 16000;
  a.samples.assign(static_cast<size_t>(seconds * 16000), 0.f);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.f, 0.0018f);
  for (size_t n = 0; n < a.samples.size(); ++n) {
    const double t = n / 16000.0;
    double v = 0;
    for (const auto& [b, e] : on)
      if (t >= b && t < e)
        for (int h = 1; h <= 12; ++h) v += level / h * std::sin(2 * std::numbers::pi * 140 * h * t);
    a.samples[n] = static_cast<float>(v) + noise(rng);
  }
  return a;
}

// Fraction of frames (30 fps) in [b, e) s with the given activity.
double fraction(const std::vector<uint8_t>& s, double b, double e, uint8_t value) {
  int n = 0, hit = 0;
  for (int f = static_cast<int>(std::ceil(b * 30)); f < std::min<int>(s.size(), static_cast<int>(e * 30)); ++f, ++n)
    hit += s[f] == value;
  return n ? double(hit) / n : 0;
}

}  // namespace

TEST(Vad, FindsBurstsAndPausesAtTheirTimes) {
  const std::vector<std::pair<double, double>> on = {{0.5, 2.0}, {3.5, 4.2}, {6.0, 8.5}};
  const std::vector<uint8_t> s = detect_speech(bursts(on, 10), MfccConfig{});
  EXPECT_EQ(s.size(), MfccConfig{}.NumFrames(160000));
  for (const auto& [b, e] : on) EXPECT_GE(fraction(s, b + 0.05, e, 1), 0.98) << b;
  // Pauses are silent except for the hangover after each burst (8 frames = 0.27 s).
  EXPECT_EQ(fraction(s, 0.0, 0.45, 0), 1.0);
  EXPECT_EQ(fraction(s, 2.0 + 0.3, 3.45, 0), 1.0);
  EXPECT_EQ(fraction(s, 4.2 + 0.3, 5.95, 0), 1.0);
  EXPECT_EQ(fraction(s, 8.5 + 0.3, 10, 0), 1.0);
  EXPECT_EQ(s[static_cast<size_t>(2.0 * 30) + 4], 1) << "hangover keeps speech just after a burst";
}

TEST(Vad, HangoverBridgesShortGapsAndOnsetRejectsClicks) {
  // Two bursts 150 ms apart are one stretch; a 20 ms click is not speech.
  const std::vector<uint8_t> s = detect_speech(bursts({{1.0, 2.0}, {2.15, 3.0}, {5.0, 5.02}}, 7), MfccConfig{});
  EXPECT_EQ(fraction(s, 1.05, 3.0, 1), 1.0);
  EXPECT_EQ(fraction(s, 4.5, 7.0, 0), 1.0) << "a click must not start speech";
  VadConfig no_hang;
  no_hang.hangover = 0;
  const std::vector<uint8_t> raw = detect_speech(bursts({{1.0, 2.0}, {2.15, 3.0}}, 4), MfccConfig{}, no_hang);
  EXPECT_EQ(raw[static_cast<size_t>(2.08 * 30)], 0) << "without hangover the gap shows";
}

TEST(Vad, NoiseAloneIsSilenceAndBadInputIsAnError) {
  const std::vector<uint8_t> s = detect_speech(bursts({}, 5), MfccConfig{});
  EXPECT_EQ(fraction(s, 0, 5, 0), 1.0);
  VadConfig bad;
  bad.hangover = -1;
  EXPECT_THROW(bad.Validate(), Error);
  EXPECT_THROW(detect_speech_log_mel(std::vector<float>(27, 0.f), 26), Error);
  std::vector<float> nan(26, NAN);
  EXPECT_THROW(detect_speech_log_mel(nan, 26), Error);
  EXPECT_DOUBLE_EQ(speech_fraction({1, 0, 1, 1}, 0, 4), 0.75);
  EXPECT_DOUBLE_EQ(speech_fraction({1, 0, 1, 1}, 1, 2), 0.0);
  EXPECT_DOUBLE_EQ(speech_fraction({1, 0}, 2, 2), 0.0);
}

TEST(WordTsv, ParsesGeneaLinesAndRoundTrips) {
  const std::string text = "0.12\t0.5\thello\r\n\n0.5\t0.93\tworld\n1.9\t2.2\tit's\n";
  const std::vector<WordTiming> w = parse_word_tsv(text, "a.tsv");
  ASSERT_EQ(w.size(), 3u);
  EXPECT_DOUBLE_EQ(w[0].start, 0.12);
  EXPECT_DOUBLE_EQ(w[1].end, 0.93);
  EXPECT_EQ(w[2].word, "it's");
  const std::vector<WordTiming> again = parse_word_tsv(format_word_tsv(w), "b.tsv");
  ASSERT_EQ(again.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again[i].word, w[i].word);
    EXPECT_NEAR(again[i].start, w[i].start, 5e-4);
  }
}

TEST(WordTsv, MalformedLinesNameFileAndLine) {
  auto error = [](const std::string& text) {
    try {
      parse_word_tsv(text, "take.tsv");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("0\t1\ta\n1 2 b\n").find("take.tsv:2"), std::string::npos);           // spaces, not tabs
  EXPECT_NE(error("0\t1\ta\n\n1\tx\tb\n").find("take.tsv:3"), std::string::npos);       // not a number
  EXPECT_NE(error("2\t1\ta\n").find("take.tsv:1: end 1 is before start 2"), std::string::npos);
  EXPECT_NE(error("-1\t1\ta\n").find("take.tsv:1"), std::string::npos);
  EXPECT_NE(error("nan\t1\ta\n").find("take.tsv:1"), std::string::npos);
  EXPECT_NE(error("0\t1\ta\tb\n").find("4 field"), std::string::npos);
  EXPECT_NE(error("0.5\t1e400\ta\n").find("take.tsv:1"), std::string::npos);
  EXPECT_THROW(read_word_tsv("/nonexistent/x.tsv"), Error);
}

TEST(WordTsv, SpeechFramesCoverWordsAndBridgeShortGaps) {
  const std::vector<WordTiming> w = {{1.0, 1.5, "a"}, {1.6, 2.0, "b"}, {3.0, 3.5, "c"}};
  const std::vector<uint8_t> s = speech_from_words(w, 150, 30);
  ASSERT_EQ(s.size(), 150u);
  EXPECT_EQ(fraction(s, 0, 1.0, 0), 1.0);
  EXPECT_EQ(fraction(s, 1.0, 2.0, 1), 1.0) << "a 0.1 s gap between words is speech";
  EXPECT_EQ(fraction(s, 2.0, 3.0, 0), 1.0) << "a 1 s gap is not";
  EXPECT_EQ(fraction(s, 3.0, 3.5, 1), 1.0);
  EXPECT_EQ(fraction(s, 3.5, 5.0, 0), 1.0);
  const std::vector<uint8_t> strict = speech_from_words(w, 150, 30, 0.0);
  EXPECT_EQ(strict[static_cast<size_t>(1.55 * 30)], 0);
  EXPECT_EQ(speech_from_words({{4.0, 9.0, "late"}}, 150, 30).back(), 1) << "words past the end are cut";
}
