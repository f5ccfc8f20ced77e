// Gestures from speech, offline and live, through one code path.
//
//   #include "transgesture/stream.hpp"
//   using namespace transgesture;
//   const Generator gen = Generator::Load("model.safetensors");   // immutable, thread-safe
//   Stream s = gen.CreateStream();                                 // one session
//   std::vector<double> bvh(gen.num_channels());
//   while (size_t n = read_pcm(buf)) {                             // any chunk size
//     s.AcceptWaveform(16000, buf, n);
//     s.Decode();                                                  // steps the network
//     while (s.GetFrames(1, bvh.data())) print_bvh_line(bvh);      // one BVH frame each
//   }
//   s.InputFinished();
//   s.Decode();                                                    // flushes the tail
//   while (s.GetFrames(1, bvh.data())) print_bvh_line(bvh);
//
// Many sessions: `gen.Step(streams, ws)` advances every stream that has a feature frame
// waiting by one frame, as one batched matrix product per layer (one stream = a batch of one).
//
// Pipeline per frame: MFCC (the model's MfccConfig, causal floor) -> standardise -> network
// from yhat_-1 = 0 -> raw output (normalised) -> de-normalise -> Savitzky-Golay (window 13,
// order 3 by default, look-ahead (window-1)/2 frames, scipy 'interp' tail at the end) ->
// exp maps -> Euler angles in each joint's channel order -> a full BVH frame on the model's
// skeleton; every other channel comes from the template pose (root rotations zero).
//
// Algorithmic latency = MFCC half window (200 samples = 12.5 ms at 16 kHz) + smoothing
// look-ahead ((window-1)/2 frames = 200 ms at window 13 and 30 fps; 0 with smoothing off):
// frame t >= (window-1)/2 is ready as soon as the sample centre(t + (window-1)/2) + 199 has
// arrived. (Frames 0..(window-1)/2 all wait for frame window-1: the first fit needs a whole
// window.)
//
// Steady-state streaming (AcceptWaveform, Decode/Step, GetFrames) allocates nothing once the
// first window has passed and the consumer keeps up with GetFrames.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "transgesture/bvh.hpp"
#include "transgesture/model_file.hpp"
#include "transgesture/savgol.hpp"

namespace transgesture {

// Weight storage of the inference kernels (accumulation is always fp32). int16 and int8 are
// symmetric per-row scaled. Raw outputs vs fp32 (tested, random 256-wide model, 90 frames):
// int16 < 1e-3 (the accurate 16-bit choice), fp16 < 3e-3, int8 < 5e-2.
enum class Precision { fp32, fp16, int16, int8 };
Precision parse_precision(const std::string& s);  // "fp32" | "fp16" | "int16" | "int8"
std::string to_string(Precision p);

struct GeneratorOptions {
  Precision precision = Precision::fp32;
  bool smoothing = true;
  SavgolConfig savgol;  // window 13, order 3
  void Validate() const;  // throws Error naming the bad field
};

namespace detail {
struct GeneratorImpl;
struct StreamBuffers;
struct BatchBuffers;
}  // namespace detail

class Stream;
class Generator;

// Scratch for Generator::Step on up to `capacity` streams at once (caller-owned, one per
// thread). Step never allocates.
class StepBatch {
 public:
  StepBatch(const Generator& gen, int capacity);
  ~StepBatch();
  StepBatch(StepBatch&&) noexcept;
  int capacity() const;
  detail::BatchBuffers& buffers() { return *buf_; }

 private:
  std::unique_ptr<detail::BatchBuffers> buf_;
};

class Generator {
 public:
  explicit Generator(ModelBundle bundle, const GeneratorOptions& options = {});
  static Generator Load(const std::filesystem::path& model, const GeneratorOptions& options = {});
  ~Generator();
  Generator(const Generator&);
  Generator(Generator&&) noexcept;

  Stream CreateStream() const;
  // Advances each stream with a feature frame waiting by one frame (batched, in chunks of
  // ws.capacity()), and flushes the smoothing tail of finished streams. Returns the number of
  // streams that produced a network step.
  int Step(std::span<Stream* const> streams, StepBatch& ws) const;

  const GeneratorOptions& options() const;
  const ModelBundle& model() const;
  const Skeleton& skeleton() const;
  const std::vector<int>& joint_indices() const;  // predicted joints, output order
  int num_channels() const;                       // BVH values per frame
  int output_dim() const;                         // network outputs per frame (3 x joints)
  double fps() const;
  // Samples at the MFCC rate that frame t needs past its centre, and frames of smoothing
  // look-ahead: the algorithmic latency is LookaheadSeconds().
  int SmoothingLookahead() const;
  double LookaheadSeconds() const;
  size_t WeightBytes() const;  // packed weights read per step

  const detail::GeneratorImpl& impl() const { return *impl_; }

 private:
  friend class Stream;
  static int StepImpl(const detail::GeneratorImpl& g, std::span<Stream* const> streams,
                      detail::BatchBuffers& b);
  std::shared_ptr<const detail::GeneratorImpl> impl_;
};

class Stream {
 public:
  ~Stream();
  Stream(Stream&&) noexcept;
  Stream& operator=(Stream&&) noexcept;

  // Any positive rate (resampled to the model's MFCC rate); the first call fixes it.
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
  // True once InputFinished was called and every frame has been produced.
  bool Done() const;
  // Takes up to max_frames frames: bvh [n, num_channels] (degrees / skeleton units), and
  // optionally raw [n, output_dim] (network output, normalised, before smoothing) and expmaps
  // [n, output_dim] (de-normalised, smoothed, radians). Returns n.
  size_t GetFrames(size_t max_frames, double* bvh, float* raw = nullptr,
                   double* expmaps = nullptr);

  // Feature frames waiting for a network step.
  int64_t PendingSteps() const;
  detail::StreamBuffers& buffers() { return *buf_; }

 private:
  friend class Generator;
  explicit Stream(std::shared_ptr<const detail::GeneratorImpl> g);
  std::shared_ptr<const detail::GeneratorImpl> gen_;
  std::unique_ptr<detail::StreamBuffers> buf_;
  std::unique_ptr<detail::BatchBuffers> solo_;  // batch of one for Decode()
};

}  // namespace transgesture
