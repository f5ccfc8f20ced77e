// MFCC features as the TransGesture paper computes them: torchaudio 0.13's
//   torchaudio.transforms.MFCC(sample_rate=16000, n_mfcc=13,
//       melkwargs={"n_fft": 400, "win_length": 400, "hop_length": H, "n_mels": 26})
// i.e. periodic Hann window (win_length samples, centred in n_fft), center=True with reflect
// padding of n_fft/2, power spectrogram |X|^2 (no normalisation), HTK mel filters without norm
// on bins linspace(0, sr/2, n_fft/2+1), 10*log10(max(mel, 1e-10)), an 80 dB top_db floor,
// DCT-II with ortho norm.
//
// Two deliberate differences from torchaudio (see docs/audio.md):
//  1. Exact fps framing (hop_samples == 0): frame k is centred on sample round(k * sr / fps)
//     (16000/30 is not an integer; a fixed hop of 533 drifts ~1 frame per minute from 30 fps
//     motion). hop_samples > 0 gives torchaudio's fixed hop (centre k * hop), used for parity.
//  2. Causal floor (causal_floor == true): the floor is (running max of the dB mel values of
//     all frames so far, including this one) - top_db, instead of the whole clip's max, so a
//     live stream and the offline extractor agree exactly. With causal_floor == false the
//     streaming extractor applies no floor, and compute_mfcc applies torchaudio's whole-clip
//     floor (bit-for-bit torchaudio semantics, offline only).
//
// Frame count: with N samples, frames are those k whose centre c_k <= N + 2*(n_fft/2) - n_fft
// (= N for even n_fft): exactly torchaudio's 1 + N // hop for a fixed hop. Samples outside
// [0, N) are reflected about the first/last sample (torchaudio's reflect padding); for
// inputs shorter than n_fft/2 + 1 (where torch refuses) the reflection repeats. N = 0 gives no
// frames.
//
// Streaming: look-ahead is half a window — frame k becomes ready once the samples up to
// c_k + n_fft/2 - 1 (199 samples past the centre at 16 kHz: 200 samples, 12.5 ms) have arrived,
// plus libsoxr's delay when the input is not at sample_rate. (Frame 0 also reads sample
// n_fft/2 through the reflection of sample -n_fft/2, so it needs 201 samples.) Frames whose window reaches past
// the end of the input are computed when InputFinished() says where the end is. After
// warm-up, streaming with PopFrames allocates nothing (tested) and buffers ~one window + 16 Ki
// samples.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "transgesture/audio.hpp"

namespace transgesture {

struct MfccConfig {
  int sample_rate = 16000;  // features are computed at this rate (input is resampled to it)
  int n_mfcc = 13;
  int n_mels = 26;
  int n_fft = 400;
  int win_length = 400;
  int fps = 30;             // frame rate of exact framing (hop_samples == 0)
  int hop_samples = 0;      // > 0: fixed hop (torchaudio parity); 0: exact fps framing
  double f_min = 0.0;
  double f_max = 8000.0;
  double top_db = 80.0;     // floor depth below the (running) maximum, dB
  bool causal_floor = true;

  // Throws Error naming the first invalid field.
  void Validate() const;
  // Sample index (at sample_rate) on which frame k is centred.
  int64_t FrameCentre(int64_t k) const;
  // Number of frames for n_samples samples (the offline / after-InputFinished count).
  int64_t NumFrames(int64_t n_samples) const;
  // Samples needed past a frame's centre before it can be computed (200 at the defaults).
  int LookAhead() const { return n_fft - n_fft / 2; }
  bool operator==(const MfccConfig&) const = default;
};

// Streaming extractor (kaldi-native-fbank style). Frames are numbered globally from 0;
// PopFrames drops the oldest so memory stays bounded on an endless stream.
class MfccExtractor {
 public:
  enum class Output { kMfcc, kLogMel };  // kLogMel: the n_mels dB values before any floor
  explicit MfccExtractor(const MfccConfig& config, Output output = Output::kMfcc);
  ~MfccExtractor();
  MfccExtractor(const MfccExtractor&) = delete;
  MfccExtractor& operator=(const MfccExtractor&) = delete;

  // Any positive rate; the first call fixes it (resampled with Resampler if it differs from
  // config.sample_rate). Throws Error on a rate change, NaN/Inf or input after InputFinished.
  void AcceptWaveform(int sample_rate, const float* samples, size_t n);
  void InputFinished();
  void Reset();  // back to the freshly constructed state

  int64_t NumFramesReady() const { return frames_first_ + num_rows(); }  // counts popped frames
  int64_t FirstAvailableFrame() const { return frames_first_; }
  // Pointer to Dim() floats of frame i, valid until the next non-const call.
  // Throws Error unless FirstAvailableFrame() <= i < NumFramesReady().
  const float* Frame(int64_t i) const;
  void PopFrames(int64_t n);  // drops the n oldest available frames
  int Dim() const { return output_ == Output::kMfcc ? config_.n_mfcc : config_.n_mels; }
  bool IsFinished() const { return finished_; }
  int64_t NumSamples() const { return total_; }  // samples seen so far at config.sample_rate
  size_t BufferedSamples() const { return buf_.size(); }  // bounded: about one window + 16 Ki
  const MfccConfig& Config() const { return config_; }

 private:
  struct Core;
  static Core& core(const MfccConfig& c);  // this thread's, shared by its extractors
  int64_t num_rows() const { return static_cast<int64_t>(frames_.size() / static_cast<size_t>(Dim())) - popped_rows_; }
  void append_samples(const float* s, size_t n);
  void compute_ready_frames();
  void compute_frame(int64_t centre);
  void compact();

  MfccConfig config_;
  Output output_;
  std::unique_ptr<Resampler> resampler_;
  int input_rate_ = 0;
  std::vector<float> resampled_;
  std::vector<float> buf_;   // samples [buf_start_, buf_start_ + buf_.size())
  int64_t buf_start_ = 0;
  int64_t total_ = 0;
  int64_t next_frame_ = 0;
  bool finished_ = false;
  double running_max_db_;
  std::vector<float> frames_;  // rows: popped_rows_ popped ones, then the available ones
  int64_t frames_first_ = 0;
  int64_t popped_rows_ = 0;    // erased in bulk, so popping one frame per step stays O(1)
};

// Offline MFCC: the streaming extractor run to the end. Row-major [frames, n_mfcc].
// Any input rate (resampled to config.sample_rate). With causal_floor == false the
// whole-clip floor of torchaudio is applied.
std::vector<float> compute_mfcc(const Audio& audio, const MfccConfig& config);

// Offline dB mel spectrogram before any floor, row-major [frames, n_mels].
std::vector<float> compute_log_mel(const Audio& audio, const MfccConfig& config);

// Applies a floor and the ortho DCT-II to dB mel rows: [rows, n_mels] -> [rows, n_mfcc].
std::vector<float> mfcc_from_log_mel(const std::vector<float>& log_mel, const MfccConfig& config, double floor_db);

}  // namespace transgesture
