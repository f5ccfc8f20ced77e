#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "audio/mfcc_json.hpp"
#include "transgesture/audio.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/npy.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

// Counts heap allocations while g_count_allocs is set (for the no-allocation test).
static std::atomic<bool> g_count_allocs{false};
static std::atomic<long> g_allocs{0};
void* operator new(size_t n) {
  if (g_count_allocs) ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
// GCC cannot see that the replaced new above allocates with malloc.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

namespace {
const double kPi = 3.14159265358979323846;
const fs::path kData = fs::path(TG_TEST_DATA) / "mfcc";
const char* kSignals[] = {"speech", "noise", "tone", "silence", "quiet"};

fs::path temp_dir() {
  fs::path d = transgesture::test::scratch_root("tg_mfcc");
  fs::create_directories(d);
  return d;
}

MfccConfig parity_config(bool causal) {
  MfccConfig c;
  c.hop_samples = 533;
  c.causal_floor = causal;
  return c;
}

Audio noise(size_t n, int rate, unsigned seed, float amp = 0.3f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-amp, amp);
  Audio a{rate, std::vector<float>(n)};
  for (float& v : a.samples) v = u(rng);
  return a;
}

// Feeds `a` in chunks (0 = random sizes) and returns all frames.
std::vector<float> run_chunked(const Audio& a, const MfccConfig& cfg, size_t chunk, unsigned seed = 1) {
  std::mt19937 rng(seed);
  MfccExtractor ex(cfg);
  size_t pos = 0;
  while (pos < a.samples.size()) {
    const size_t n = std::min(a.samples.size() - pos, chunk ? chunk : size_t{1} + rng() % 3000);
    ex.AcceptWaveform(a.sample_rate, a.samples.data() + pos, n);
    pos += n;
  }
  ex.InputFinished();
  std::vector<float> out;
  for (int64_t i = 0; i < ex.NumFramesReady(); ++i) out.insert(out.end(), ex.Frame(i), ex.Frame(i) + ex.Dim());
  return out;
}

// Textbook MFCC written from torchaudio's definition, with a direct O(n^2) DFT: an
// independent reference for short inputs (reflection at both ends, repeated if needed).
std::vector<double> naive_mfcc(const std::vector<float>& x, int hop) {
  const int n_fft = 400, bins = 201, mels = 26, nm = 13;
  const int64_t N = static_cast<int64_t>(x.size());
  auto at = [&](int64_t i) {
    if (N == 1) return static_cast<double>(x[0]);
    while (i < 0 || i >= N) i = i < 0 ? -i : 2 * (N - 1) - i;
    return static_cast<double>(x[static_cast<size_t>(i)]);
  };
  auto mel = [](double f) { return 2595.0 * std::log10(1.0 + f / 700.0); };
  std::vector<double> pts(mels + 2);
  for (int i = 0; i < mels + 2; ++i) pts[i] = 700.0 * (std::pow(10.0, mel(8000.0) * i / (mels + 1) / 2595.0) - 1.0);
  std::vector<double> out;
  double running_max = -1e300;
  for (int64_t c = 0; c <= N; c += hop) {
    std::vector<double> power(bins);
    for (int b = 0; b < bins; ++b) {
      std::complex<double> s = 0;
      for (int j = 0; j < n_fft; ++j)
        s += at(c - 200 + j) * (0.5 - 0.5 * std::cos(2 * kPi * j / n_fft)) * std::polar(1.0, -2 * kPi * b * j / n_fft);
      power[b] = std::norm(s);
    }
    std::vector<double> db(mels);
    for (int m = 0; m < mels; ++m) {
      double e = 0;
      for (int b = 0; b < bins; ++b) {
        const double f = 8000.0 * b / 200;
        e += std::max(0.0, std::min((f - pts[m]) / (pts[m + 1] - pts[m]), (pts[m + 2] - f) / (pts[m + 2] - pts[m + 1]))) * power[b];
      }
      db[m] = 10 * std::log10(std::max(e, 1e-10));
      running_max = std::max(running_max, db[m]);
    }
    for (int k = 0; k < nm; ++k) {
      double s = 0;
      for (int m = 0; m < mels; ++m) s += std::max(db[m], running_max - 80) * std::cos(kPi / mels * (m + 0.5) * k);
      out.push_back(s * std::sqrt(2.0 / mels) * (k == 0 ? std::sqrt(0.5) : 1.0));
    }
  }
  return out;
}

struct Golden {
  Audio audio;
  NpyArray mfcc, logmel;
  double floor_db;
};
Golden load_golden(const std::string& name) {
  return {read_audio(kData / (name + "_16k.wav")), read_npy(kData / (name + "_mfcc.npy")),
          read_npy(kData / (name + "_logmel.npy")), read_npy(kData / (name + "_floor.npy")).data.at(0)};
}

int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

// ------------------------------------------------------------------------ torchaudio parity

TEST(MfccParity, GlobalFloorMatchesTorchaudioOnEveryFrame) {
  double worst = 0;
  for (const char* name : kSignals) {
    const Golden g = load_golden(name);
    const std::vector<float> ours = compute_mfcc(g.audio, parity_config(false));
    ASSERT_EQ(g.mfcc.shape, (std::vector<size_t>{g.audio.samples.size() / 533 + 1, 13})) << name;
    ASSERT_EQ(ours.size(), g.mfcc.data.size()) << name;
    double d = 0;
    for (size_t i = 0; i < ours.size(); ++i) d = std::max(d, std::abs(ours[i] - g.mfcc.data[i]));
    EXPECT_LT(d, 1e-3) << name;
    worst = std::max(worst, d);
    std::printf("%-8s global-floor MFCC max |diff| vs torchaudio: %.3g\n", name, d);
  }
  RecordProperty("max_abs_diff_global_floor", std::to_string(worst));
}

TEST(MfccParity, LogMelMatchesTorchaudioAboveTheFloor) {
  for (const char* name : kSignals) {
    const Golden g = load_golden(name);
    const std::vector<float> ours = compute_log_mel(g.audio, parity_config(false));
    ASSERT_EQ(ours.size(), g.logmel.data.size()) << name;
    double d = 0;
    for (size_t i = 0; i < ours.size(); ++i)
      if (g.logmel.data[i] >= g.floor_db) d = std::max(d, std::abs(ours[i] - g.logmel.data[i]));
    EXPECT_LT(d, 1e-3) << name;
  }
}

TEST(MfccParity, CausalFloorMatchesTorchaudioWhereNoFloorIsActive) {
  double worst = 0;
  for (const char* name : kSignals) {
    const Golden g = load_golden(name);
    const std::vector<float> ours = compute_mfcc(g.audio, parity_config(true));
    ASSERT_EQ(ours.size(), g.mfcc.data.size()) << name;
    double running = -1e300, d = 0;
    size_t compared = 0;
    for (size_t r = 0; r < g.logmel.rows(); ++r) {
      bool clean = true;
      for (size_t m = 0; m < 26; ++m) running = std::max(running, g.logmel.at(r, m));
      for (size_t m = 0; m < 26; ++m) clean &= g.logmel.at(r, m) >= std::max(running - 80, g.floor_db);
      if (!clean) continue;
      ++compared;
      for (size_t k = 0; k < 13; ++k) d = std::max(d, std::abs(ours[r * 13 + k] - g.mfcc.at(r, k)));
    }
    if (std::string(name) == "speech" || std::string(name) == "noise") {
      EXPECT_GT(compared, g.logmel.rows() / 2) << name;
    }
    EXPECT_LT(d, 1e-3) << name;
    worst = std::max(worst, d);
    std::printf("%-8s causal-floor MFCC max |diff| on %zu/%zu floor-free frames: %.3g\n", name, compared, g.logmel.rows(), d);
  }
  RecordProperty("max_abs_diff_causal_floor", std::to_string(worst));
}

TEST(MfccParity, CausalFloorEqualsGlobalFloorOnceTheClipMaximumIsReached) {
  for (const char* name : kSignals) {
    const Golden g = load_golden(name);
    const std::vector<float> ours = compute_mfcc(g.audio, parity_config(true));
    size_t peak = 0;  // first value equal to the whole clip's maximum dB mel value
    for (size_t i = 0; i < g.logmel.data.size(); ++i)
      if (g.logmel.data[i] > g.logmel.data[peak]) peak = i;
    const size_t peak_row = peak / 26;
    double d = 0;
    for (size_t i = peak_row * 13; i < ours.size(); ++i) d = std::max(d, std::abs(ours[i] - g.mfcc.data[i]));
    EXPECT_LT(d, 1e-3) << name << " from frame " << peak_row;
  }
}

TEST(MfccParity, DigitalSilenceClampsToAmin) {
  // Every mel power is 0 -> clamped to 1e-10 -> -100 dB: c0 = -100 * 26 / sqrt(26), rest 0.
  const Audio a{16000, std::vector<float>(8000, 0.0f)};
  for (bool causal : {true, false}) {
    const std::vector<float> m = compute_mfcc(a, parity_config(causal));
    ASSERT_EQ(m.size(), 16u * 13);
    for (size_t r = 0; r < 16; ++r) {
      EXPECT_NEAR(m[r * 13], -100.0 * std::sqrt(26.0), 1e-3);
      for (size_t k = 1; k < 13; ++k) EXPECT_NEAR(m[r * 13 + k], 0.0, 1e-3);
    }
  }
}

TEST(MfccParity, ShortAndOddLengthsMatchNaiveReference) {
  MfccConfig cfg;
  cfg.hop_samples = 37;
  for (size_t n : {size_t{1}, size_t{2}, size_t{50}, size_t{150}, size_t{201}, size_t{444}, size_t{1000}}) {
    const Audio a = noise(n, 16000, static_cast<unsigned>(n));
    const std::vector<float> ours = compute_mfcc(a, cfg);
    const std::vector<double> ref = naive_mfcc(a.samples, 37);
    ASSERT_EQ(ours.size(), ref.size()) << n;
    for (size_t i = 0; i < ours.size(); ++i) ASSERT_NEAR(ours[i], ref[i], 1e-3) << "n=" << n << " at " << i;
  }
  EXPECT_TRUE(compute_mfcc(Audio{16000, {}}, cfg).empty());
}

// ------------------------------------------------------------------------ framing

TEST(MfccFraming, FrameCountRuleMatchesTorchaudio) {
  const MfccConfig fixed = parity_config(true);
  MfccConfig exact;
  for (int64_t n : {1, 2, 200, 532, 533, 534, 1066, 15990, 16000, 44555, 96000}) {
    EXPECT_EQ(fixed.NumFrames(n), 1 + n / 533) << n;
    int64_t count = 0;  // brute force: centres round(k * 16000 / 30) <= n
    while (std::llround(static_cast<double>(count) * 16000.0 / 30.0) <= n) ++count;
    EXPECT_EQ(exact.NumFrames(n), count) << n;
  }
  EXPECT_EQ(exact.NumFrames(0), 0);
}

TEST(MfccFraming, ExactThirtyFpsOverTenMinutes) {
  const MfccConfig cfg;
  const int64_t n = 10 * 60 * 16000;
  for (int64_t k = 0; k <= 18000; ++k) ASSERT_EQ(cfg.FrameCentre(k), std::llround(static_cast<double>(k) * 16000.0 / 30.0)) << k;
  EXPECT_EQ(cfg.NumFrames(n), 18001);
  EXPECT_EQ(cfg.FrameCentre(1800), 960000);                 // one minute is exactly 1800 frames
  EXPECT_EQ(parity_config(true).FrameCentre(1800), 959400);  // a 533 hop is 600 samples behind

  // Stream 10 minutes through the extractor in 160-sample chunks, dropping frames as they
  // come: memory stays bounded and frame k really is centred on FrameCentre(k).
  const Audio a = noise(static_cast<size_t>(n), 16000, 42);
  MfccExtractor ex(cfg, MfccExtractor::Output::kLogMel);
  std::vector<std::vector<float>> kept;
  size_t max_buffered = 0;
  for (size_t pos = 0; pos < a.samples.size(); pos += 160) {
    ex.AcceptWaveform(16000, a.samples.data() + pos, 160);
    for (int64_t i = ex.FirstAvailableFrame(); i < ex.NumFramesReady(); ++i)
      if (i % 997 == 5) kept.emplace_back(ex.Frame(i), ex.Frame(i) + 26);
    ex.PopFrames(ex.NumFramesReady() - ex.FirstAvailableFrame());
    max_buffered = std::max(max_buffered, ex.BufferedSamples());
  }
  ex.InputFinished();
  EXPECT_EQ(ex.NumFramesReady(), 18001);
  EXPECT_LT(max_buffered, 20000u);
  ASSERT_EQ(kept.size(), 19u);
  MfccConfig slice_cfg;
  slice_cfg.hop_samples = 200;
  for (size_t j = 0; j < kept.size(); ++j) {
    const int64_t c = std::llround(static_cast<double>(997 * j + 5) * 16000.0 / 30.0);
    // Frame 1 of a slice starting 200 samples before c is centred on c with no padding.
    const Audio slice{16000, std::vector<float>(a.samples.begin() + (c - 200), a.samples.begin() + (c + 600))};
    const std::vector<float> ref = compute_log_mel(slice, slice_cfg);
    for (int m = 0; m < 26; ++m) ASSERT_EQ(kept[j][m], ref[26 + m]) << j;
  }
}

TEST(MfccStreaming, LookAheadIsHalfAWindow) {
  const Audio a = noise(20000, 16000, 5);
  const MfccConfig cfg;
  EXPECT_EQ(cfg.LookAhead(), 200);
  for (int64_t k : {1, 3, 10}) {
    MfccExtractor ex(cfg);
    const int64_t c = cfg.FrameCentre(k);
    ex.AcceptWaveform(16000, a.samples.data(), static_cast<size_t>(c + 199));
    EXPECT_EQ(ex.NumFramesReady(), k) << k;
    ex.AcceptWaveform(16000, a.samples.data() + c + 199, 1);
    EXPECT_EQ(ex.NumFramesReady(), k + 1) << k;
  }
  MfccExtractor ex(cfg);  // frame 0 also reads sample 200 (the reflection of sample -200)
  ex.AcceptWaveform(16000, a.samples.data(), 200);
  EXPECT_EQ(ex.NumFramesReady(), 0);
  ex.AcceptWaveform(16000, a.samples.data() + 200, 1);
  EXPECT_EQ(ex.NumFramesReady(), 1);
}

TEST(MfccStreaming, ChunkedFeedingEqualsWholeFeeding) {
  const Golden g = load_golden("speech");
  const Audio at44{44100, resample(g.audio.samples, 16000, 44100)};
  for (const Audio* a : {&g.audio, &at44}) {
    for (bool exact : {true, false}) {
      MfccConfig cfg;
      if (!exact) cfg.hop_samples = 533;
      const std::vector<float> whole = compute_mfcc(*a, cfg);
      EXPECT_EQ(static_cast<int64_t>(whole.size()), 13 * cfg.NumFrames(static_cast<int64_t>(g.audio.samples.size())));
      for (size_t chunk : {size_t{1}, size_t{160}, size_t{4096}, size_t{0}}) {
        const std::vector<float> parts = run_chunked(*a, cfg, chunk, static_cast<unsigned>(chunk + 9));
        ASSERT_EQ(parts.size(), whole.size()) << a->sample_rate << " chunk " << chunk;
        for (size_t i = 0; i < whole.size(); ++i) ASSERT_EQ(parts[i], whole[i]) << a->sample_rate << " chunk " << chunk << " at " << i;
      }
    }
  }
}

void benchmark_guard(const void* p) { asm volatile("" : : "g"(p) : "memory"); }

TEST(MfccStreaming, SteadyStateStreamingDoesNotAllocate) {
  // After warm-up, 10 ms chunks with frames popped as they come: the per-frame path, the
  // sample buffer and the frame store reuse their memory.
  const Audio a = noise(16000 * 20, 16000, 8);
  MfccExtractor ex{MfccConfig{}};
  auto feed = [&](size_t from, size_t to) {
    for (size_t pos = from; pos < to; pos += 160) {
      ex.AcceptWaveform(16000, a.samples.data() + pos, 160);
      ex.PopFrames(ex.NumFramesReady() - ex.FirstAvailableFrame());
    }
  };
  feed(0, 16000 * 5);
  g_allocs = 0;
  g_count_allocs = true;  // the counter itself works
  { std::vector<float> probe(10); benchmark_guard(probe.data()); }
  g_count_allocs = false;
  ASSERT_EQ(g_allocs.load(), 1);
  const int64_t before = ex.NumFramesReady();
  g_allocs = 0;
  g_count_allocs = true;
  feed(16000 * 5, 16000 * 20);
  g_count_allocs = false;
  EXPECT_EQ(g_allocs.load(), 0);
  EXPECT_EQ(ex.NumFramesReady() - before, 450);  // 15 s at 30 fps
}

// Popping one frame at a time while audio keeps arriving (what a stream does) keeps every
// remaining frame intact across the bulk erases.
TEST(MfccStreaming, PoppingOneByOneKeepsFrames) {
  const Audio a = noise(16000 * 12, 16000, 5);
  const std::vector<float> whole = compute_mfcc(a, MfccConfig{});
  MfccExtractor ex{MfccConfig{}};
  const size_t chunk = 1234;
  int64_t next = 0;
  for (size_t at = 0;; at += chunk) {
    const bool end = at >= a.samples.size();
    if (end)
      ex.InputFinished();
    else
      ex.AcceptWaveform(16000, a.samples.data() + at, std::min(chunk, a.samples.size() - at));
    // Pop all but the last few frames, one by one, checking each before it goes.
    while (ex.NumFramesReady() - next > 3 || (end && ex.NumFramesReady() > next)) {
      ASSERT_EQ(ex.FirstAvailableFrame(), next);
      for (int j = 0; j < 13; ++j) ASSERT_EQ(ex.Frame(next)[j], whole[size_t(next) * 13 + j]) << next;
      ex.PopFrames(1);
      ++next;
    }
    if (end) break;
  }
  EXPECT_EQ(next * 13, static_cast<int64_t>(whole.size()));
}

TEST(MfccStreaming, ResetAndPopBehave) {
  const Audio a = noise(16000, 16000, 11);
  const std::vector<float> whole = compute_mfcc(a, MfccConfig{});
  MfccExtractor ex{MfccConfig{}};
  ex.AcceptWaveform(16000, a.samples.data(), 7000);
  ex.Reset();
  EXPECT_EQ(ex.NumFramesReady(), 0);
  ex.AcceptWaveform(16000, a.samples.data(), a.samples.size());
  ex.InputFinished();
  ASSERT_EQ(ex.NumFramesReady() * 13, static_cast<int64_t>(whole.size()));
  ex.PopFrames(10);
  EXPECT_EQ(ex.FirstAvailableFrame(), 10);
  EXPECT_EQ(ex.Frame(10)[4], whole[10 * 13 + 4]);
  EXPECT_THROW(ex.Frame(9), Error);
  EXPECT_THROW(ex.Frame(ex.NumFramesReady()), Error);
  EXPECT_THROW(ex.PopFrames(1000), Error);
  const float x = 0.1f;
  EXPECT_THROW(ex.AcceptWaveform(16000, &x, 1), Error);  // after InputFinished
  MfccExtractor ey{MfccConfig{}};
  ey.AcceptWaveform(44100, &x, 1);
  EXPECT_THROW(ey.AcceptWaveform(48000, &x, 1), Error);  // rate change
  const float nan = std::nanf("");
  MfccExtractor ez{MfccConfig{}};
  EXPECT_THROW(ez.AcceptWaveform(16000, &nan, 1), Error);
}

// ------------------------------------------------------------------------ config

TEST(MfccConfigTest, DefaultsJsonAndValidation) {
  const MfccConfig d;
  EXPECT_EQ(d.sample_rate, 16000);
  EXPECT_EQ(d.n_mfcc, 13);
  EXPECT_EQ(d.n_mels, 26);
  EXPECT_EQ(d.n_fft, 400);
  EXPECT_EQ(d.win_length, 400);
  EXPECT_EQ(d.fps, 30);
  EXPECT_EQ(d.hop_samples, 0);
  EXPECT_EQ(d.f_max, 8000.0);
  EXPECT_EQ(d.top_db, 80.0);
  EXPECT_TRUE(d.causal_floor);
  MfccConfig c;
  c.hop_samples = 533;
  c.causal_floor = false;
  c.top_db = 60.5;
  const nlohmann::json j = c;
  EXPECT_EQ(j.at("hop_samples"), 533);
  EXPECT_EQ(j.get<MfccConfig>(), c);
  EXPECT_EQ(nlohmann::json::object().get<MfccConfig>(), d);  // missing keys -> defaults

  auto expect_field_error = [](const nlohmann::json& bad, const std::string& field) {
    try {
      (void)bad.get<MfccConfig>();
      ADD_FAILURE() << bad.dump();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("MfccConfig." + field), std::string::npos) << e.what();
    }
  };
  expect_field_error({{"n_mfcc", 40}}, "n_mfcc");  // more than n_mels
  expect_field_error({{"n_mels", "26"}}, "n_mels");
  expect_field_error({{"hop_sample", 533}}, "hop_sample");
  expect_field_error({{"win_length", 401}}, "win_length");
  expect_field_error({{"f_max", 9000.0}}, "f_max");
  expect_field_error({{"causal_floor", 1}}, "causal_floor");
  expect_field_error({{"fps", 0}}, "fps");
  MfccConfig neg;
  neg.hop_samples = -1;
  EXPECT_THROW(neg.Validate(), Error);
  EXPECT_THROW(MfccExtractor{neg}, Error);
}

