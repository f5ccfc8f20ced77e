// Generator and Stream: the per-frame pipeline MFCC -> network -> de-normalise -> smoothing
// -> Euler -> BVH frame, shared by live streaming and offline generation.
#include "transgesture/transgesture.hpp"

#include <algorithm>
#include <cmath>

#include "infer/impl.hpp"
#include "motion/rotation.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

using detail::GeneratorImpl;
using detail::StreamBuffers;

Precision parse_precision(const std::string& s) {
  if (s == "fp32") return Precision::fp32;
  if (s == "fp16") return Precision::fp16;
  if (s == "int16") return Precision::int16;
  if (s == "int8") return Precision::int8;
  fail("precision", "'" + s + "' is not one of fp32, fp16, int16, int8");
}

std::string to_string(Precision p) {
  switch (p) {
    case Precision::fp32: return "fp32";
    case Precision::fp16: return "fp16";
    case Precision::int16: return "int16";
    case Precision::int8: return "int8";
  }
  return "?";
}

void GeneratorOptions::Validate() const {
  if (!smoothing) return;
  try {
    SavgolConfig{smoothing_window, smoothing_order}.Validate();
  } catch (const Error& e) {
    fail("GeneratorOptions", e.what());
  }
}

namespace detail {

void FrameQueue::init(int channels, int dims, size_t capacity) {
  c = channels, d = dims, cap = capacity, head = size = 0;
  bvh.assign(cap * c, 0.0);
  expm.assign(cap * d, 0.0);
  raw.assign(cap * d, 0.f);
}

// Doubles the ring, unrolling it so head = 0 (only when the consumer falls behind).
void FrameQueue::grow() {
  FrameQueue n;
  n.init(c, d, cap * 2);
  for (size_t i = 0; i < size; ++i) {
    const size_t s = (head + i) % cap;
    std::copy_n(bvh.data() + s * c, c, n.bvh.data() + i * c);
    std::copy_n(expm.data() + s * d, d, n.expm.data() + i * d);
    std::copy_n(raw.data() + s * d, d, n.raw.data() + i * d);
  }
  n.size = size;
  *this = std::move(n);
}

StreamBuffers::StreamBuffers(const GeneratorImpl& g, int lookahead)
    : mfcc(g.bundle.mfcc),
      savgol(g.d, SavgolConfig{g.options.smoothing_window, g.options.smoothing_order}, lookahead) {
  const ModelConfig& c = g.bundle.config;
  h_enc.assign(size_t(c.gru_layers) * c.hidden, 0.f);
  h_pre.assign(size_t(c.gru_layers) * c.hidden, 0.f);
  y_prev.assign(g.d, 0.f);
  ring = g.options.smoothing_window + 1;
  raw_ring.assign(size_t(ring) * g.d, 0.f);
  den.assign(g.d, 0.0);
  smooth.assign(size_t(g.options.smoothing_window) * g.d, 0.0);
  last_bvh = g.template_values;
  queue.init(g.channels, g.d, 8);  // grows only when the consumer falls behind (a server has thousands)
}

namespace {

GeneratorImpl make_impl(ModelBundle bundle, const GeneratorOptions& options) {
  options.Validate();
  bundle.Validate();
  GeneratorImpl g;
  g.bundle = std::move(bundle);
  g.options = options;
  g.packed = pack_model(g.bundle, options.precision);
  g.skeleton = parse_bvh(g.bundle.skeleton_bvh, "model skeleton_bvh");
  if (g.skeleton.num_frames < 1) fail("model skeleton_bvh", "has no template frame");
  const Skeleton& sk = g.skeleton.skeleton;
  g.channels = sk.NumChannels();
  g.template_values.assign(g.skeleton.Frame(0), g.skeleton.Frame(0) + g.channels);
  // Root rotation zero, as the GENEA baseline writes it.
  const ChannelLayout root = channel_layout(sk.joints.at(0));
  for (int i = 0; i < root.num_rot; ++i) g.template_values[root.rot_col[i]] = 0.0;
  g.joints = resolve_joint_names(sk, g.bundle.joints, "model joints");
  for (int j : g.joints) {
    g.layouts.push_back(channel_layout(sk.joints[j]));
    if (g.layouts.back().num_rot != 3)
      fail("model joints", "joint '" + sk.joints[j].name + "' needs 3 rotation channels");
  }
  g.d = g.bundle.config.output_dim;
  g.in = g.bundle.config.input_dim;
  if (int(g.joints.size()) * 3 != g.d) fail("model joints", "3 x joints must equal output_dim");
  for (int i = 0; i < g.in; ++i) {
    g.in_mean.push_back(float(g.bundle.input_mean[i]));
    g.in_inv_std.push_back(float(1.0 / g.bundle.input_std[i]));
  }
  return g;
}

double unwrap_degrees(double angle, double ref) {
  return angle - 360.0 * std::round((angle - ref) / 360.0);
}

// Appends one finished frame (smoothed exp maps, radians) to the output queue.
void emit(const GeneratorImpl& g, StreamBuffers& s, const double* expm) {
  auto& q = s.queue;
  if (q.size == q.cap) q.grow();
  const size_t slot = (q.head + q.size) % q.cap;
  double* out = q.bvh.data() + slot * q.c;
  std::copy(g.template_values.begin(), g.template_values.end(), out);
  for (size_t k = 0; k < g.joints.size(); ++k) {
    const ChannelLayout& l = g.layouts[k];
    const Eigen::Vector3d r(expm[3 * k], expm[3 * k + 1], expm[3 * k + 2]);
    const Eigen::Vector3d e = matrix_to_euler(expmap_to_matrix(r), l.order);
    for (int i = 0; i < 3; ++i) out[l.rot_col[i]] = unwrap_degrees(e[i], s.last_bvh[l.rot_col[i]]);
  }
  std::copy_n(out, q.c, s.last_bvh.data());
  std::copy_n(expm, q.d, q.expm.data() + slot * q.d);
  std::copy_n(s.raw_ring.data() + size_t(s.emitted % s.ring) * q.d, q.d, q.raw.data() + slot * q.d);
  ++q.size;
  ++s.emitted;
}

// After a network step: raw output y [D] for frame t = next_input - 1.
void post_step(const GeneratorImpl& g, StreamBuffers& s, const float* y) {
  const int64_t t = s.next_input - 1;
  std::copy_n(y, g.d, s.raw_ring.data() + size_t(t % s.ring) * g.d);
  std::copy_n(y, g.d, s.y_prev.data());
  const auto& st = g.bundle.output_stats;
  for (int i = 0; i < g.d; ++i) s.den[i] = st.mean[i] + st.scale[i] * double(y[i]);
  if (!g.options.smoothing) return emit(g, s, s.den.data());
  const int n = s.savgol.push(s.den.data(), s.smooth.data());
  for (int i = 0; i < n; ++i) emit(g, s, s.smooth.data() + size_t(i) * g.d);
}

void flush_if_done(const GeneratorImpl& g, StreamBuffers& s) {
  if (s.flushed || !s.mfcc.IsFinished() || s.mfcc.NumFramesReady() > s.next_input) return;
  if (g.options.smoothing) {
    const int n = s.savgol.finish(s.smooth.data());
    for (int i = 0; i < n; ++i) emit(g, s, s.smooth.data() + size_t(i) * g.d);
  }
  s.flushed = true;
}

}  // namespace
}  // namespace detail

