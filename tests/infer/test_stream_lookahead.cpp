// The latency dial (StreamOptions::lookahead): frames arrive exactly K frames after their own,
// each is the one-sided Savitzky-Golay fit of the de-normalised network output, generate()
// with the same K gives the same frames, Generator::LookaheadSeconds(K) is the stream's
// latency, and bad values are errors.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <random>
#include <vector>

#include "infer/impl.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"

using namespace transgesture;

namespace {

Generator make_gen(bool smoothing = true) {
  ModelConfig c;
  c.hidden = 32;
  GeneratorOptions o;
  o.smoothing = smoothing;
  return detail::Access::make(untrained_model(c, 3), o);
}

Audio tone_bursts(double seconds) {
  Audio a;
  a.sample_rate = 16000;
  std::mt19937 rng(2);
  std::normal_distribution<float> nd(0.f, 0.02f);
  for (size_t i = 0; i < size_t(seconds * 16000); ++i) {
    const double t = i / 16000.0;
    a.samples.push_back(float(0.3 * std::max(0.0, std::sin(2 * M_PI * 4 * t)) * std::sin(2 * M_PI * 180 * t)) + nd(rng));
  }
  return a;
}

// Fit of order min(3, n-1) to column c of rows first..last of x [n, d], evaluated at row t.
double fit_at(const std::vector<double>& x, int d, int c, long first, long last, long t) {
  const long n = last - first + 1;
  const int k = int(std::min<long>(3, n - 1));
  Eigen::MatrixXd a(n, k + 1);
  Eigen::VectorXd b(n);
  for (long i = 0; i < n; ++i) {
    for (int j = 0; j <= k; ++j) a(i, j) = std::pow(double(first + i - t), j);
    b(i) = x[size_t(first + i) * d + c];
  }
  return a.colPivHouseholderQr().solve(b)(0);
}

}  // namespace

TEST(StreamLookahead, FramesArriveKFramesAfterTheirOwn) {
  const Generator gen = make_gen();
  const MfccConfig& m = detail::Access::model(gen).mfcc;
  const Audio a = tone_bursts(1.2);
  for (int k : {0, 1, 3, 5}) {
    Stream s = gen.CreateStream(StreamOptions{k});
    EXPECT_EQ(s.Lookahead(), k);
    EXPECT_NEAR(s.LookaheadSeconds(), 0.0125 + k / 30.0, 1e-12);
    std::vector<int64_t> ready_at;
    for (size_t i = 0; i < a.samples.size(); ++i) {
      s.AcceptWaveform(16000, &a.samples[i], 1);
      s.Decode();
      while (int64_t(ready_at.size()) < s.NumFramesReady()) ready_at.push_back(int64_t(i + 1));
    }
    ASSERT_GT(ready_at.size(), 25u);
    for (size_t t = 1; t < ready_at.size(); ++t)  // from the start: no wait for a first window
      EXPECT_EQ(ready_at[t], m.FrameCentre(int64_t(t) + k) + 200) << "K " << k << " frame " << t;
  }
}

TEST(StreamLookahead, EachFrameIsTheOneSidedFitOfTheNetworkOutput) {
  const Generator gen = make_gen();
  const auto& st = detail::Access::model(gen).output_stats;
  const int d = gen.OutputDim();
  const Audio a = tone_bursts(1.5);
  for (int k : {0, 2, 6}) {
    Stream s = gen.CreateStream(StreamOptions{k});
    s.AcceptWaveform(16000, a.samples.data(), a.samples.size());
    s.InputFinished();
    s.Decode();
    const size_t n = size_t(s.NumFramesReady());
    std::vector<double> bvh(n * size_t(gen.NumChannels())), expm(n * size_t(d)), den(n * size_t(d));
    std::vector<float> raw(n * size_t(d));
    ASSERT_EQ(s.GetFrames(n, bvh.data(), raw.data(), expm.data()), n);
    for (size_t i = 0; i < raw.size(); ++i) den[i] = st.mean[i % d] + st.scale[i % d] * double(raw[i]);
    for (long t = 0; t < long(n); ++t) {
      const long last = std::min(t + k, long(n) - 1), first = std::max(0L, last - 12);
      if (k == 6 && (t < 6 || t >= long(n) - 6)) continue;  // the centred filter's own edges (scipy interp)
      for (int c = 0; c < d; c += 7)
        ASSERT_NEAR(expm[size_t(t) * d + c], fit_at(den, d, c, first, last, t), 1e-9) << "K " << k << " frame " << t;
    }
  }
}

TEST(StreamLookahead, GenerateWithTheSameLookaheadGivesTheStreamedFrames) {
  const Generator gen = make_gen();
  const Audio a = tone_bursts(1.3);
  for (int k : {0, 4}) {
    const Generated g = generate(gen, a, "a", StreamOptions{k});
    Stream s = gen.CreateStream(StreamOptions{k});
    std::vector<double> got, frame(size_t(gen.NumChannels()));
    for (size_t i = 0; i < a.samples.size(); i += 333) {
      s.AcceptWaveform(16000, a.samples.data() + i, std::min<size_t>(333, a.samples.size() - i));
      s.Decode();
      while (s.GetFrames(1, frame.data())) got.insert(got.end(), frame.begin(), frame.end());
    }
    s.InputFinished();
    s.Decode();
    while (s.GetFrames(1, frame.data())) got.insert(got.end(), frame.begin(), frame.end());
    EXPECT_EQ(got, g.motion.values) << "K " << k;
    const Generated centred = generate(gen, a);
    EXPECT_NE(centred.motion.values, g.motion.values) << "K " << k << " changes the smoothing";
  }
}

TEST(StreamLookahead, GeneratorLookaheadSecondsIsTheStreams) {
  for (bool smoothing : {true, false}) {
    const Generator gen = make_gen(smoothing);
    for (int k : smoothing ? std::vector<int>{-1, 0, 1, 3, 6} : std::vector<int>{-1, 0}) {
      const int frames = smoothing && k < 0 ? 6 : smoothing ? k : 0;
      EXPECT_EQ(gen.LookaheadSeconds(k), gen.CreateStream(StreamOptions{k}).LookaheadSeconds()) << "K " << k;
      EXPECT_NEAR(gen.LookaheadSeconds(k), 0.0125 + frames / 30.0, 1e-12) << "K " << k;
    }
    EXPECT_EQ(gen.LookaheadSeconds(), gen.LookaheadSeconds(-1));
  }
  EXPECT_THROW(make_gen().LookaheadSeconds(7), Error);
  EXPECT_THROW(make_gen().LookaheadSeconds(-2), Error);
  EXPECT_THROW(make_gen(false).LookaheadSeconds(1), Error);
}

TEST(StreamLookahead, BadValuesAreErrors) {
  const Generator gen = make_gen();
  EXPECT_THROW(gen.CreateStream(StreamOptions{7}), Error);
  EXPECT_THROW(gen.CreateStream(StreamOptions{-2}), Error);
  try {
    gen.CreateStream(StreamOptions{9});
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lookahead"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0..6"), std::string::npos) << e.what();
  }
  EXPECT_EQ(gen.CreateStream().Lookahead(), 6);
  const Generator raw = make_gen(false);
  EXPECT_THROW(raw.CreateStream(StreamOptions{1}), Error);
  EXPECT_EQ(raw.CreateStream(StreamOptions{0}).Lookahead(), 0);
  EXPECT_THROW(generate(gen, tone_bursts(0.5), "a", StreamOptions{8}), Error);
}