// ------------------------------------------------------------------------ CLI

TEST(FeaturesAudioCli, WritesNpyMatchingTorchaudioAndFailsCleanly) {
  const fs::path d = temp_dir();
  const fs::path out = d / "speech.npy";
  const std::string cli = TG_CLI_PATH;
  const std::string wav = (kData / "speech_16k.wav").string();
  ASSERT_EQ(run(cli + " features audio " + wav + " --out " + out.string() + " --hop-samples 533 --global-floor > " +
                (d / "stdout.txt").string()), 0);
  const NpyArray got = read_npy(out);
  const NpyArray want = read_npy(kData / "speech_mfcc.npy");
  ASSERT_EQ(got.shape, want.shape);
  for (size_t i = 0; i < got.data.size(); ++i) ASSERT_NEAR(got.data[i], want.data[i], 1e-3) << i;
  const std::string said = read_file(d / "stdout.txt");
  EXPECT_NE(said.find("84 frames"), std::string::npos) << said;
  EXPECT_NE(said.find("2.785 s"), std::string::npos) << said;

  // Default: exact 30 fps framing, causal floor — same as the library.
  ASSERT_EQ(run(cli + " features audio " + wav + " -o " + out.string() + " > /dev/null"), 0);
  const NpyArray def = read_npy(out);
  const std::vector<float> lib = compute_mfcc(read_audio(wav), MfccConfig{});
  ASSERT_EQ(def.data.size(), lib.size());
  for (size_t i = 0; i < lib.size(); ++i) ASSERT_EQ(def.data[i], lib[i]) << i;

  write_file_atomic(d / "bad.wav", std::string("RIFF....WAVEjunk"));
  const fs::path err = d / "stderr.txt";
  EXPECT_EQ(run(cli + " features audio " + (d / "bad.wav").string() + " --out " + (d / "x.npy").string() + " 2> " + err.string()), 1);
  const std::string msg = read_file(err);
  EXPECT_NE(msg.find((d / "bad.wav").string()), std::string::npos) << msg;
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << msg;
  EXPECT_FALSE(fs::exists(d / "x.npy"));
}
