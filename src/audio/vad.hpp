// Voice-activity detection on the audio front end's own frames (the dB mel spectrogram of
// mfcc.hpp, exact 30 fps framing): energy above the clip's noise floor, a spectral shape
// less flat than the noise's, and a hangover that bridges the short gaps inside speech.
// Also: speech activity from word timings (GENEA tsv, words.hpp). docs/audio.md.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "transgesture/audio.hpp"
#include "transgesture/mfcc.hpp"

namespace transgesture {

struct VadConfig {
  double floor_percentile = 0.1;  // noise floor: this quantile of the frame energies (dB)
  double threshold_db = 12;       // a frame may be speech this far above the floor ...
  double flatness_margin_db = 1;  // ... when its mel spectrum is this much less flat than the noise's,
  double loud_db = 24;            // or (any shape) this far above the floor
  int min_onset = 2;              // consecutive candidate frames needed to start speech (clicks)
  int hangover = 8;               // frames kept as speech after the last candidate (267 ms at 30 fps)
  void Validate() const;          // throws Error naming the bad field
};

// Per-frame speech activity (1 = speech) of a dB mel spectrogram [frames, n_mels].
std::vector<uint8_t> detect_speech_log_mel(const std::vector<float>& log_mel, int n_mels, const VadConfig& vad = {});
// The same on the front end's frames of `audio` (as many as compute_mfcc gives).
std::vector<uint8_t> detect_speech(const Audio& audio, const MfccConfig& mfcc, const VadConfig& vad = {});

// Fraction of 1s in [begin, end) of a per-frame activity (0 for an empty range).
double speech_fraction(const std::vector<uint8_t>& speech, size_t begin, size_t end);

// Speech activity of take `stem` from a folder: DIR/STEM.tsv or DIR/tsv/STEM.tsv (GENEA word
// timings), else DIR/STEM.wav or DIR/wav/STEM.wav (the VAD at the MFCC defaults), as `frames`
// frames at `fps` (cut or padded with silence). Empty when neither exists; `source` gets the
// file used.
std::vector<uint8_t> find_speech_activity(const std::filesystem::path& dir, const std::string& stem, int64_t frames,
                                          double fps, std::string* source = nullptr);

}  // namespace transgesture
