// Voice-activity detection over the dB mel spectrogram (see vad.hpp, docs/audio.md).
#include "audio/vad.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "audio/words.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

void VadConfig::Validate() const {
  auto bad = [](const char* f, const char* what) { fail(std::string("VadConfig.") + f, what); };
  if (!(floor_percentile >= 0 && floor_percentile < 1)) bad("floor_percentile", "must be in [0, 1)");
  if (!(threshold_db > 0 && threshold_db < 100)) bad("threshold_db", "must be in (0, 100)");
  if (!(flatness_margin_db >= 0 && flatness_margin_db < 100)) bad("flatness_margin_db", "must be in [0, 100)");
  if (!(loud_db >= threshold_db && loud_db < 200)) bad("loud_db", "must be >= threshold_db and < 200");
  if (min_onset < 1 || min_onset > 1000) bad("min_onset", "must be in [1, 1000] frames");
  if (hangover < 0 || hangover > 1000) bad("hangover", "must be in [0, 1000] frames");
}

namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Energy (dB of the summed mel power) and flatness (mean dB − dB of the mean power, <= 0;
// 0 = flat) of one frame.
void frame_shape(const float* mel_db, int n_mels, double& energy_db, double& flatness_db) {
  double sum = 0, mean_db = 0;
  for (int b = 0; b < n_mels; ++b) sum += std::pow(10.0, mel_db[b] / 10.0), mean_db += mel_db[b];
  energy_db = 10.0 * std::log10(std::max(sum, 1e-30));
  flatness_db = mean_db / n_mels - 10.0 * std::log10(std::max(sum / n_mels, 1e-30));
}

// Candidates must last min_onset frames to start speech; within speech (the hangover) any
// candidate continues it; speech holds `hangover` frames after the last candidate.
std::vector<uint8_t> smooth(const std::vector<uint8_t>& cand, const VadConfig& v) {
  const size_t n = cand.size();
  std::vector<uint8_t> out(n, 0);
  size_t run = 0;
  for (size_t f = 0; f < n; ++f) {
    run = cand[f] ? run + 1 : 0;
    if (run == static_cast<size_t>(v.min_onset))
      std::fill(out.begin() + static_cast<std::ptrdiff_t>(f + 1 - run), out.begin() + static_cast<std::ptrdiff_t>(f + 1), 1);
    if (run >= static_cast<size_t>(v.min_onset) || (cand[f] && out[f])) {
      const size_t end = std::min(n, f + 1 + static_cast<size_t>(v.hangover));
      std::fill(out.begin() + static_cast<std::ptrdiff_t>(f), out.begin() + static_cast<std::ptrdiff_t>(end), 1);
    }
  }
  return out;
}

}  // namespace

std::vector<uint8_t> detect_speech_log_mel(const std::vector<float>& log_mel, int n_mels, const VadConfig& vad) {
  vad.Validate();
  if (n_mels < 1 || log_mel.size() % static_cast<size_t>(n_mels) != 0)
    fail("detect_speech", "log-mel size is not a multiple of n_mels");
  const size_t n = log_mel.size() / static_cast<size_t>(n_mels);
  std::vector<double> energy(n), flat(n);
  for (size_t f = 0; f < n; ++f) {
    frame_shape(log_mel.data() + f * static_cast<size_t>(n_mels), n_mels, energy[f], flat[f]);
    if (!std::isfinite(energy[f]) || !std::isfinite(flat[f]))
      fail("detect_speech", "frame " + std::to_string(f) + " is not finite");
  }
  const double floor_db = quantile(energy, vad.floor_percentile);
  // The noise's own spectral shape: the frames near the floor.
  std::vector<double> noise_flat;
  for (size_t f = 0; f < n; ++f)
    if (energy[f] <= floor_db + 3) noise_flat.push_back(flat[f]);
  const double noise_flatness = quantile(noise_flat, 0.5);
  std::vector<uint8_t> cand(n, 0);
  for (size_t f = 0; f < n; ++f) {
    const double above = energy[f] - floor_db;
    const bool shaped = flat[f] < noise_flatness - vad.flatness_margin_db;
    cand[f] = above >= vad.loud_db || (above >= vad.threshold_db && shaped);
  }
  return smooth(cand, vad);
}

std::vector<uint8_t> detect_speech(const Audio& audio, const MfccConfig& mfcc, const VadConfig& vad) {
  return detect_speech_log_mel(compute_log_mel(audio, mfcc), mfcc.n_mels, vad);
}

double speech_fraction(const std::vector<uint8_t>& speech, size_t begin, size_t end) {
  end = std::min(end, speech.size());
  if (begin >= end) return 0;
  size_t on = 0;
  for (size_t f = begin; f < end; ++f) on += speech[f] != 0;
  return static_cast<double>(on) / static_cast<double>(end - begin);
}

std::vector<uint8_t> find_speech_activity(const std::filesystem::path& dir, const std::string& stem, int64_t frames,
                                          double fps, std::string* source) {
  std::error_code ec;
  for (const auto& p : {dir / (stem + ".tsv"), dir / "tsv" / (stem + ".tsv")})
    if (std::filesystem::is_regular_file(p, ec)) {
      if (source) *source = p.string();
      return speech_from_words(read_word_tsv(p), frames, fps);
    }
  for (const auto& p : {dir / (stem + ".wav"), dir / "wav" / (stem + ".wav")})
    if (std::filesystem::is_regular_file(p, ec)) {
      if (source) *source = p.string();
      MfccConfig mfcc;
      mfcc.fps = static_cast<int>(std::lround(fps));
      if (std::abs(mfcc.fps - fps) > 1e-9) fail(p.string(), "the voice-activity detector needs an integer frame rate");
      std::vector<uint8_t> s = detect_speech(read_audio(p), mfcc);
      s.resize(static_cast<size_t>(frames), 0);
      return s;
    }
  return {};
}

}  // namespace transgesture
