// StreamOptions::threads = 2 (a stream's encoder and part of its prediction net on a worker
// thread; generate()'s encoder a batch ahead on one): bitwise the frames of one thread on every
// precision, clip length, chunking, hidden size and SIMD target; validated; streams moved,
// reset and destroyed cleanly.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <thread>

#include "infer/impl.hpp"
#include "motion/genea.hpp"
#include "support/simd_targets.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"

using namespace transgesture;

namespace {

Generator make(Precision p, int hidden = 64) {
  ModelConfig c;
  c.hidden = hidden;
  GeneratorOptions o;
  o.precision = p;
  return detail::Access::make(untrained_model(c, 7), o);
}

Audio tone(double seconds, uint32_t seed) {
  Audio a;
  a.sample_rate = 16000;
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0.f, 0.05f);
  for (size_t i = 0; i < size_t(seconds * 16000); ++i)
    a.samples.push_back(float(0.3 * std::sin(0.02 * double(i) * (1 + seed % 3)) + nd(rng)));
  return a;
}

struct Frames {
  std::vector<double> bvh, expm;
  std::vector<float> raw;
};

// Streams `a` in random chunks (seeded), now and then pausing so that the worker sleeps.
Frames run(const Generator& gen, const Audio& a, int threads, uint32_t seed) {
  Stream s = gen.CreateStream(StreamOptions{-1, threads});
  std::mt19937 rng(seed);
  Frames f;
  auto take = [&] {
    const size_t n = size_t(s.NumFramesReady() - s.NextFrame());
    f.bvh.resize(f.bvh.size() + n * gen.NumChannels());
    f.raw.resize(f.raw.size() + n * gen.OutputDim());
    f.expm.resize(f.expm.size() + n * gen.OutputDim());
    s.GetFrames(n, f.bvh.data() + f.bvh.size() - n * gen.NumChannels(),
                f.raw.data() + f.raw.size() - n * gen.OutputDim(), f.expm.data() + f.expm.size() - n * gen.OutputDim());
  };
  for (size_t i = 0; i < a.samples.size();) {
    const size_t n = std::min<size_t>(1 + rng() % 6000, a.samples.size() - i);
    s.AcceptWaveform(16000, a.samples.data() + i, n);
    s.Decode();
    take();
    if (rng() % 8 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(3));
    i += n;
  }
  s.InputFinished();
  s.Decode();
  take();
  EXPECT_TRUE(s.Done());
  return f;
}

void expect_same(const Frames& one, const Frames& two) {
  ASSERT_FALSE(one.raw.empty());
  EXPECT_EQ(one.raw, two.raw);  // bitwise (float ==; no NaN in these outputs)
  EXPECT_EQ(one.expm, two.expm);
  EXPECT_EQ(one.bvh, two.bvh);
}

}  // namespace

TEST(StreamThreads, TwoThreadsGiveBitwiseTheFramesOfOneOnEveryPrecisionAndLength) {
  for (Precision p : {Precision::fp32, Precision::fp16, Precision::int16, Precision::int8}) {
    const Generator gen = make(p);
    for (double seconds : {0.05, 0.7, 2.3}) {
      SCOPED_TRACE(to_string(p) + ", " + std::to_string(seconds) + " s");
      const Audio a = tone(seconds, uint32_t(seconds * 10));
      const Frames one = run(gen, a, 1, 3), two = run(gen, a, 2, 4);  // different chunkings too
      expect_same(one, two);
      EXPECT_EQ(one.raw, generate(gen, a).raw);
      EXPECT_EQ(one.raw, generate(gen, a, "clip", StreamOptions{-1, 2}).raw);  // encoder a batch ahead
    }
  }
}

// The worker also computes the upper rows of the prediction net's last recurrent product:
// hidden sizes whose 3H rows split mid-block or leave the worker one block.
TEST(StreamThreads, TwoThreadsShareThePredictionNetOnEveryHiddenSize) {
  const Audio a = tone(0.8, 6);
  for (int hidden : {8, 24, 40}) {
    SCOPED_TRACE("hidden " + std::to_string(hidden));
    const Generator gen = make(Precision::fp32, hidden);
    expect_same(run(gen, a, 1, 2), run(gen, a, 2, 5));
  }
}

TEST(StreamThreads, TwoThreadsEqualOneOnEverySimdTarget) {
  const Audio a = tone(1.0, 5);
  for (Precision p : {Precision::fp32, Precision::int8}) {
    const Generator gen = make(p, 96);
    test::ForEachTarget([&](const std::string& t) {
      ASSERT_EQ(simd_target(), t);
      expect_same(run(gen, a, 1, 1), run(gen, a, 2, 1));
    });
  }
}

TEST(StreamThreads, OnlyOneOrTwoThreads) {
  const Generator gen = make(Precision::fp32);
  for (int t : {0, 3, -1}) {
    try {
      gen.CreateStream(StreamOptions{-1, t});
      ADD_FAILURE() << t;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("StreamOptions.threads"), std::string::npos) << e.what();
    }
    EXPECT_THROW(generate(gen, tone(0.5, 1), "clip", StreamOptions{-1, t}), Error);
  }
  EXPECT_EQ(generate(gen, tone(0.5, 1), "clip", StreamOptions{-1, 2}).raw, generate(gen, tone(0.5, 1)).raw);
}

TEST(StreamThreads, MovedResetAndDestroyedStreamsKeepWorking) {
  const Generator gen = make(Precision::fp32);
  const Audio a = tone(1.0, 2);
  const std::vector<float> want = generate(gen, a).raw;
  for (int i = 0; i < 20; ++i) Stream s = gen.CreateStream(StreamOptions{-1, 2});  // create, destroy
  Stream s = gen.CreateStream(StreamOptions{-1, 2});
  s.AcceptWaveform(16000, a.samples.data(), 5000);
  s.Decode();
  Stream moved = std::move(s);  // the worker goes with the buffers it works on
  std::vector<float> raw(want.size());
  moved.Reset();
  for (int round = 0; round < 2; ++round) {
    moved.AcceptWaveform(16000, a.samples.data(), a.samples.size());
    moved.InputFinished();
    moved.Decode();
    ASSERT_EQ(size_t(moved.NumFramesReady() - moved.NextFrame()) * 54, want.size());
    std::vector<double> bvh(size_t(moved.NumFramesReady() - moved.NextFrame()) * gen.NumChannels());
    moved.GetFrames(raw.size() / 54, bvh.data(), raw.data());
    EXPECT_EQ(raw, want) << "round " << round;
    moved.Reset();
  }
}

// generate() on two threads encodes each batch on a worker while the caller steps the one
// before: bitwise the frames of one thread, on clips of several 8 s chunks (the batches then
// overlap), on every precision and SIMD target.
TEST(StreamThreads, GenerateOnTwoThreadsIsBitwiseOneThread) {
  for (Precision p : {Precision::fp32, Precision::fp16, Precision::int16, Precision::int8}) {
    const Generator gen = make(p, 96);
    const Audio a = tone(p == Precision::fp32 ? 17.3 : 1.3, 9);
    test::ForEachTarget([&](const std::string& t) {
      SCOPED_TRACE(to_string(p) + " on " + t);
      const Generated one = generate(gen, a, "clip", StreamOptions{-1, 1});
      const Generated two = generate(gen, a, "clip", StreamOptions{-1, 2});
      ASSERT_GT(one.motion.num_frames, 30);
      EXPECT_EQ(one.raw, two.raw);
      EXPECT_EQ(one.motion.values, two.motion.values);
    });
  }
}
