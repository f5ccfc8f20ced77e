// transgesture: co-speech gestures (BVH) from speech audio, offline or live.
//
//   #include "transgesture/transgesture.hpp"
//   using namespace transgesture;
//
//   const Generator gen = Generator::Load("model.safetensors");  // immutable, share across threads
//   // Offline: a WAV file to a BVH file (the stream below, run to the end), at the frame rate
//   // of the capture the model was trained on (resampled from FrameRate()).
//   generate_file(gen, "speech.wav", "gesture.bvh");
//   // Live: feed audio in any chunk size, take BVH frames as they become ready.
//   Stream s = gen.CreateStream();
//   std::vector<double> frame(gen.NumChannels());
//   s.AcceptWaveform(16000, samples, n);   // float samples in [-1, 1], any rate
//   s.Decode();
//   while (s.GetFrames(1, frame.data())) { /* one BVH motion frame */ }
//   s.InputFinished();
//   s.Decode();                            // then take the tail the same way
//
// Many sessions: `gen.Step(streams, batch)` advances every stream that has a feature frame
// waiting by one frame, as one batched matrix product per layer (one stream = a batch of one).
//
// Pipeline per frame: MFCC (the model's settings, causal floor) -> standardise -> network
// from yhat_-1 = 0 -> de-normalise -> Savitzky-Golay (window 13, order 3 by default) -> exp
// maps -> Euler angles in each joint's channel order -> a full BVH frame on the model's
// skeleton; every other channel comes from the template pose (root rotations zero).
//
// Latency = MFCC half window (12.5 ms at 16 kHz) + smoothing look-ahead ((window-1)/2 frames,
// 200 ms at window 13 and 30 fps; 0 with smoothing off): LookaheadSeconds(). Frames 0 to
// (window-1)/2 all wait for frame window-1, since the first fit needs a whole window.
//
// Steady-state streaming (AcceptWaveform, Decode/Step, GetFrames) allocates nothing once the
// first window has passed and the consumer keeps up with GetFrames.
//
// Naming across the public headers: types and member functions CamelCase, free functions and
// data members snake_case. Every failure is a transgesture::Error (error.hpp).
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "transgesture/audio.hpp"
#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"
#include "transgesture/version.hpp"

namespace transgesture {

// Weight storage of the inference kernels (accumulation is always fp32). int16 and int8 are
// symmetric per-row scaled. Raw outputs vs fp32 (tested, random 256-wide model, 90 frames):
// int16 < 1e-3 (the accurate 16-bit choice), fp16 < 3e-3, int8 < 5e-2.
enum class Precision { fp32, fp16, int16, int8 };
Precision parse_precision(const std::string& s);  // "fp32" | "fp16" | "int16" | "int8"
std::string to_string(Precision p);

// The SIMD instruction set the kernels run on, the best of this CPU's, chosen when the
// program starts (Google Highway): "AVX3" (AVX-512), "AVX2", "SSE4", "NEON", "SVE", ...;
// "EMU128" is portable C++.
std::string simd_target();

struct GeneratorOptions {
  Precision precision = Precision::fp32;
  bool smoothing = true;     // Savitzky-Golay over the exp maps, as the GENEA baseline
  int smoothing_window = 13;  // odd; look-ahead (window-1)/2 frames
  int smoothing_order = 3;    // polynomial order, < window
  void Validate() const;      // throws Error naming the bad field
};

namespace detail {
struct GeneratorImpl;
struct StreamBuffers;
struct BatchBuffers;
struct Access;  // the library's own way in (tests, training); not part of the API
}  // namespace detail

class Stream;
class StepBatch;
class Generator;

// Per-session options of Generator::CreateStream: the latency dial.
struct StreamOptions {
  // Frames of smoothing look-ahead, 0..gen.SmoothingLookahead() (6 at window 13), or -1 for
  // that maximum (the centred filter). K below the maximum: frame t is the Savitzky-Golay fit
  // over frames t+K-window+1 .. t+K evaluated at t, so frame t is ready once frame t+K is
  // (K = 0: causal, a one-sided fit evaluated at the newest frame). Without smoothing only
  // -1 and 0 are valid (both: no smoothing).
  int lookahead = -1;
  // Threads of this stream's Decode(), 1 or 2. With 2, a worker thread created with the stream
  // runs the audio encoder while the caller runs the prediction network (they meet for the
  // joint network): the same frames, bitwise, in less time per frame on an otherwise idle
  // core, for the cost of that core (the worker spins ~1 ms after each frame before it sleeps).
  // generate() with 2 shares every product by rows with a worker (each core reads half the
  // weights): the same frames, bitwise. Generator::Step (many streams, batched) ignores it.
  int threads = 1;
  void Validate(const Generator& gen) const;  // throws Error naming the bad value
};

// The model, loaded once: immutable and safe to share between threads.
class Generator {
 public:
  static Generator Load(const std::filesystem::path& model, const GeneratorOptions& options = {});
  ~Generator();
  Generator(const Generator&);
  Generator(Generator&&) noexcept;

  Stream CreateStream(const StreamOptions& options = {}) const;
  // Advances each stream with a feature frame waiting by one frame (batched, in chunks of
  // batch.Capacity()), and flushes the smoothing tail of finished streams. Every stream must
  // come from this generator. Returns the number of streams that made a network step.
  int Step(std::span<Stream* const> streams, StepBatch& batch) const;

