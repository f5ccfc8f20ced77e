// Streaming API: equals offline generation for any chunking, batched == solo, exact
// look-ahead, no allocation per frame, quantised kernels close to fp32, network parity.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>

#include "infer/impl.hpp"
#include "motion/genea.hpp"
#include "motion/rotation.hpp"
#include "motion/skeleton.hpp"
#include "support/simd_targets.hpp"
#include "train/network.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"
#include "util/parallel.hpp"

// Counting allocator: every global operator new in this executable bumps the counter.
static std::atomic<long> g_allocs{0};
void* operator new(std::size_t n) {
  ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  ++g_allocs;
  if (void* p = std::aligned_alloc(size_t(a), (n + size_t(a) - 1) / size_t(a) * size_t(a))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
// GCC cannot see that the replaced new above allocates with malloc.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace transgesture;

namespace {

ModelBundle bundle(int hidden = 64, uint64_t seed = 5) {
  ModelConfig c;
  c.hidden = hidden;
  ModelBundle m = untrained_model(c, seed);
  for (int i = 0; i < 54; ++i) {
    m.output_stats.mean[i] = 0.05 * std::sin(i);
    m.output_stats.scale[i] = 0.4 + 0.01 * i;
  }
  return m;
}

// Speech-like test signal: harmonics with a 4 Hz syllable envelope plus a little noise.
Audio speech(double seconds, uint32_t seed = 1, int rate = 16000) {
  Audio a;
  a.sample_rate = rate;
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0.f, 0.02f);
  const size_t n = size_t(seconds * rate);
  for (size_t i = 0; i < n; ++i) {
    const double t = double(i) / rate, env = std::max(0.0, std::sin(2 * M_PI * (3.0 + seed) * t));
    double v = 0;
    for (int h = 1; h <= 5; ++h) v += std::sin(2 * M_PI * (120.0 + 10 * seed) * h * t) / h;
    a.samples.push_back(float(0.3 * env * v) + nd(rng));
  }
  return a;
}

// Streams `audio` in chunks from `next_size`, taking frames as they come.
Generated stream_in_chunks(const Generator& gen, const Audio& audio, const std::function<size_t()>& next_size) {
  Stream s = gen.CreateStream();
  Generated g;
  const int c = gen.NumChannels(), d = gen.OutputDim();
  auto take = [&] {
    const size_t n = size_t(s.NumFramesReady() - s.NextFrame());
    g.motion.values.resize(g.motion.values.size() + n * c);
    g.raw.resize(g.raw.size() + n * d);
    s.GetFrames(n, g.motion.values.data() + g.motion.values.size() - n * c, g.raw.data() + g.raw.size() - n * d);
  };
  for (size_t i = 0; i < audio.samples.size();) {
    const size_t n = std::min(next_size(), audio.samples.size() - i);
    s.AcceptWaveform(audio.sample_rate, audio.samples.data() + i, n);
    s.Decode();
    take();
    i += n;
  }
  s.InputFinished();
  s.Decode();
  take();
  EXPECT_TRUE(s.Done());
  g.motion.num_frames = int(g.raw.size() / d);
  return g;
}

}  // namespace

TEST(Stream, RawOutputEqualsTheNetworkRunOnStandardisedMfcc) {
  ModelBundle b = bundle(256);
  const Audio a = speech(1.5);
  std::vector<float> mf = compute_mfcc(a, b.mfcc);
  const int T = int(mf.size() / 13);
  for (int t = 0; t < T; ++t)
    for (int c = 0; c < 13; ++c) mf[t * 13 + c] = float((mf[t * 13 + c] - b.input_mean[c]) / b.input_std[c]);
  Model<float> net(b.config);
  std::copy(b.weights.begin(), b.weights.end(), net.data());
  const std::vector<float> ref = net.run(mf.data(), T);
  const Generator gen = detail::Access::make(std::move(b), {});
  const Generated g = generate(gen, a);
  ASSERT_EQ(g.motion.num_frames, T);
  double worst = 0;
  for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, double(std::abs(ref[i] - g.raw[i])));
  EXPECT_LT(worst, 2e-5);
}

