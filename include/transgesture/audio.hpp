// Audio input/output: any file libsndfile reads (WAV, FLAC, OGG, ...), mixed to mono by
// averaging channels, checked for NaN/Inf; resampling with libsoxr (high quality).
#pragma once
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace transgesture {

struct Audio {
  int sample_rate = 0;
  std::vector<float> samples;  // mono, nominally in [-1, 1]
  double Duration() const { return sample_rate ? static_cast<double>(samples.size()) / sample_rate : 0.0; }
};

// Reads an audio file. Throws Error naming the file when it is missing, empty, has zero
// samples, is truncated or corrupt, is not audio, or holds NaN/Inf samples.
// Integer formats are scaled by libsndfile's default (16-bit: x / 32768).
Audio read_audio(const std::filesystem::path& path);

// Decodes an in-memory audio file; `name` is used in error messages (fuzzing, tests).
Audio decode_audio(const std::string& bytes, const std::string& name);

// Writes mono 16-bit PCM WAV atomically (samples are clipped to [-1, 1] and stored as
// round(x * 32768), so audio read from a 16-bit WAV round-trips bit for bit).
void write_wav(const std::filesystem::path& path, const Audio& audio);

// Encodes mono 16-bit PCM WAV into memory (what write_wav writes).
std::string encode_wav(const Audio& audio);

// Resamples a whole signal; rates equal → returned untouched.
std::vector<float> resample(const std::vector<float>& samples, int from_rate, int to_rate);

// Streaming resampler (libsoxr SOXR_HQ, one thread). Feeding a signal in any chunking gives the
// same output as feeding it whole. A rate equal to the target passes samples through.
// The whole output (after finish) has round(n * to / from) samples, aligned with the input
// (soxr removes its filter delay).
class Resampler {
 public:
  Resampler(int from_rate, int to_rate);
  ~Resampler();
  Resampler(const Resampler&) = delete;
  Resampler& operator=(const Resampler&) = delete;
  int FromRate() const { return from_; }
  int ToRate() const { return to_; }
  // Appends the output produced so far for `n` more input samples to `out`.
  void Process(const float* in, size_t n, std::vector<float>& out);
  // Flushes the filter's tail into `out`; no more input may follow until Reset().
  void Finish(std::vector<float>& out);
  void Reset();

 private:
  int from_, to_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace transgesture