  const GeneratorOptions& Options() const;
  const Skeleton& GetSkeleton() const;               // the BVH hierarchy frames are written on
  const std::vector<int>& PredictedJoints() const;   // joint indices into GetSkeleton(), output order
  int NumChannels() const;                           // BVH values per frame
  int OutputDim() const;                             // network outputs per frame (3 x joints)
  double FrameRate() const;                          // frames per second (streams, raw outputs)
  // Frame rate of the motion capture the model was trained on (its first training take; the
  // model rate for files from before it was recorded): generate_file's default BVH rate.
  double CaptureFrameRate() const;
  int SampleRate() const;                            // rate of the features (input is resampled)
  // Samples past a frame's centre its features need, and frames of smoothing look-ahead; the
  // algorithmic latency in seconds is LookaheadSeconds().
  int FeatureLookahead() const;
  int SmoothingLookahead() const;
  double LookaheadSeconds() const;  // a stream's at the default look-ahead (the maximum)
  // The algorithmic latency of a stream made with StreamOptions::lookahead = lookahead (-1: the
  // maximum); Stream::LookaheadSeconds() is this. A value CreateStream refuses throws.
  double LookaheadSeconds(int lookahead) const;
  size_t WeightBytes() const;  // packed weights read per step

 private:
  friend class Stream;
  friend class StepBatch;
  friend struct detail::Access;
  explicit Generator(std::shared_ptr<const detail::GeneratorImpl> impl);
  std::shared_ptr<const detail::GeneratorImpl> impl_;
};

// Scratch for stepping up to `capacity` streams at once (caller-owned, one per thread).
// Step never allocates.
class StepBatch {
 public:
  StepBatch(const Generator& gen, int capacity);
  ~StepBatch();
  StepBatch(StepBatch&&) noexcept;
  int Capacity() const;

 private:
  friend class Generator;
  std::unique_ptr<detail::BatchBuffers> buf_;
};

// One session: audio in, BVH frames out (features, GRU states, smoothing).
class Stream {
 public:
  ~Stream();
  Stream(Stream&&) noexcept;
  Stream& operator=(Stream&&) noexcept;

  // Any positive rate (resampled to the model's rate); the first call fixes it.
  void AcceptWaveform(int sample_rate, const float* samples, size_t n);
  void InputFinished();
  // Runs the network (a batch of one) until no feature frame is waiting; flushes the tail
  // after InputFinished.
  void Decode();
  void Reset();

  // Frames produced so far (including those already taken) and the index of the next one
  // GetFrames returns.
  int64_t NumFramesReady() const;
  int64_t NextFrame() const;
  // True once InputFinished was called and every frame has been produced and taken.
  bool Done() const;
  // Takes up to max_frames frames: bvh [n, NumChannels()] (degrees / skeleton units), and
  // optionally raw [n, OutputDim()] (network output, normalised, before smoothing) and
  // expmaps [n, OutputDim()] (de-normalised, smoothed, radians). Returns n.
  size_t GetFrames(size_t max_frames, double* bvh, float* raw = nullptr,
                   double* expmaps = nullptr);
  // Feature frames waiting for a network step.
  int64_t PendingSteps() const;
  // This stream's smoothing look-ahead in frames (StreamOptions), and its algorithmic latency.
  int Lookahead() const;
  double LookaheadSeconds() const;

 private:
  friend class Generator;
  friend class StepBatch;
  friend struct detail::Access;
  Stream(std::shared_ptr<const detail::GeneratorImpl> g, int lookahead, int threads);
  std::shared_ptr<const detail::GeneratorImpl> gen_;
  std::unique_ptr<detail::StreamBuffers> buf_;
  std::unique_ptr<detail::BatchBuffers> solo_;  // batch of one for Decode()
};

// ---- Offline: the stream above fed a whole clip and run to the end, so these write exactly
// the frames a live stream would produce.

struct Generated {
  Motion motion;           // full BVH at the model's frame rate on the model's skeleton
                           // (output_motion() gives it at the capture rate)
  std::vector<float> raw;  // [frames, OutputDim()]: network output, normalised, unsmoothed
};

// `name` is used in error messages. Throws Error if the audio has no samples.
Generated generate(const Generator& gen, const Audio& audio, const std::string& name = "audio",
                   const StreamOptions& options = {});

// BVH frame rate of the files below: `fps` in (0, 1000], or kCaptureFps for the model's
// CaptureFrameRate(). Motion at another rate than the model's is resampled (every k-th frame
// for an integer ratio down, else slerp between neighbouring frames); FrameRate() gives the
// model rate itself.
inline constexpr double kCaptureFps = 0;
// `generated` (at the model rate) at `fps` (kCaptureFps: gen.CaptureFrameRate()); throws
// Error for a rate outside (0, 1000].
Motion output_motion(const Generator& gen, const Motion& generated, double fps = kCaptureFps);

// Reads `wav`, writes `out_bvh` at `fps` (and `raw_npy`, at the model rate, unless empty),
// atomically. Returns the frames of the BVH.
int generate_file(const Generator& gen, const std::filesystem::path& wav,
                  const std::filesystem::path& out_bvh, const std::filesystem::path& raw_npy = {},
                  double fps = kCaptureFps, const StreamOptions& options = {});

// Every *.wav (case-insensitive) of `in_dir`, in name order, to out_dir/<stem>.bvh at `fps`
// (and <stem>.npy with raw), on `threads` workers (0: one per core) with progress on stderr.
// A file that fails is reported and skipped; returns the number that failed (the first error
// message in `first_error`).
int generate_folder(const Generator& gen, const std::filesystem::path& in_dir,
                    const std::filesystem::path& out_dir, bool raw, int threads,
                    std::string* first_error = nullptr, double fps = kCaptureFps,
                    const StreamOptions& options = {});

}  // namespace transgesture