TEST(Stream, AnyChunkingGivesExactlyTheOfflineFrames) {
  const Generator gen = detail::Access::make(bundle(), {});
  const Audio a = speech(2.0);
  const Generated off = generate(gen, a);
  ASSERT_EQ(off.motion.num_frames, 61);  // centres round(k * 1600 / 3) <= 32000: k = 0..60
  std::mt19937 rng(3);
  std::uniform_int_distribution<size_t> sizes(1, 5000);
  const std::vector<std::function<size_t()>> chunkers{
      [] { return size_t(1); }, [] { return size_t(160); }, [] { return size_t(16000); },
      [&] { return sizes(rng); }};
  for (const auto& next : chunkers) {
    const Generated s = stream_in_chunks(gen, a, next);
    ASSERT_EQ(s.motion.num_frames, off.motion.num_frames);
    EXPECT_EQ(s.raw, off.raw);
    EXPECT_EQ(s.motion.values, off.motion.values);
  }
}

// generate runs the encoder over blocks of frames (matrix products); a live stream steps it
// frame by frame. A 9.5 s clip spans two 8 s chunks and blocks of different sizes.
TEST(Stream, BatchedEncoderOfGenerateEqualsStepping) {
  const Audio a = speech(9.5, 2);
  for (Precision p : {Precision::fp32, Precision::fp16, Precision::int16, Precision::int8}) {
    GeneratorOptions o;
    o.precision = p;
    const Generator gen = detail::Access::make(bundle(256), o);
    const Generated off = generate(gen, a);
    const Generated live = stream_in_chunks(gen, a, [] { return size_t(533); });
    ASSERT_EQ(off.raw.size(), live.raw.size());
    ASSERT_EQ(off.motion.num_frames, 286);  // k = 0..285
    double worst = 0;
    for (size_t i = 0; i < off.raw.size(); ++i) worst = std::max(worst, double(std::abs(off.raw[i] - live.raw[i])));
    EXPECT_LE(worst, 1e-5) << to_string(p);
  }
}

TEST(Stream, NoSmoothingAndOtherRatesAlsoMatchOffline) {
  GeneratorOptions o;
  o.smoothing = false;
  const Generator gen = detail::Access::make(bundle(), o);
  const Audio a = speech(1.0, 2, 44100);
  const Generated off = generate(gen, a);
  const Generated s = stream_in_chunks(gen, a, [] { return size_t(441); });
  EXPECT_EQ(s.motion.values, off.motion.values);
  // Without smoothing the BVH frame is the de-normalised raw output itself.
  const auto& st = detail::Access::model(gen).output_stats;
  const auto& layouts = gen.PredictedJoints();
  for (int t = 0; t < off.motion.num_frames; t += 7)
    for (size_t k = 0; k < layouts.size(); ++k) {
      const ChannelLayout l = channel_layout(gen.GetSkeleton().joints[layouts[k]]);
      Eigen::Vector3d r, e;
      for (int i = 0; i < 3; ++i) {
        r[i] = st.mean[3 * k + i] + st.scale[3 * k + i] * off.raw[t * 54 + 3 * k + i];
        e[i] = off.motion.Frame(t)[l.rot_col[i]];
      }
      EXPECT_LT(rotation_distance(euler_to_matrix(e, l.order), expmap_to_matrix(r)), 1e-6);
    }
}

TEST(Stream, BatchedStepEqualsSoloStreams) {
  const Generator gen = detail::Access::make(bundle(), {});
  std::vector<Audio> clips{speech(1.0, 1), speech(1.3, 2), speech(0.4, 3)};
  std::vector<Stream> streams;
  for (size_t i = 0; i < clips.size(); ++i) streams.push_back(gen.CreateStream());
  std::vector<Stream*> ptrs;
  for (auto& s : streams) ptrs.push_back(&s);
  StepBatch ws(gen, 2);  // smaller than the number of streams: chunked
  std::vector<std::vector<double>> got(clips.size());
  std::vector<double> frame(gen.NumChannels());
  for (size_t pos = 0; pos < 24000; pos += 800) {
    for (size_t i = 0; i < clips.size(); ++i) {
      const auto& c = clips[i].samples;
      if (pos < c.size()) streams[i].AcceptWaveform(16000, c.data() + pos, std::min<size_t>(800, c.size() - pos));
      if (pos + 800 >= c.size() && pos < c.size()) streams[i].InputFinished();
    }
    while (gen.Step(ptrs, ws) > 0) {
    }
    gen.Step(ptrs, ws);  // flush tails of finished streams
    for (size_t i = 0; i < clips.size(); ++i)
      while (streams[i].GetFrames(1, frame.data())) got[i].insert(got[i].end(), frame.begin(), frame.end());
  }
  for (size_t i = 0; i < clips.size(); ++i) {
    EXPECT_TRUE(streams[i].Done());
    EXPECT_EQ(got[i], generate(gen, clips[i]).motion.values) << "stream " << i;
  }
}