// ---- StepBatch

StepBatch::StepBatch(const Generator& gen, int capacity)
    : buf_(std::make_unique<detail::BatchBuffers>(gen.impl_->packed, capacity)) {}
StepBatch::~StepBatch() = default;
StepBatch::StepBatch(StepBatch&&) noexcept = default;
int StepBatch::Capacity() const { return buf_->cap; }

// ---- Generator

Generator detail::Access::make(ModelBundle bundle, const GeneratorOptions& options) {
  return Generator(std::make_shared<const GeneratorImpl>(make_impl(std::move(bundle), options)));
}

Generator::Generator(std::shared_ptr<const GeneratorImpl> impl) : impl_(std::move(impl)) {}
Generator Generator::Load(const std::filesystem::path& model, const GeneratorOptions& options) {
  return detail::Access::make(load_model(model), options);
}
Generator::~Generator() = default;
Generator::Generator(const Generator&) = default;
Generator::Generator(Generator&&) noexcept = default;

void StreamOptions::Validate(const Generator& gen) const {
  const int max = gen.SmoothingLookahead();
  if (lookahead > 0 && !gen.Options().smoothing)
    fail("StreamOptions.lookahead", "must be 0 or -1 without smoothing, got " + std::to_string(lookahead));
  if (lookahead < -1 || lookahead > max)
    fail("StreamOptions.lookahead", "must be in 0.." + std::to_string(max) + " frames (or -1 for " +
                                        std::to_string(max) + "), got " + std::to_string(lookahead));
  if (threads != 1 && threads != 2)
    fail("StreamOptions.threads", "must be 1 or 2, got " + std::to_string(threads));
}

