#include <gtest/gtest.h>
#include <sndfile.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <limits>
#include <random>

#include "transgesture/audio.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {
const double kPi = 3.14159265358979323846;

fs::path temp_dir() {
  fs::path d = transgesture::test::scratch_root("tg_audio");
  fs::create_directories(d);
  return d;
}

// Writes interleaved float frames with libsndfile in any format (independent of our writer).
void write_sf(const fs::path& p, int format, int rate, int channels, const std::vector<float>& interleaved) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = channels;
  info.format = format;
  SNDFILE* s = sf_open(p.c_str(), SFM_WRITE, &info);
  ASSERT_NE(s, nullptr) << sf_strerror(nullptr);
  sf_command(s, SFC_SET_CLIPPING, nullptr, SF_TRUE);
  ASSERT_EQ(sf_writef_float(s, interleaved.data(), static_cast<sf_count_t>(interleaved.size() / channels)),
            static_cast<sf_count_t>(interleaved.size() / channels));
  sf_close(s);
}

std::vector<float> tone(double hz, int rate, size_t n, double amp = 0.5) {
  std::vector<float> x(n);
  for (size_t i = 0; i < n; ++i) x[i] = static_cast<float>(amp * std::sin(2 * kPi * hz * static_cast<double>(i) / rate));
  return x;
}

// Magnitude of the DFT of x[from, from+len) at frequency hz (Goertzel-free direct sum).
double dft_mag(const std::vector<float>& x, size_t from, size_t len, double hz, int rate) {
  std::complex<double> s = 0;
  for (size_t i = 0; i < len; ++i) s += static_cast<double>(x[from + i]) * std::polar(1.0, -2 * kPi * hz * static_cast<double>(i) / rate);
  return std::abs(s) * 2.0 / static_cast<double>(len);
}

void expect_error_naming(const fs::path& p, const std::string& what_part) {
  try {
    read_audio(p);
    ADD_FAILURE() << "no error for " << p;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what_part), std::string::npos) << msg;
  }
}
}  // namespace

TEST(AudioIo, WavRoundTripIsBitExactFor16BitValues) {
  Audio a;
  a.sample_rate = 22050;
  for (int i = -300; i < 300; ++i) a.samples.push_back(static_cast<float>(i * 97) / 32768.0f);
  a.samples.push_back(-1.0f);
  const fs::path p = temp_dir() / "rt.wav";
  write_wav(p, a);
  const Audio b = read_audio(p);
  EXPECT_EQ(b.sample_rate, 22050);
  ASSERT_EQ(b.samples.size(), a.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i) EXPECT_EQ(b.samples[i], a.samples[i]) << i;
  EXPECT_NEAR(b.Duration(), 601.0 / 22050, 1e-12);
}

TEST(AudioIo, WriteClipsOutOfRangeSamples) {
  Audio a{8000, {2.0f, -3.0f, 0.25f}};
  const fs::path p = temp_dir() / "clip.wav";
  write_wav(p, a);
  const Audio b = read_audio(p);
  ASSERT_EQ(b.samples.size(), 3u);
  EXPECT_EQ(b.samples[0], 32767.0f / 32768.0f);
  EXPECT_EQ(b.samples[1], -1.0f);
  EXPECT_EQ(b.samples[2], 0.25f);
}

TEST(AudioIo, WriteIsAtomicAndNamesTheFile) {
  const fs::path p = temp_dir() / "no_such_dir" / "x.wav";
  try {
    write_wav(p, Audio{16000, {0.1f}});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(p));
}

