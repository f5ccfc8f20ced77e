// Offline generation = a Stream fed the whole clip and run to the end (one code path), except
// that the audio encoder runs over up to 256 frames at once (matrix products, not one
// matrix-vector product per frame); only the prediction and joint networks step per frame.
// With two threads, a worker encodes each batch while the caller steps the one before (the
// encoder's state goes on from batch to batch on the worker): the same frames, bitwise.
#include "transgesture/transgesture.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <mutex>
#include <optional>

#include "motion/motion_features.hpp"
#include "infer/impl.hpp"
#include "transgesture/error.hpp"
#include "util/npy.hpp"
#include "util/parallel.hpp"
#include "util/progress.hpp"

namespace fs = std::filesystem;

namespace transgesture {

namespace detail {

namespace {

// x [T, in] <- frames first .. first + T - 1 of s, standardised as the streaming step's
// gather does.
void gather(const GeneratorImpl& g, const StreamBuffers& sb, int64_t first, int T, float* x) {
  for (int t = 0; t < T; ++t) {
    const float* f = sb.mfcc.Frame(first + t);
    float* xt = x + size_t(t) * g.packed.enc.in;
    for (int c = 0; c < g.in; ++c) xt[c] = (f[c] - g.in_mean[c]) * g.in_inv_std[c];
  }
}

}  // namespace

// StreamOptions::threads = 2: the encoder one batch ahead, on its own thread (only the
// prediction and joint networks step per frame, so they and the encoder take about as long).
struct EncodeAhead {
  EncodeAhead(const PackedModel& m, int cap)
      : eb(m, cap), x(size_t(cap) * m.enc.in, 0.f), e{std::vector<float>(size_t(cap) * m.h),
                                                             std::vector<float>(size_t(cap) * m.h)} {}
  static void run(void* self) {
    auto& a = *static_cast<EncodeAhead*>(self);
    encode_frames(*a.model, a.eb, a.coming, a.x.data(), a.e[1].data());
  }
  EncoderBuffers eb;           // the worker's (its GRU state goes on from batch to batch)
  std::vector<float> x, e[2];  // [cap, in] being encoded; [cap, H] ready, being encoded
  const PackedModel* model = nullptr;
  int ready = 0, coming = 0;   // frames in e[0] (the next to step), frames being encoded
  SpinWorker worker;           // last: joined before the rest goes
};

// One thread: the encoder over each batch, then the steps; made once per clip.
struct EncodeBatched {
  EncodeBatched(const PackedModel& m, int cap)
      : eb(m, cap), x(size_t(cap) * m.enc.in, 0.f), e(size_t(cap) * m.h) {}
  EncoderBuffers eb;        // its GRU state goes on from batch to batch
  std::vector<float> x, e;  // [cap, in] features; [cap, H] encoded
};

void Access::decode_batched(const GeneratorImpl& g, Stream& s, EncodeBatched& a, BatchBuffers& b) {
  StreamBuffers& sb = *s.buf_;
  const int H = g.packed.h;
  Stream* self = &s;
  while (s.PendingSteps() > 0) {
    const int T = int(std::min<int64_t>(a.eb.cap, s.PendingSteps()));
    gather(g, sb, sb.next_input, T, a.x.data());
    encode_frames(g.packed, a.eb, T, a.x.data(), a.e.data(), b.rows);
    for (int t = 0; t < T; ++t) {
      b.e_enc_given = a.e.data() + size_t(t) * H;
      step(g, {&self, 1}, b);
    }
    b.e_enc_given = nullptr;
  }
  step(g, {&self, 1}, b);  // nothing pending: flushes the smoothing once the input is finished
}

void Access::decode_ahead(const GeneratorImpl& g, Stream& s, EncodeAhead& a, BatchBuffers& b) {
  StreamBuffers& sb = *s.buf_;
  Stream* self = &s;
  a.model = &g.packed;
  for (;;) {
    // Frames in e[0] wait for the next batch to come in (unless the input is finished).
    a.coming = int(std::min<int64_t>(a.eb.cap, s.PendingSteps() - a.ready));
    if (a.coming == 0 && (!sb.mfcc.IsFinished() || a.ready == 0)) break;
    if (a.coming > 0) {
      gather(g, sb, sb.next_input + a.ready, a.coming, a.x.data());
      a.worker.post(EncodeAhead::run, &a);
    }
    for (int t = 0; t < a.ready; ++t) {
      b.e_enc_given = a.e[0].data() + size_t(t) * g.packed.h;
      step(g, {&self, 1}, b);
    }
    b.e_enc_given = nullptr;
    if (a.coming > 0) a.worker.wait();  // rethrows what the encoder threw
    std::swap(a.e[0], a.e[1]);
    a.ready = a.coming;
  }
  if (s.PendingSteps() == 0) step(g, {&self, 1}, b);  // flushes the smoothing once the input is finished
}

}  // namespace detail

namespace {

// Moves every ready frame of `s` into the outputs.
void drain(Stream& s, int channels, int d, std::vector<double>& bvh, std::vector<float>& raw) {
  const size_t n = size_t(s.NumFramesReady() - s.NextFrame());
  if (n == 0) return;
  const size_t b0 = bvh.size(), r0 = raw.size();
  bvh.resize(b0 + n * channels);
  raw.resize(r0 + n * d);
  s.GetFrames(n, bvh.data() + b0, raw.data() + r0);
}

bool is_wav(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".wav";
}

}  // namespace

Generated generate(const Generator& gen, const Audio& audio, const std::string& name,
                   const StreamOptions& options) {
  if (audio.samples.empty()) fail(name, "audio has no samples");
  options.Validate(gen);
  StreamOptions one = options;
  one.threads = 1;  // the stream's own step (and its encoder thread) is not used here
  Stream s = gen.CreateStream(one);
  const detail::GeneratorImpl& impl = detail::Access::impl(gen);
  constexpr int kFrames = 256;  // the encoder's batch
  std::unique_ptr<detail::EncodeAhead> ahead;    // two threads
  std::optional<detail::EncodeBatched> batched;  // one thread
  if (options.threads == 2) ahead = std::make_unique<detail::EncodeAhead>(impl.packed, kFrames);
  else batched.emplace(impl.packed, kFrames);
  detail::BatchBuffers b(impl.packed, 1);
  auto decode = [&] {
    if (ahead) detail::Access::decode_ahead(impl, s, *ahead, b);
    else detail::Access::decode_batched(impl, s, *batched, b);
  };
  Generated g;
  g.motion.skeleton = gen.GetSkeleton();
  g.motion.frame_time = 1.0 / gen.FrameRate();
  const int c = gen.NumChannels(), d = gen.OutputDim();
  const size_t frames = size_t(double(audio.samples.size()) / std::max(1, audio.sample_rate) * gen.FrameRate()) + 2;
  g.motion.values.reserve(frames * c);  // about the clip's frames: no regrowth in drain()
  g.raw.reserve(frames * d);
  // Chunks of 8 s keep the feature buffer small on long clips; 240 frames make the encoder's
  // products matrix products.
  const size_t chunk = size_t(std::max(1, audio.sample_rate)) * 8;
  for (size_t i = 0; i < audio.samples.size(); i += chunk) {
    s.AcceptWaveform(audio.sample_rate, audio.samples.data() + i, std::min(chunk, audio.samples.size() - i));
    decode();
    drain(s, c, d, g.motion.values, g.raw);
  }
  s.InputFinished();
  decode();
  drain(s, c, d, g.motion.values, g.raw);
  g.motion.num_frames = int(g.raw.size() / size_t(d));
  if (g.motion.num_frames == 0) fail(name, "audio too short for one frame");
  return g;
}

namespace {
double output_fps(const Generator& gen, double fps) {
  if (fps == kCaptureFps) return gen.CaptureFrameRate();
  if (!(fps > 0 && fps <= 1000) || !std::isfinite(fps))
    fail("generate.fps", "must be in (0, 1000], got " + std::to_string(fps));
  return fps;
}
}  // namespace

Motion output_motion(const Generator& gen, const Motion& generated, double fps) {
  const double f = output_fps(gen, fps);
  // Within the BVH frame-time precision, the model rate is written as is.
  if (std::abs(f - generated.FrameRate()) <= 1e-6 * f) return generated;
  return resample_motion(generated, f);
}

int generate_file(const Generator& gen, const fs::path& wav, const fs::path& out_bvh, const fs::path& raw_npy,
                  double fps, const StreamOptions& options) {
  output_fps(gen, fps);  // a bad rate or look-ahead fails before the work
  options.Validate(gen);
  const Audio audio = read_audio(wav);
  const Generated g = generate(gen, audio, wav.string(), options);
  const Motion out = output_motion(gen, g.motion, fps);
  write_bvh(out_bvh, out);
  if (!raw_npy.empty()) write_npy(raw_npy, g.raw.data(), size_t(g.motion.num_frames), size_t(gen.OutputDim()));
  return out.num_frames;
}

int generate_folder(const Generator& gen, const fs::path& in_dir, const fs::path& out_dir, bool raw,
                    int threads, std::string* first_error, double fps, const StreamOptions& options) {
  output_fps(gen, fps);
  options.Validate(gen);
  if (!fs::is_directory(in_dir)) fail(in_dir.string(), "is not a directory");
  std::vector<fs::path> wavs;
  for (const auto& e : fs::directory_iterator(in_dir))
    if (e.is_regular_file() && is_wav(e.path())) wavs.push_back(e.path());
  std::sort(wavs.begin(), wavs.end());
  if (wavs.empty()) fail(in_dir.string(), "contains no .wav files");
  fs::create_directories(out_dir);
  Progress progress("generate", wavs.size(), "files");
  std::atomic<int> failed{0};
  std::mutex mu;
  // A file that fails is reported and skipped; anything but an Error stops the run.
  parallel_for(wavs.size(), threads, [&](size_t i) {
    const fs::path stem = out_dir / wavs[i].stem();
    try {
      generate_file(gen, wavs[i], fs::path(stem.string() + ".bvh"), raw ? fs::path(stem.string() + ".npy") : fs::path(),
                    fps, options);
    } catch (const Error& e) {
      ++failed;
      std::lock_guard<std::mutex> lock(mu);
      if (first_error && first_error->empty()) *first_error = e.what();
      progress.set_note(std::string("failed: ") + wavs[i].filename().string());
    }
    progress.advance();
  });
  progress.finish();
  return failed;
}

}  // namespace transgesture