Stream Generator::CreateStream(const StreamOptions& options) const {
  options.Validate(*this);
  const int k = options.lookahead < 0 ? SmoothingLookahead() : options.lookahead;
  return Stream(impl_, k, options.threads);
}
const GeneratorOptions& Generator::Options() const { return impl_->options; }
const Skeleton& Generator::GetSkeleton() const { return impl_->skeleton.skeleton; }
const std::vector<int>& Generator::PredictedJoints() const { return impl_->joints; }
int Generator::NumChannels() const { return impl_->channels; }
int Generator::OutputDim() const { return impl_->d; }
double Generator::FrameRate() const { return impl_->bundle.fps; }
double Generator::CaptureFrameRate() const { return impl_->bundle.source_fps; }
int Generator::SampleRate() const { return impl_->bundle.mfcc.sample_rate; }
int Generator::FeatureLookahead() const { return impl_->bundle.mfcc.LookAhead(); }
int Generator::SmoothingLookahead() const {
  return impl_->options.smoothing ? (impl_->options.smoothing_window - 1) / 2 : 0;
}
double Generator::LookaheadSeconds() const { return LookaheadSeconds(-1); }
double Generator::LookaheadSeconds(int lookahead) const {
  StreamOptions{lookahead}.Validate(*this);
  const int k = lookahead < 0 ? SmoothingLookahead() : lookahead;  // as CreateStream
  return double(FeatureLookahead()) / SampleRate() + k / FrameRate();
}

size_t Generator::WeightBytes() const { return impl_->packed.bytes(); }

int Generator::Step(std::span<Stream* const> streams, StepBatch& batch) const {
  return detail::Access::step(*impl_, streams, *batch.buf_);
}