// Batches around the kernels' tile of 6 streams (5 + 3, 6 + 2 and 8), every precision and
// SIMD target: each stream's frames equal its own offline generation bitwise.
TEST(Stream, BatchedStepsOfManyStreamsEqualSoloOnEveryPrecisionAndTarget) {
  std::vector<Audio> clips;
  for (uint32_t i = 0; i < 8; ++i) clips.push_back(speech(0.25 + 0.02 * i, 10 + i));
  test::ForEachTarget([&](const std::string&) {
    for (Precision p : {Precision::fp32, Precision::fp16, Precision::int16, Precision::int8}) {
      GeneratorOptions o;
      o.precision = p;
      const Generator gen = detail::Access::make(bundle(48), o);  // 3H = 144: not a multiple of 64 rows
      std::vector<std::vector<double>> solo;
      for (const Audio& a : clips) solo.push_back(generate(gen, a).motion.values);
      for (int cap : {5, 6, 8}) {
        std::vector<Stream> streams;
        std::vector<Stream*> ptrs;
        for (const Audio& a : clips) {
          streams.push_back(gen.CreateStream());
          streams.back().AcceptWaveform(16000, a.samples.data(), a.samples.size());
          streams.back().InputFinished();
        }
        for (auto& s : streams) ptrs.push_back(&s);
        StepBatch ws(gen, cap);
        while (gen.Step(ptrs, ws) > 0) {
        }
        std::vector<double> frame(gen.NumChannels());
        for (size_t i = 0; i < clips.size(); ++i) {
          std::vector<double> got;
          while (streams[i].GetFrames(1, frame.data())) got.insert(got.end(), frame.begin(), frame.end());
          EXPECT_EQ(got, solo[i]) << to_string(p) << " cap " << cap << " stream " << i;
        }
      }
    }
  });
}

TEST(Stream, FramesArriveWithExactlyTheStatedLookahead) {
  for (bool smoothing : {true, false}) {
    GeneratorOptions o;
    o.smoothing = smoothing;
    const Generator gen = detail::Access::make(bundle(), o);
    const int h = smoothing ? 6 : 0;
    EXPECT_EQ(gen.SmoothingLookahead(), h);
    EXPECT_NEAR(gen.LookaheadSeconds(), smoothing ? 0.2125 : 0.0125, 1e-12);
    const Audio a = speech(1.5);
    Stream s = gen.CreateStream();
    std::vector<int64_t> ready_at;  // samples fed when frame t became ready
    for (size_t i = 0; i < a.samples.size(); ++i) {
      s.AcceptWaveform(16000, &a.samples[i], 1);
      s.Decode();
      while (int64_t(ready_at.size()) < s.NumFramesReady()) ready_at.push_back(int64_t(i + 1));
    }
    const MfccConfig& m = detail::Access::model(gen).mfcc;
    ASSERT_GT(ready_at.size(), 30u);
    // (Frame 0 of the MFCC needs one sample more, through the reflection: mfcc.hpp.)
    for (size_t t = std::max(h, 1); t < ready_at.size(); ++t)
      EXPECT_EQ(ready_at[t], m.FrameCentre(int64_t(t) + h) + 200) << "frame " << t;
  }
}

TEST(Stream, SteadyStateStreamingDoesNotAllocate) {
  for (Precision p : {Precision::fp32, Precision::int8})
  for (int threads : {1, 2}) {  // 2: neither does the encoder's worker thread
    GeneratorOptions o;
    o.precision = p;
    const Generator gen = detail::Access::make(bundle(), o);
    const Audio a = speech(4.0);
    Stream s = gen.CreateStream(StreamOptions{-1, threads});
    std::vector<double> frame(gen.NumChannels());
    std::vector<float> raw(54);
    long during = -1;
    for (size_t i = 0; i < a.samples.size(); i += 160) {
      if (i == 16000) during = g_allocs.load();
      s.AcceptWaveform(16000, a.samples.data() + i, 160);
      s.Decode();
      while (s.GetFrames(1, frame.data(), raw.data())) {
      }
    }
    during = g_allocs.load() - during;
    EXPECT_EQ(during, 0) << to_string(p) << ", threads " << threads;
    EXPECT_GT(s.NextFrame(), 100);
  }
}