TEST(AudioIo, ReadsManyFormatsAndAveragesChannels) {
  // Stereo: left 0.5, right -0.25 -> mono 0.125, exactly representable in every PCM depth here.
  std::vector<float> stereo;
  for (int i = 0; i < 1000; ++i) {
    stereo.push_back(0.5f);
    stereo.push_back(-0.25f);
  }
  struct Case { const char* name; int format; int rate; double tol; };
  const Case cases[] = {
      {"u8.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_U8, 8000, 0.0},
      {"s16.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_16, 44100, 0.0},
      {"s24.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_24, 48000, 0.0},
      {"s32.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_32, 22050, 0.0},
      {"f32.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 16000, 0.0},
      {"f64.wav", SF_FORMAT_WAV | SF_FORMAT_DOUBLE, 11025, 0.0},
      {"s16.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 44100, 0.0},
      {"s24.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_24, 96000, 0.0},
  };
  for (const Case& c : cases) {
    const fs::path p = temp_dir() / c.name;
    write_sf(p, c.format, c.rate, 2, stereo);
    const Audio a = read_audio(p);
    EXPECT_EQ(a.sample_rate, c.rate) << c.name;
    ASSERT_EQ(a.samples.size(), 1000u) << c.name;
    for (float s : a.samples) ASSERT_NEAR(s, 0.125f, c.tol) << c.name;
  }
}

TEST(AudioIo, ReadsOggVorbis) {
  const std::vector<float> x = tone(1000, 44100, 44100);
  const fs::path p = temp_dir() / "t.ogg";
  write_sf(p, SF_FORMAT_OGG | SF_FORMAT_VORBIS, 44100, 1, x);
  const Audio a = read_audio(p);
  EXPECT_EQ(a.sample_rate, 44100);
  ASSERT_EQ(a.samples.size(), x.size());
  // Lossy, but the tone must survive at its frequency and level.
  EXPECT_NEAR(dft_mag(a.samples, 11025, 22050, 1000, 44100), 0.5, 0.05);
  EXPECT_LT(dft_mag(a.samples, 11025, 22050, 1500, 44100), 0.01);
}

TEST(AudioIo, BadInputsGiveErrorsNamingTheFile) {
  const fs::path d = temp_dir();
  expect_error_naming(d / "missing.wav", "no such file");

  write_file_atomic(d / "empty.wav", std::string());
  expect_error_naming(d / "empty.wav", "empty");

  write_wav(d / "zero.wav", Audio{16000, {}});
  expect_error_naming(d / "zero.wav", "zero samples");

  write_file_atomic(d / "text.wav", std::string("this is a text file, not audio at all, sorry\n"));
  expect_error_naming(d / "text.wav", "not a readable audio file");

  const std::string good = encode_wav(Audio{16000, tone(440, 16000, 4000)});
  write_file_atomic(d / "head.wav", good.substr(0, 30));  // cut inside the fmt chunk
  expect_error_naming(d / "head.wav", "not a readable audio file");

  std::string corrupt = good;
  corrupt[20] = 0x55;  // audio format code: neither PCM nor float
  corrupt[21] = 0x7f;
  write_file_atomic(d / "corrupt.wav", corrupt);
  expect_error_naming(d / "corrupt.wav", "not a readable audio file");

  std::string zero_channels = good;
  zero_channels[22] = 0;
  zero_channels[23] = 0;
  write_file_atomic(d / "nochan.wav", zero_channels);
  expect_error_naming(d / "nochan.wav", "");

  write_file_atomic(d / "short.wav", good.substr(0, 44 + 1000));  // data chunk cut short
  expect_error_naming(d / "short.wav", "truncated");

  fs::create_directories(d / "dir.wav");
  expect_error_naming(d / "dir.wav", "directory");
}

TEST(AudioIo, NonFiniteSamplesAreRejected) {
  const fs::path d = temp_dir();
  std::vector<float> x(100, 0.1f);
  x[37] = std::numeric_limits<float>::quiet_NaN();
  write_sf(d / "nan.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 16000, 1, x);
  expect_error_naming(d / "nan.wav", "sample 37 is NaN or infinite");
  x[37] = 0.0f;
  x[99] = std::numeric_limits<float>::infinity();
  write_sf(d / "inf.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT, 16000, 1, x);
  expect_error_naming(d / "inf.wav", "sample 99 is NaN or infinite");
}

TEST(AudioIo, FuzzLikeGarbageNeverCrashes) {
  std::mt19937 rng(7);
  const std::string good = encode_wav(Audio{16000, tone(440, 16000, 2000)});
  for (int trial = 0; trial < 300; ++trial) {
    std::string b = good.substr(0, rng() % good.size());
    for (int k = 0; k < 4 && !b.empty(); ++k) b[rng() % b.size()] = static_cast<char>(rng());
    try {
      const Audio a = decode_audio(b, "garbage");
      EXPECT_GT(a.sample_rate, 0);
      EXPECT_FALSE(a.samples.empty());
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("garbage"), std::string::npos);
    }
  }
}

// ------------------------------------------------------------------------ resampling

TEST(Resample, SixteenKilohertzPassesThroughUntouched) {
  std::vector<float> x = tone(123.4, 16000, 5000);
  x[17] = 0.987654f;
  EXPECT_EQ(resample(x, 16000, 16000), x);
  Resampler r(16000, 16000);
  std::vector<float> out;
  r.Process(x.data(), 10, out);
  r.Process(x.data() + 10, x.size() - 10, out);
  r.Finish(out);
  EXPECT_EQ(out, x);
}

TEST(Resample, ToneKeepsFrequencyLevelAndLength) {
  for (int rate : {44100, 48000, 22050, 8000, 16000}) {
    const size_t n = static_cast<size_t>(rate) * 2;  // 2 s
    const std::vector<float> y = resample(tone(1000, rate, n), rate, 16000);
    EXPECT_EQ(y.size(), 32000u) << rate;
    ASSERT_GE(y.size(), 32000u);
    // Central second, away from the edges: energy at 1 kHz, none at 900 or 1100 Hz.
    EXPECT_NEAR(dft_mag(y, 8000, 16000, 1000, 16000), 0.5, 0.005) << rate;
    EXPECT_LT(dft_mag(y, 8000, 16000, 900, 16000), 1e-3) << rate;
    EXPECT_LT(dft_mag(y, 8000, 16000, 1100, 16000), 1e-3) << rate;
    // Zero crossings: 2 per period -> 2000 in one second.
    int crossings = 0;
    for (size_t i = 8001; i < 24000; ++i) crossings += (y[i - 1] < 0) != (y[i] < 0);
    EXPECT_NEAR(crossings, 2000, 1) << rate;
  }
}

TEST(Resample, OutputIsAlignedWithInput) {
  // A 1 kHz tone at 44.1 kHz resampled must be in phase with the same tone generated at 16 kHz.
  const std::vector<float> y = resample(tone(1000, 44100, 44100), 44100, 16000);
  const std::vector<float> ref = tone(1000, 16000, 16000);
  double max_err = 0;
  for (size_t i = 1000; i < 15000; ++i) max_err = std::max(max_err, std::abs(static_cast<double>(y[i]) - ref[i]));
  EXPECT_LT(max_err, 1e-3);
}

TEST(Resample, StreamingChunkingDoesNotChangeOutput) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<float> x(44100 + 77);
  for (float& v : x) v = u(rng);
  for (int rate : {44100, 48000, 8000}) {
    const std::vector<float> whole = resample(x, rate, 16000);
    for (size_t chunk : {size_t{1}, size_t{160}, size_t{4096}, size_t{0}}) {
      Resampler r(rate, 16000);
      std::vector<float> out;
      size_t pos = 0;
      while (pos < x.size()) {
        const size_t n = std::min(x.size() - pos, chunk ? chunk : 1 + rng() % 5000);
        r.Process(x.data() + pos, n, out);
        pos += n;
      }
      r.Finish(out);
      ASSERT_EQ(out.size(), whole.size()) << rate << " chunk " << chunk;
      for (size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], whole[i]) << rate << " chunk " << chunk << " at " << i;
      // reset() makes the resampler reusable with identical results.
      r.Reset();
      std::vector<float> again;
      r.Process(x.data(), x.size(), again);
      r.Finish(again);
      EXPECT_EQ(again, whole);
    }
  }
}

TEST(Resample, MisuseIsAnError) {
  EXPECT_THROW(Resampler(0, 16000), Error);
  EXPECT_THROW(Resampler(44100, -5), Error);
  Resampler r(44100, 16000);
  std::vector<float> out;
  r.Finish(out);
  const float x = 0.f;
  EXPECT_THROW(r.Process(&x, 1, out), Error);
  EXPECT_THROW(r.Finish(out), Error);
}