namespace detail {

int Access::step(const GeneratorImpl& g, std::span<Stream* const> streams, BatchBuffers& b) {
  const int H = g.packed.h, L = g.packed.enc.layers;
  const size_t hn = size_t(H);
  int stepped = 0;
  size_t i = 0;
  while (i < streams.size()) {
    b.active.clear();
    for (; i < streams.size() && int(b.active.size()) < b.cap; ++i) {
      Stream* s = streams[i];
      if (s->gen_.get() != &g) fail("Generator::Step", "stream belongs to another generator");
      if (s->PendingSteps() > 0) b.active.push_back(s);
      else detail::flush_if_done(g, *s->buf_);
    }
    const int B = int(b.active.size());
    if (B == 0) continue;
    for (int k = 0; k < B; ++k) {  // gather
      StreamBuffers& s = *b.active[k]->buf_;
      const float* f = s.mfcc.Frame(s.next_input);
      float* xe = b.x_enc.data() + size_t(k) * g.packed.enc.in;
      for (int c = 0; c < g.in; ++c) xe[c] = (f[c] - g.in_mean[c]) * g.in_inv_std[c];
      std::copy_n(s.y_prev.data(), g.d, b.x_pre.data() + size_t(k) * g.packed.pre.in);
      for (int l = 0; l < L; ++l) {
        std::copy_n(s.h_enc.data() + l * hn, hn, b.h_enc[l].data() + k * hn);
        std::copy_n(s.h_pre.data() + l * hn, hn, b.h_pre[l].data() + k * hn);
      }
    }
    detail::packed_step(g.packed, b, B);
    for (int k = 0; k < B; ++k) {  // scatter and finish the frame
      StreamBuffers& s = *b.active[k]->buf_;
      for (int l = 0; l < L; ++l) {
        std::copy_n(b.h_enc[l].data() + k * hn, hn, s.h_enc.data() + l * hn);
        std::copy_n(b.h_pre[l].data() + k * hn, hn, s.h_pre.data() + l * hn);
      }
      s.mfcc.PopFrames(1);
      ++s.next_input;
      detail::post_step(g, s, b.out.data() + size_t(k) * g.d);
      detail::flush_if_done(g, s);
    }
    stepped += B;
  }
  return stepped;
}

}  // namespace detail

// ---- Stream

Stream::Stream(std::shared_ptr<const GeneratorImpl> g, int lookahead, int threads)
    : gen_(std::move(g)),
      buf_(std::make_unique<StreamBuffers>(*gen_, lookahead)),
      solo_(std::make_unique<detail::BatchBuffers>(gen_->packed, 1, threads)) {}
Stream::~Stream() = default;
Stream::Stream(Stream&&) noexcept = default;
Stream& Stream::operator=(Stream&&) noexcept = default;

void Stream::AcceptWaveform(int sample_rate, const float* samples, size_t n) {
  buf_->mfcc.AcceptWaveform(sample_rate, samples, n);
}
void Stream::InputFinished() { buf_->mfcc.InputFinished(); }

void Stream::Decode() {
  Stream* self = this;
  const std::span<Stream* const> one(&self, 1);
  do detail::Access::step(*gen_, one, *solo_);
  while (PendingSteps() > 0);
}

void Stream::Reset() {
  StreamBuffers& s = *buf_;
  s.mfcc.Reset();
  s.savgol.reset();
  s.next_input = s.emitted = s.taken = 0;
  s.flushed = false;
  std::fill(s.h_enc.begin(), s.h_enc.end(), 0.f);
  std::fill(s.h_pre.begin(), s.h_pre.end(), 0.f);
  std::fill(s.y_prev.begin(), s.y_prev.end(), 0.f);
  s.last_bvh = gen_->template_values;
  s.queue.clear();
}

int64_t Stream::NumFramesReady() const { return buf_->emitted; }
int64_t Stream::NextFrame() const { return buf_->taken; }
bool Stream::Done() const { return buf_->flushed && buf_->queue.size == 0; }
int Stream::Lookahead() const { return gen_->options.smoothing ? buf_->savgol.lookahead() : 0; }
double Stream::LookaheadSeconds() const { return Generator(gen_).LookaheadSeconds(Lookahead()); }
int64_t Stream::PendingSteps() const { return buf_->mfcc.NumFramesReady() - buf_->next_input; }

size_t Stream::GetFrames(size_t max_frames, double* bvh, float* raw, double* expmaps) {
  auto& q = buf_->queue;
  const size_t n = std::min(max_frames, q.size);
  for (size_t i = 0; i < n; ++i) {
    const size_t s = (q.head + i) % q.cap;
    if (bvh) std::copy_n(q.bvh.data() + s * q.c, q.c, bvh + i * q.c);
    if (raw) std::copy_n(q.raw.data() + s * q.d, q.d, raw + i * q.d);
    if (expmaps) std::copy_n(q.expm.data() + s * q.d, q.d, expmaps + i * q.d);
  }
  q.head = (q.head + n) % q.cap;
  q.size -= n;
  buf_->taken += int64_t(n);
  return n;
}

}  // namespace transgesture