// int16 (per-row scale) meets the 1e-3 goal; fp16 and int8 are documented looser.
TEST(Stream, QuantisedWeightsStayCloseToFp32) {
  const Audio a = speech(3.0);
  const Generated ref = generate(detail::Access::make(bundle(256), {}), a);
  const std::vector<std::pair<Precision, double>> bounds{
      {Precision::int16, 1e-3}, {Precision::fp16, 3e-3}, {Precision::int8, 5e-2}};
  for (auto [p, bound] : bounds) {
    GeneratorOptions o;
    o.precision = p;
    const Generated q = generate(detail::Access::make(bundle(256), o), a);
    ASSERT_EQ(q.raw.size(), ref.raw.size());
    double worst = 0;
    for (size_t i = 0; i < ref.raw.size(); ++i) worst = std::max(worst, double(std::abs(q.raw[i] - ref.raw[i])));
    EXPECT_LT(worst, bound) << to_string(p);
    EXPECT_GT(worst, 0.0) << to_string(p) << " should differ from fp32 at all";
  }
}

TEST(Stream, TemplateChannelsSilenceAndReset) {
  const Generator gen = detail::Access::make(bundle(), {});
  Audio silence;
  silence.sample_rate = 16000;
  silence.samples.assign(32000, 0.f);
  const Generated g = generate(gen, silence);
  ASSERT_EQ(g.motion.num_frames, 61);
  const Motion& rest = genea2022_rest_motion();
  const ChannelLayout root = channel_layout(rest.skeleton.joints[0]);
  std::vector<bool> predicted(gen.NumChannels(), false);
  for (int j : gen.PredictedJoints())
    for (int c : channel_layout(gen.GetSkeleton().joints[j]).rot_col) predicted[c] = true;
  for (int t = 0; t < g.motion.num_frames; ++t)
    for (int c = 0; c < gen.NumChannels(); ++c) {
      ASSERT_TRUE(std::isfinite(g.motion.Frame(t)[c]));
      const bool root_rot = c == root.rot_col[0] || c == root.rot_col[1] || c == root.rot_col[2];
      if (root_rot) {
        EXPECT_EQ(g.motion.Frame(t)[c], 0.0);
      } else if (!predicted[c]) {
        EXPECT_EQ(g.motion.Frame(t)[c], rest.Frame(0)[c]);
      }
    }
  // The BVH text parses back with the same frame count.
  EXPECT_EQ(parse_bvh(format_bvh(g.motion)).num_frames, 61);
  // Reset starts a new session: same input, same frames.
  const Audio a = speech(1.0);
  Stream s = gen.CreateStream();
  std::vector<double> first, second, f(gen.NumChannels());
  for (auto* out : {&first, &second}) {
    s.AcceptWaveform(16000, a.samples.data(), a.samples.size());
    s.InputFinished();
    s.Decode();
    while (s.GetFrames(1, f.data())) out->insert(out->end(), f.begin(), f.end());
    s.Reset();
  }
  EXPECT_EQ(first, second);
  EXPECT_EQ(first, generate(gen, a).motion.values);
}

TEST(Stream, ErrorsNameTheProblem) {
  const Generator gen = detail::Access::make(bundle(), {});
  Audio empty;
  empty.sample_rate = 16000;
  try {
    generate(gen, empty, "empty.wav");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty.wav"), std::string::npos);
  }
  const Generator other = detail::Access::make(bundle(), {});
  Stream s = other.CreateStream();
  Stream* p = &s;
  StepBatch ws(gen, 1);
  EXPECT_THROW(gen.Step(std::span<Stream* const>(&p, 1), ws), Error);
  EXPECT_THROW(parse_precision("fp8"), Error);
  GeneratorOptions bad;
  bad.smoothing_window = 4;
  EXPECT_THROW(detail::Access::make(bundle(), bad), Error);
}

TEST(Stream, OneGeneratorSharedByThreadsGivesTheSameFrames) {
  const Generator gen = detail::Access::make(bundle(), {});
  const Audio a = speech(1.0, 4), b = speech(1.2, 5);
  const Generated ra = generate(gen, a), rb = generate(gen, b);
  std::vector<Generated> got(4);
  parallel_for(4, 4, [&](size_t t) { got[t] = generate(gen, t % 2 ? b : a); });
  for (int t = 0; t < 4; ++t) EXPECT_EQ(got[t].motion.values, (t % 2 ? rb : ra).motion.values) << t;
}
