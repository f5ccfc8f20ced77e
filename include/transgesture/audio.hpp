// Audio input/output: any file libsndfile reads (WAV, FLAC, OGG, ...), mixed to mono by
// averaging channels, checked for NaN/Inf; resampling with libsoxr (high quality).
#pragma once
#include <cstddef>
#include <filesystem>
#include <memory>
#include <vector>

namespace transgesture {

struct Audio {
  int sample_rate = 0;
  std::vector<float> samples;  // mono, nominally in [-1, 1]
  double duration() const { return sample_rate ? static_cast<double>(samples.size()) / sample_rate : 0.0; }
};

// Reads an audio file. Throws Error naming the file when it is missing, empty, has zero
// samples, is truncated or corrupt, is not audio, or holds NaN/Inf samples.
Audio read_audio(const std::filesystem::path& path);

// Writes mono 16-bit PCM WAV atomically (samples are clipped to [-1, 1]).
void write_wav(const std::filesystem::path& path, const Audio& audio);

// Resamples a whole signal; rates equal → returned untouched.
std::vector<float> resample(const std::vector<float>& samples, int from_rate, int to_rate);

// Streaming resampler (libsoxr, high quality). Feeding a signal in any chunking gives the
// same output as feeding it whole. A rate equal to the target passes samples through.
class Resampler {
 public:
  Resampler(int from_rate, int to_rate);
  ~Resampler();
  Resampler(const Resampler&) = delete;
  Resampler& operator=(const Resampler&) = delete;
  int from_rate() const { return from_; }
  int to_rate() const { return to_; }
  // Appends the output produced so far for `n` more input samples to `out`.
  void process(const float* in, size_t n, std::vector<float>& out);
  // Flushes the filter's tail into `out`; no more input may follow until reset().
  void finish(std::vector<float>& out);
  void reset();

 private:
  int from_, to_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace transgesture
